r"""Chapter 6: ARC of MIMO semi-strict feedback systems with input-channel uncertainty (§6.2, r = 2).

The class (6.3) with two layers (:math:`r = 2`), :math:`x_1 \in \mathbb R^{m_1}`,
:math:`x_2 \in \mathbb R^{m_2}`, :math:`m_1 \le m_2`:

.. math::
    \dot x_1 &= f_1(x_1,t) + F_1(x_1,t)\theta + B_1(x_1,\theta,t)\,U_2x_2 + D_1(x_1,t)\Delta_1, \\
    \dot x_2 &= f_2(x,t) + F_2(x,t)\theta + B_2(x,t)\,u + D_2(x,t)\Delta_2, \\
    y &= [x_1;\ N_2^Tx_2],

with :math:`U_2 = [I_{m_1}\ 0]` (the first :math:`m_1` states of :math:`x_2` drive layer 1),
:math:`N_2^T x_2` the remaining :math:`m_2 - m_1` outputs, :math:`B_1 = B_1^0 + \sum_j\theta_j B_{1j}`
affine in :math:`\theta` (the *input-channel uncertainty*, Assumption 14), :math:`B_2` known and
invertible (:math:`M = I`), :math:`\|\Delta_i\| \le \delta_i` (6.4). Notation:
:math:`G_1(v)\theta := B_1^1(\theta)v`, i.e. :math:`G_1(v) = [B_{11}v, \ldots, B_{1p}v]`, and
:math:`G_1^l(w) = [B_{11}^Tw, \ldots, B_{1p}^Tw]` so that :math:`w^TG_1(v) = v^TG_1^l(w)`.

Design (6.5)-(6.37) for :math:`r = 2`, with :math:`\hat\theta_\pi = \pi(\hat\theta)` (3.54),
:math:`\theta_M = \|\theta_{max} - \theta_{min} + \varepsilon_\theta\|` and
:math:`k_{zi} = 1/(4\varepsilon_{ei})` (U7 of docs/readings.md):

* Step 1 (6.7)-(6.10): :math:`z_1 = x_1 - y_{t1}`, :math:`L_1 = B_1(x_1, \hat\theta_\pi, t)`,

  .. math::
      \alpha_{1a} &= L_1^{-1}[\dot y_{t1} - f_1 - F_1\hat\theta_\pi - E_1^{-1}Q_1z_1], \qquad
      \alpha_{1s} = -\frac{k_{z1}}{1-\delta_{u1}}h_1^2L_1^{-1}E_1^{-1}z_1, \\
      h_1 &\ge \theta_M\|E_1[F_1 + G_1(\alpha_{1a})]\| + \|E_1D_1\|\delta_1, \qquad
      \delta_{u1} \ge \sup_\theta\|E_1B_1^1(\tilde\theta_\pi)L_1^{-1}E_1^{-1}\|, \\
      \tau_1 &= -(F_1 + G_1(\alpha_1))^TE_1z_1 .

  Here :math:`\delta_{u1} = \sum_j\theta_{jM}\|E_1B_{1j}L_1^{-1}E_1^{-1}\|` (a smooth upper bound)
  unless a constant is given; norms are smooth Frobenius norms :math:`\sqrt{\|\cdot\|_F^2 + r}` so that
  :math:`\alpha_1` can be differentiated.
* Step 2 (6.16)-(6.34): :math:`z_2 = x_2 - [\alpha_1; y_{t2}]`, with
  :math:`A_x = \partial\alpha_1/\partial x_1` and :math:`A_\theta = \partial\alpha_1/\partial\hat\theta`
  (SymPy, through :math:`\pi`),

  .. math::
      \varphi_2' &= F_2 - U_2^TA_x(F_1 + G_1(U_2x_2)) + E_2^{-1}U_2^TG_1^l(E_1z_1), \qquad
      \tau_2 = \tau_1 - \varphi_2'^TE_2z_2, \qquad \dot{\hat\theta} = -\Gamma\tau_2 \ (6.35), \\
      B_2u &= -f_2 - F_2\hat\theta_\pi + U_2^T\dot\alpha_{1,c} + N_2\dot y_{t2}
             - E_2^{-1}U_2^TL_1^TE_1z_1 - E_2^{-1}Q_2z_2 - k_{z2}h_2^2E_2^{-1}z_2, \\
      h_2 &\ge \theta_M\|E_2\varphi_2'\| + \|E_2U_2^TA_xD_1\|\delta_1 + \|E_2D_2\|\delta_2,

  where :math:`\dot\alpha_{1,c} = A_x(f_1 + B_1^0U_2x_2 + (F_1 + G_1(U_2x_2))\hat\theta_\pi) +
  A_\theta\dot{\hat\theta} + \partial\alpha_1/\partial y_{t1}\,\dot y_{t1} + \partial\alpha_1/\partial\dot
  y_{t1}\,\ddot y_{t1} + \partial\alpha_1/\partial t` is the computable part of :math:`\dot\alpha_1`. Since
  :math:`r = 2`, the actual :math:`\dot{\hat\theta}` is available when :math:`u` is computed, so no
  tuning-function correction is needed. With :math:`V = \tfrac12z_1^TE_1z_1 + \tfrac12z_2^TE_2z_2 +
  V_\theta` this gives :math:`\dot V \le -z_1^TQ_1z_1 - z_2^TQ_2z_2` when :math:`\Delta = 0`.
* Reference filters (6.5): block 1 of order 2 (:math:`\beta_{11}, \beta_{12}`), block 2 of order 1
  (:math:`\beta_{21}`), initialized by (6.11), (6.14) and (6.28) so that :math:`z(0) = 0`.

Controllers: ``"ARC"``, ``"DRC"`` (no adaptation), ``"AC"`` (:math:`h_i = 0`, :math:`\pi` the identity).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sp

from arc_pin.control.projection import SmoothProjection
from arc_pin.errors import BoundsError, GainError, NonFiniteError, ShapeError, SystemDefinitionError
from arc_pin.protocols import state_of
from arc_pin.simulation.integrators import rk4
from arc_pin.simulation.plants.statespace import StateSpacePlant

MODES = ("ARC", "DRC", "AC")


def _mat(v, rows: int, cols: int | None, name: str) -> sp.Matrix:
    m = sp.Matrix(v) if not isinstance(v, sp.MatrixBase) else sp.Matrix(v)
    if cols is None:
        m = m.reshape(m.rows * m.cols, 1) if 1 in m.shape else m
        if m.shape != (rows, 1):
            raise ShapeError(f"{name} must have {rows} entries; got shape {m.shape}")
        return m
    if m.shape != (rows, cols):
        if rows == 1 and m.shape == (cols, 1):
            return m.T
        raise ShapeError(f"{name} must have shape ({rows}, {cols}); got {m.shape}")
    return m


class MimoSemiStrictSystem:
    r"""A two-layer MIMO semi-strict feedback system (6.3) defined with SymPy.

    Args:
        x1: symbols of :math:`x_1` (:math:`m_1`).
        x2: symbols of :math:`x_2` (:math:`m_2 \ge m_1`); its first :math:`m_1` states enter layer 1.
        t: time symbol.
        theta: symbols of :math:`\theta` (p), used only inside ``B1``.
        f1, F1, B1, D1, delta1: layer 1, functions of :math:`x_1, t` (``B1`` affine in ``theta``).
        f2, F2, B2, D2, delta2: layer 2, functions of :math:`x_1, x_2, t` (``B2`` known, invertible).
        theta_min: :math:`\theta_{min}`, shape (p,).
        theta_max: :math:`\theta_{max}`, shape (p,).

    Raises:
        ShapeError: a matrix has the wrong shape.
        BoundsError: :math:`\theta_{min} \ge \theta_{max}`.
        SystemDefinitionError: layer 1 depends on :math:`x_2`; ``B1`` is not affine in ``theta``;
            ``theta`` appears elsewhere; ``B2`` depends on ``theta``; :math:`m_1 > m_2`.
    """

    def __init__(
        self,
        x1: Sequence[sp.Symbol],
        x2: Sequence[sp.Symbol],
        t: sp.Symbol,
        theta: Sequence[sp.Symbol],
        *,
        f1,
        F1,
        B1,
        D1,
        delta1,
        f2,
        F2,
        B2,
        D2,
        delta2,
        theta_min,
        theta_max,
    ):
        x1, x2, theta = list(x1), list(x2), list(theta)
        m1, m2, p = len(x1), len(x2), len(theta)
        if m1 < 1 or m2 < m1:
            raise SystemDefinitionError(f"need 1 <= m1 <= m2 (U21); got m1 = {m1}, m2 = {m2}")
        lo = np.atleast_1d(np.asarray(theta_min, dtype=float))
        up = np.atleast_1d(np.asarray(theta_max, dtype=float))
        if lo.shape != (p,) or up.shape != (p,):
            raise ShapeError(f"theta_min and theta_max must have p = {p} entries; got {lo.shape}, {up.shape}")
        if np.any(lo >= up):
            raise BoundsError(f"expected theta_min < theta_max componentwise; got {lo} and {up}")
        self.m1, self.m2, self.p = m1, m2, p
        self.theta_min, self.theta_max = lo, up
        self.x1s = sp.symbols(f"x1_1:{m1 + 1}", real=True)
        self.x2s = sp.symbols(f"x2_1:{m2 + 1}", real=True)
        self.ts = sp.Symbol("t", real=True)
        sub = dict(zip(x1 + x2 + [t], list(self.x1s) + list(self.x2s) + [self.ts], strict=True))
        self.user_symbols = dict(sub)  #: the user's symbols -> the internal real ones
        th_set = set(theta)

        def prep(v, r, c, name, layer):
            m = _mat(v, r, c, name).subs(sub)
            allowed = set(self.x1s) | {self.ts} if layer == 1 else set(self.x1s) | set(self.x2s) | {self.ts}
            extra = m.free_symbols - allowed
            if name != "B1" and extra & th_set:
                raise SystemDefinitionError(
                    f"{name} must not contain the parameters "
                    f"{sorted(map(str, theta))}; they enter via F1, F2, B1 only"
                )
            extra -= th_set
            if extra:
                hint = (
                    "layer 1 may only depend on x1 and t (semi-strict feedback (6.3))"
                    if layer == 1
                    else "only states and t are allowed"
                )
                raise SystemDefinitionError(f"{name} depends on {sorted(map(str, extra))}: {hint}")
            return m

        self.f1 = prep(f1, m1, None, "f1", 1)
        self.F1 = prep(F1, m1, p, "F1", 1)
        B1m = prep(B1, m1, m1, "B1", 1)
        self.D1 = self._D(D1, m1, sub, 1)
        self.delta1 = sp.sympify(delta1).subs(sub)
        self.f2 = prep(f2, m2, None, "f2", 2)
        self.F2 = prep(F2, m2, p, "F2", 2)
        self.B2 = prep(B2, m2, m2, "B2", 2)
        self.D2 = self._D(D2, m2, sub, 2)
        self.delta2 = sp.sympify(delta2).subs(sub)
        for name, e, layer in (("delta1", self.delta1, 1), ("delta2", self.delta2, 2)):
            allowed = set(self.x1s) | {self.ts} | (set(self.x2s) if layer == 2 else set())
            if e.free_symbols - allowed:
                raise SystemDefinitionError(f"{name} depends on {sorted(map(str, e.free_symbols - allowed))}")
        # B1 = B1^0 + sum_j theta_j B1j, affine in theta
        self.B10 = B1m.subs({s: 0 for s in theta})
        self.B1j = [sp.diff(B1m, s) for s in theta]
        for j in range(p):
            if any(sp.diff(self.B1j[j], q) != sp.zeros(m1, m1) for q in theta):
                raise SystemDefinitionError(
                    f"B1 must be affine in theta (Assumption 14); d2B1/dtheta{j + 1}dtheta != 0"
                )
            if self.B1j[j].free_symbols & th_set:
                raise SystemDefinitionError("B1 must be affine in theta (Assumption 14)")
        args = (list(self.x1s), list(self.x2s), self.ts)
        # one flat, scalar ("math") function for all model matrices: fast per-sample evaluation
        self._parts = [
            ("f1", self.f1.shape),
            ("F1", self.F1.shape),
            ("B10", self.B10.shape),
            ("D1", self.D1.shape),
            ("f2", self.f2.shape),
            ("F2", self.F2.shape),
            ("B2", self.B2.shape),
            ("D2", self.D2.shape),
        ]
        self._parts += [(f"B1_{j}", self.B1j[j].shape) for j in range(p)]
        mats = [self.f1, self.F1, self.B10, self.D1, self.f2, self.F2, self.B2, self.D2, *self.B1j]
        flat = [e for m in mats for e in m] + [self.delta1, self.delta2]
        self._flat = sp.lambdify(args, flat, modules="math", cse=True)
        # the true plant right-hand side in one function of (x1, x2, u, theta, Delta1, Delta2, t)
        us = sp.symbols(f"u1:{m2 + 1}", real=True)
        ths = sp.symbols(f"th1:{p + 1}", real=True)
        q1, q2 = self.D1.cols, self.D2.cols
        d1s = sp.symbols(f"dA1:{q1 + 1}", real=True)
        d2s = sp.symbols(f"dB1:{q2 + 1}", real=True)
        B1t = self.B10 + sum((ths[j] * self.B1j[j] for j in range(p)), sp.zeros(m1, m1))
        dx1 = self.f1 + self.F1 * sp.Matrix(ths) + B1t * sp.Matrix(self.x2s[:m1]) + self.D1 * sp.Matrix(d1s)
        dx2 = self.f2 + self.F2 * sp.Matrix(ths) + self.B2 * sp.Matrix(us) + self.D2 * sp.Matrix(d2s)
        self._rhs = sp.lambdify(
            (list(self.x1s), list(self.x2s), list(us), list(ths), list(d1s), list(d2s), self.ts),
            list(dx1) + list(dx2),
            modules="math",
            cse=True,
        )
        self.q1, self.q2 = q1, q2

    def _D(self, D, m, sub, layer):
        M = sp.Matrix([[D]]) if not isinstance(D, (list, tuple, sp.MatrixBase, np.ndarray)) else sp.Matrix(D)
        if M.rows != m:
            if M.cols == m and M.rows == 1:
                M = M.T
            else:
                raise ShapeError(f"D{layer} must have {m} rows; got shape {M.shape}")
        M = M.subs(sub)
        allowed = set(self.x1s) | {self.ts} | (set(self.x2s) if layer == 2 else set())
        if M.free_symbols - allowed:
            raise SystemDefinitionError(f"D{layer} depends on {sorted(map(str, M.free_symbols - allowed))}")
        return M

    def evaluate(self, x1, x2, t: float) -> dict[str, Any]:
        """All model matrices at (x, t) as float arrays (``B1j`` a list of (m1, m1))."""
        vals = self._flat(list(map(float, x1)), list(map(float, x2)), float(t))
        out: dict[str, Any] = {}
        i = 0
        for name, shape in self._parts:
            n = shape[0] * shape[1]
            out[name] = np.asarray(vals[i : i + n], dtype=float).reshape(shape)
            i += n
        out["f1"], out["f2"] = out["f1"].reshape(-1), out["f2"].reshape(-1)
        out["B1j"] = [out.pop(f"B1_{j}") for j in range(self.p)]
        out["delta1"], out["delta2"] = float(vals[i]), float(vals[i + 1])
        return out

    def plant(self, theta, disturbance: Callable | None = None) -> Callable:
        r"""True plant :math:`f(t, x, u)` on the stacked state :math:`x = [x_1; x_2]`.

        Args:
            theta: true :math:`\theta`, shape (p,).
            disturbance: callable ``(x, t) -> (Delta1, Delta2)`` or ``None``.
        """
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        if th.shape != (self.p,):
            raise ShapeError(f"theta must have shape ({self.p},); got {th.shape}")
        m1 = self.m1
        z1, z2 = [0.0] * self.q1, [0.0] * self.q2
        th_l = list(map(float, th))

        def f(t, x, u):
            if disturbance is None:
                d1, d2 = z1, z2
            else:
                d1, d2 = disturbance(x, t)
                d1, d2 = list(np.atleast_1d(d1)), list(np.atleast_1d(d2))
            return np.asarray(self._rhs(list(x[:m1]), list(x[m1:]), list(u), th_l, d1, d2, t), dtype=float)

        return f

    def as_plant(self, theta, disturbance: Callable | None = None) -> StateSpacePlant:
        r"""The true plant :meth:`plant` as a :class:`~arc_pin.simulation.plants.statespace.StateSpacePlant`.

        What :func:`arc_pin.simulate` runs: ``simulate(system.as_plant(theta), controller, t_final,
        x0=x0)``. Arguments as for :meth:`plant`.
        """
        return StateSpacePlant(self.plant(theta, disturbance), self.m1 + self.m2, nu=self.m2)


def _snorm(M: sp.MatrixBase, r: float) -> sp.Expr:
    """Smooth Frobenius norm sqrt(sum m_ij^2 + r); exact when M is constant."""
    s = sum(e**2 for e in M)
    if M.free_symbols:
        return sp.sqrt(s + r)
    return sp.sqrt(s)


class MimoController:
    r"""ARC / DRC / AC of §6.2 for a :class:`MimoSemiStrictSystem` (two layers), sampled-data.

    Args:
        system: the plant class.
        yd: ``t -> (yd1, dyd1, ddyd1, yd2, dyd2)``: desired outputs of block 1 (:math:`m_1`, with two
            derivatives) and block 2 (:math:`m_2 - m_1`, with one derivative); or a pair of lists of
            SymPy expressions in ``t_symbol`` ``(block1, block2)``.
        t_symbol: the time symbol of SymPy ``yd``.
        mode: ``"ARC"``, ``"DRC"`` or ``"AC"``.
        E1, Q1, E2, Q2: weights and gains (s.p.d.; scalars or diagonals accepted).
        kz1, kz2: robust gains :math:`k_{zi} = 1/(4\varepsilon_{ei})` (U7).
        gamma: :math:`\Gamma = \mathrm{diag}(\gamma)`, shape (p,).
        theta_hat0: initial estimate, shape (p,).
        eps_theta: projection margin, shape (p,) or scalar.
        beta1: :math:`(\beta_{11}, \beta_{12})` of the block-1 filter; ``beta2``: :math:`\beta_{21}`.
        delta_u1: constant :math:`\delta_{u1} < 1`, or ``None`` for the smooth bound of the module text.
        smooth_r: :math:`r` of the smooth norms.
        initialize: initialize the filters by (6.11), (6.14), (6.28) (else at :math:`y_d(0)`).
        dt: sampling period [s].

    Raises:
        SystemDefinitionError: unknown mode; :math:`\delta_{u1} \ge 1` during a run.
        GainError: weights or gains not positive definite, bad filter coefficients, :math:`\delta_{u1}`
            outside [0, 1).
        ShapeError: wrongly sized estimates, states or desired outputs.
        BoundsError: DRC with an initial estimate outside the bounds.
    """

    def __init__(
        self,
        system: MimoSemiStrictSystem,
        yd,
        *,
        t_symbol=None,
        mode: str = "ARC",
        E1=1.0,
        Q1=1.0,
        E2=1.0,
        Q2=1.0,
        kz1=0.1,
        kz2=0.1,
        gamma=1.0,
        theta_hat0=None,
        eps_theta=1.0,
        beta1=(80.0, 1600.0),
        beta2=40.0,
        delta_u1=None,
        smooth_r: float = 1e-6,
        initialize: bool = True,
        dt: float = 1e-3,
    ):
        if mode not in MODES:
            raise SystemDefinitionError(f"mode must be one of {MODES}; got {mode!r}")
        S = system
        self.system, self.mode, self.dt = S, mode, float(dt)
        m1, m2, p = S.m1, S.m2, S.p
        self.E1, self.Q1 = self._spd(E1, m1, "E1"), self._spd(Q1, m1, "Q1")
        self.E2, self.Q2 = self._spd(E2, m2, "E2"), self._spd(Q2, m2, "Q2")
        if not (kz1 > 0 and kz2 > 0):
            raise GainError(f"kz1, kz2 must be > 0; got {kz1}, {kz2}")
        self.kz1, self.kz2 = float(kz1), float(kz2)
        g = np.asarray(gamma, dtype=float)
        g = np.full(p, float(g)) if g.ndim == 0 else g.reshape(-1)
        if g.shape != (p,) or np.any(g <= 0):
            raise GainError(f"gamma must be > 0 with p = {p} entries; got {gamma}")
        self.gamma = g
        th0 = (
            0.5 * (S.theta_min + S.theta_max)
            if theta_hat0 is None
            else np.atleast_1d(np.asarray(theta_hat0, dtype=float))
        )
        if th0.shape != (p,):
            raise ShapeError(f"theta_hat0 must have shape ({p},); got {th0.shape}")
        if mode == "DRC" and not (np.all(th0 >= S.theta_min) and np.all(th0 <= S.theta_max)):
            raise BoundsError(f"DRC freezes theta_hat0, which must lie in the bounds; got {th0}")
        self.theta_hat0 = th0
        self.pi = SmoothProjection(S.theta_min, S.theta_max, eps_theta)
        self.theta_Mv = S.theta_max - S.theta_min + self.pi.eps
        self.theta_M = float(np.linalg.norm(self.theta_Mv))
        b1 = np.asarray(beta1, dtype=float).reshape(-1)
        if b1.shape != (2,) or np.any(b1 <= 0) or not float(beta2) > 0:
            raise GainError(f"filters need beta1 = (b11 > 0, b12 > 0) and beta2 > 0; got {beta1}, {beta2}")
        self.beta1, self.beta2 = b1, float(beta2)
        if delta_u1 is not None and not (0 <= delta_u1 < 1):
            raise GainError(f"delta_u1 must be in [0, 1); got {delta_u1}")
        self.delta_u1_const = delta_u1
        self.smooth_r = float(smooth_r)
        self.initialize = initialize
        self._yd_raw = self._make_yd(yd, t_symbol)
        self._yd_cache: dict[float, list] = {}
        m1, m2 = S.m1, S.m2
        self._U2T = np.zeros((m2, m1))
        self._U2T[:m1] = np.eye(m1)
        self._N2 = np.zeros((m2, m2 - m1))
        self._N2[m1:] = np.eye(m2 - m1)
        self._E2i = np.linalg.inv(self.E2)
        self._build()
        self._reset_done = False

    @staticmethod
    def _spd(v, m, name):
        a = np.asarray(v, dtype=float)
        A = a * np.eye(m) if a.ndim == 0 else (np.diag(a) if a.ndim == 1 else a)
        if A.shape != (m, m) or not np.allclose(A, A.T) or np.any(np.linalg.eigvalsh(A) <= 0):
            raise GainError(f"{name} must be symmetric positive definite of size {m}; got {v!r}")
        return A

    def _make_yd(self, yd, t_symbol):
        S = self.system
        m1, mb = S.m1, S.m2 - S.m1
        if callable(yd):

            def f(t):
                out = [np.atleast_1d(np.asarray(v, dtype=float)) for v in yd(t)]
                sizes = (m1, m1, m1, mb, mb)
                if len(out) != 5 or any(o.shape != (s,) for o, s in zip(out, sizes, strict=True)):
                    raise ShapeError(
                        f"yd(t) must return (yd1, dyd1, ddyd1) of size {m1} and (yd2, dyd2) of size {mb}"
                    )
                return out

            return f
        b1, b2 = yd
        b1 = [sp.sympify(e) for e in (b1 if isinstance(b1, (list, tuple)) else [b1])]
        b2 = [sp.sympify(e) for e in (b2 if isinstance(b2, (list, tuple)) else [b2])]
        if len(b1) != m1 or len(b2) != mb:
            raise ShapeError(f"yd needs {m1} block-1 and {mb} block-2 expressions; got {len(b1)}, {len(b2)}")
        b1 = [e.subs(S.user_symbols) for e in b1]
        b2 = [e.subs(S.user_symbols) for e in b2]
        if t_symbol is not None:
            b1 = [e.subs(t_symbol, S.ts) for e in b1]
            b2 = [e.subs(t_symbol, S.ts) for e in b2]
        ts = S.ts
        if any(e.free_symbols - {ts} for e in b1 + b2):
            raise SystemDefinitionError(f"yd may only depend on time; got {yd}")
        exprs = [
            b1,
            [sp.diff(e, ts) for e in b1],
            [sp.diff(e, ts, 2) for e in b1],
            b2,
            [sp.diff(e, ts) for e in b2],
        ]
        fn = sp.lambdify(ts, exprs, modules="numpy")
        return lambda t: [np.asarray(v, dtype=float).reshape(-1) for v in fn(t)]

    # -- symbolic step 1 -------------------------------------------------------------------------
    def _build(self) -> None:
        S = self.system
        m1, p = S.m1, S.p
        x1 = sp.Matrix(S.x1s)
        P = sp.Matrix(sp.symbols(f"thp1:{p + 1}", real=True))
        Y = sp.Matrix(sp.symbols(f"yt1_1:{m1 + 1}", real=True))
        dY = sp.Matrix(sp.symbols(f"dyt1_1:{m1 + 1}", real=True))
        E1, Q1 = sp.Matrix(self.E1), sp.Matrix(self.Q1)
        E1i = E1.inv()
        L1 = S.B10 + sum((P[j] * S.B1j[j] for j in range(p)), sp.zeros(m1, m1))
        L1i = L1.inv() if m1 > 1 else sp.Matrix([[1 / L1[0, 0]]])
        z1 = x1 - Y
        a1a = L1i * (dY - S.f1 - S.F1 * P - E1i * Q1 * z1)

        def G1(v):
            return sp.Matrix.hstack(*[S.B1j[j] * v for j in range(p)]) if p else sp.zeros(m1, 0)

        if self.mode == "AC":
            a1 = a1a
            h1 = sp.Integer(0)
            du = sp.Integer(0)
        else:
            h1 = (
                sp.Float(self.theta_M) * _snorm(E1 * (S.F1 + G1(a1a)), self.smooth_r)
                + _snorm(E1 * S.D1, self.smooth_r) * S.delta1
            )
            if self.delta_u1_const is not None:
                du = sp.Float(self.delta_u1_const)
            else:
                du = sum(
                    (
                        sp.Float(self.theta_Mv[j]) * _snorm(E1 * S.B1j[j] * L1i * E1i, self.smooth_r)
                        for j in range(p)
                        if S.B1j[j] != sp.zeros(m1, m1)
                    ),
                    sp.Integer(0),
                )
            a1 = a1a - sp.Float(self.kz1) / (1 - du) * h1**2 * L1i * E1i * z1
        args = [list(S.x1s), list(P), list(Y), list(dY), S.ts]
        outs = [
            a1,
            a1.jacobian(x1),
            a1.jacobian(P),
            a1.jacobian(Y),
            a1.jacobian(dY),
            sp.diff(a1, S.ts),
            h1,
            du,
        ]
        self._step1 = sp.lambdify(args, outs, modules="numpy", cse=True)
        self._sym = {"alpha1": a1, "h1": h1, "delta_u1": du, "x1": x1, "P": P, "Y": Y, "dY": dY}

    # -- numeric ---------------------------------------------------------------------------------
    def step1(self, x1, theta_hat, yt1, dyt1, t: float) -> dict[str, np.ndarray]:
        r"""Step 1 at a point: :math:`\alpha_1` (6.8) and its partial derivatives.

        Returns ``alpha1`` (m1,), ``dx1`` (m1, m1), ``dtheta`` (m1, p) (through :math:`\pi`), ``dyt1``,
        ``ddyt1`` (m1, m1) (w.r.t. the filter states :math:`y_{t1}, \dot y_{t1}`), ``dt`` (m1,), ``h1``
        and ``delta_u1``.
        """
        m1, p = self.system.m1, self.system.p
        P, dP = self._proj(np.asarray(theta_hat, dtype=float))
        a1, Ax, AP, AY, AdY, At, h1, du = self._step1(
            list(map(float, x1)), list(map(float, P)), list(map(float, yt1)), list(map(float, dyt1)), float(t)
        )
        return {
            "alpha1": np.asarray(a1, dtype=float).reshape(m1),
            "dx1": np.asarray(Ax, dtype=float).reshape(m1, m1),
            "dtheta": np.asarray(AP, dtype=float).reshape(m1, p) * dP,
            "dyt1": np.asarray(AY, dtype=float).reshape(m1, m1),
            "ddyt1": np.asarray(AdY, dtype=float).reshape(m1, m1),
            "dt": np.asarray(At, dtype=float).reshape(m1),
            "h1": float(h1),
            "delta_u1": float(du),
        }

    def _yd(self, t: float) -> list:
        """Desired outputs at t, memoized over the few instants one period uses (RK4 stages)."""
        v = self._yd_cache.get(t)
        if v is None:
            if len(self._yd_cache) > 8:
                self._yd_cache.clear()
            v = self._yd_cache[t] = self._yd_raw(t)
        return v

    def _proj(self, th):
        if self.mode == "AC":
            return th.copy(), np.ones_like(th)
        return self.pi(th), self.pi.derivative(th, 1)

    def _filters_rhs(self, t, s):
        m1 = self.system.m1
        yd1, dyd1, ddyd1, yd2, dyd2 = self._yd(t)
        y1, dy1, y2 = s[:m1], s[m1 : 2 * m1], s[2 * m1 :]
        ddy1 = ddyd1 + self.beta1[0] * (dyd1 - dy1) + self.beta1[1] * (yd1 - y1)
        dy2 = dyd2 + self.beta2 * (yd2 - y2)
        return np.concatenate([dy1, ddy1, dy2])

    @property
    def control_dt(self) -> float:
        """The sampling period [s] (``dt``; :class:`~arc_pin.protocols.Controller`)."""
        return self.dt

    def reset(self, t0: float, y) -> None:
        r"""Initialize :math:`\hat\theta` and the filters by (6.11), (6.14), (6.28): :math:`z(0) = 0`."""
        S = self.system
        x = state_of(y)
        if x.shape != (S.m1 + S.m2,):
            raise ShapeError(f"x0 must have shape ({S.m1 + S.m2},); got {x.shape}")
        self.theta_hat = self.theta_hat0.copy()
        x1, x2 = x[: S.m1], x[S.m1 :]
        M = S.evaluate(x1, x2, t0)
        P, _ = self._proj(self.theta_hat)
        B1 = M["B10"] + sum(P[j] * M["B1j"][j] for j in range(S.p))
        if self.initialize:
            dy1 = M["f1"] + M["F1"] @ P + B1 @ x2[: S.m1]  # (6.14): the estimated dy1(0)
            self.s = np.concatenate([x1, dy1, x2[S.m1 :]])
        else:
            yd1, dyd1, _, yd2, _ = self._yd(t0)
            self.s = np.concatenate([yd1, dyd1, yd2])
        self._sig: dict[str, np.ndarray] = {}
        self._reset_done = True

    def control(self, t: float, x) -> tuple[np.ndarray, dict]:
        """Input and signals at (t, x) without advancing the internal states."""
        S = self.system
        m1, m2, p = S.m1, S.m2, S.p
        x = np.asarray(x, dtype=float)
        x1, x2 = x[:m1], x[m1:]
        v = x2[:m1]
        th = self.theta_hat
        P, dP = self._proj(th)
        s = self.s
        y1, dy1, y2 = s[:m1], s[m1 : 2 * m1], s[2 * m1 :]
        ds = self._filters_rhs(t, s)
        ddy1, dy2 = ds[m1 : 2 * m1], ds[2 * m1 :]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            a1, Ax, AP, AY, AdY, At, h1, du = self._step1(list(x1), list(P), list(y1), list(dy1), float(t))
        a1 = np.asarray(a1, dtype=float).reshape(m1)
        Ax = np.asarray(Ax, dtype=float).reshape(m1, m1)
        Ath = np.asarray(AP, dtype=float).reshape(m1, p) * dP
        AY = np.asarray(AY, dtype=float).reshape(m1, m1)
        AdY = np.asarray(AdY, dtype=float).reshape(m1, m1)
        At = np.asarray(At, dtype=float).reshape(m1)
        if not (np.all(np.isfinite(a1)) and np.all(np.isfinite(Ax)) and np.all(np.isfinite(Ath))):
            raise NonFiniteError(
                f"alpha_1 (6.8) is not finite at t = {t} (L1 = B1(theta_hat_pi) singular? "
                f"theta_hat = {th.tolist()})"
            )
        if self.mode != "AC" and not float(du) < 1.0:
            raise SystemDefinitionError(
                f"delta_u1 = {float(du):.3g} >= 1 at t = {t}: the input-channel "
                f"uncertainty is too large for (6.8)"
            )
        M = S.evaluate(x1, x2, t)
        B1j = M["B1j"]

        B1s = np.stack(B1j, axis=2)  # (m1, m1, p)

        def G1(w):
            return np.einsum("ikj,k->ij", B1s, w)

        def G1l(w):
            return np.einsum("kij,k->ij", B1s, w)

        U2T, N2, E2i = self._U2T, self._N2, self._E2i
        E1, E2 = self.E1, self.E2
        z1 = x1 - y1
        z2 = x2 - np.concatenate([a1, y2])
        L1 = M["B10"] + sum(P[j] * B1j[j] for j in range(p))
        Fv = M["F1"] + G1(v)
        phi2 = M["F2"] - U2T @ Ax @ Fv + E2i @ U2T @ G1l(E1 @ z1)
        tau1 = -(M["F1"] + G1(a1)).T @ E1 @ z1
        tau2 = tau1 - phi2.T @ E2 @ z2
        rate = -self.gamma * tau2 if self.mode != "DRC" else np.zeros(p)
        da1 = Ax @ (M["f1"] + M["B10"] @ v + Fv @ P) + Ath @ rate + AY @ dy1 + AdY @ ddy1 + At
        if self.mode == "AC":
            h2 = 0.0
        else:
            h2 = (
                self.theta_M * np.linalg.norm(E2 @ phi2)
                + np.linalg.norm(E2 @ U2T @ Ax @ M["D1"].reshape(m1, -1)) * M["delta1"]
                + np.linalg.norm(E2 @ M["D2"].reshape(m2, -1)) * M["delta2"]
            )
        rhs = (
            -M["f2"]
            - M["F2"] @ P
            + U2T @ da1
            + N2 @ dy2
            - E2i @ U2T @ L1.T @ E1 @ z1
            - E2i @ self.Q2 @ z2
            - self.kz2 * h2**2 * (E2i @ z2)
        )
        B2 = M["B2"].reshape(m2, m2)
        try:
            u = np.linalg.solve(B2, rhs)
        except np.linalg.LinAlgError:
            raise NonFiniteError(f"B2(x) is singular at t = {t}: the control is undefined") from None
        if not np.all(np.isfinite(u)):
            raise NonFiniteError(
                f"the control is not finite at t = {t} (L1 = B1(theta_hat_pi) singular? "
                f"theta_hat = {th.tolist()})"
            )
        yd = self._yd(t)
        sig = {
            "z": np.concatenate([z1, z2]),
            "e": np.concatenate([x1 - yd[0], x2[m1:] - yd[3]]),
            "theta_hat": th.copy(),
            "theta_hat_pi": np.asarray(P, dtype=float),
            "h": np.array([float(h1), float(h2)]),
            "delta_u1": np.array([float(du)]),
            "tau": tau2,
            "_rate": rate,
            "_ds": ds,
        }
        return u, sig

    def step(self, t: float, y) -> np.ndarray:
        r"""Input held on one period; :math:`\hat\theta` by forward Euler of (6.35), filters by RK4."""
        xv = state_of(y)
        S = self.system
        if xv.shape != (S.m1 + S.m2,):
            raise ShapeError(f"state must have shape ({S.m1 + S.m2},); got {xv.shape}")
        if not np.all(np.isfinite(xv)):
            raise NonFiniteError(f"state is not finite at t = {t}: {xv}")
        if not self._reset_done:
            self.reset(t, xv)
        u, sig = self.control(t, xv)
        rate, _ = sig.pop("_rate"), sig.pop("_ds")
        self._sig = sig
        self.theta_hat = self.theta_hat + self.dt * rate
        self.s = rk4(self._filters_rhs, t, self.s, self.dt)
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """``z`` = [z1; z2], ``e`` = y - yd, ``theta_hat``, ``theta_hat_pi``, ``h``, ``delta_u1``, ``tau``."""
        return self._sig

    def lyapunov(self, z, theta_hat, theta) -> float:
        r""":math:`V = \tfrac12 z_1^TE_1z_1 + \tfrac12 z_2^TE_2z_2 + V_\theta` (6.22), (6.29) with M = I."""
        S = self.system
        z = np.asarray(z, dtype=float)
        z1, z2 = z[: S.m1], z[S.m1 :]
        v = 0.5 * float(z1 @ self.E1 @ z1 + z2 @ self.E2 @ z2)
        if self.mode == "ARC":
            return v + self.pi.lyapunov(theta_hat, theta, self.gamma)
        if self.mode == "AC":
            d = np.asarray(theta_hat) - np.asarray(theta)
            return v + 0.5 * float(np.sum(d * d / self.gamma))
        return v


# --- the §6.3 example --------------------------------------------------------------------------------
def section_6_3_system(d1M: float = 2.0, d2M: float = 2.0) -> MimoSemiStrictSystem:
    r"""Plant (6.40) of §6.3 with the bounds of the text.

    :math:`\dot x_1 = \theta_1x_1^2 + \theta_2x_{2,1} + \Delta_1`,
    :math:`\dot x_2 = [(x_1^2 + x_{2,1}^2)\sin^3t;\ x_1^3 + 5x_{2,2}]\theta_1 + u + [x_1; x_{2,2}]\Delta_2`,
    :math:`y = [x_1, x_{2,2}]`, :math:`\theta_1 \in [-1, 1]`, :math:`\theta_2 \in [10, 15]`,
    :math:`\delta_i = d_{iM}`.
    """
    x1, x21, x22, t = sp.symbols("x1 x21 x22 t", real=True)
    th1, th2 = sp.symbols("theta1 theta2", real=True)
    return MimoSemiStrictSystem(
        [x1],
        [x21, x22],
        t,
        [th1, th2],
        f1=[0],
        F1=[[x1**2, 0]],
        B1=[[th2]],
        D1=[[1]],
        delta1=d1M,
        f2=[0, 0],
        F2=[[(x1**2 + x21**2) * sp.sin(t) ** 3, 0], [x1**3 + 5 * x22, 0]],
        B2=sp.eye(2),
        D2=[[x1], [x22]],
        delta2=d2M,
        theta_min=[-1.0, 10.0],
        theta_max=[1.0, 15.0],
    )


def section_6_3_disturbance(d1: float, d2: float, r1: float = 2.0, r2: float = 3.0) -> Callable:
    r"""The disturbances (6.41), read with :math:`x_2 \to x_{2,1}` (U5 of docs/readings.md).

    :math:`\Delta_1 = d_1\sin(r_1x_{2,1})`, :math:`\Delta_2 = d_2\cos(r_2x_1x_{2,1})`.
    """
    return lambda x, t: (np.array([d1 * np.sin(r1 * x[1])]), np.array([d2 * np.cos(r2 * x[0] * x[1])]))
