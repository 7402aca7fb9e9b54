r"""Chapter 3: backstepping ARC of SISO nonlinear systems in semi-strict feedback form.

The plant class (3.1)-(3.2), of any relative degree :math:`n`:

.. math::
    \dot x_i = x_{i+1} + \theta^T\varphi_i(\bar x_i, t) + \Delta_i(x, t),\ 1 \le i < n, \qquad
    \dot x_n = \beta(x)u + \theta^T\varphi_n(x, t) + \Delta_n(x, t), \qquad y = x_1,

with :math:`\theta \in \Omega_\theta = \{\theta_{min} < \theta < \theta_{max}\}` and
:math:`|\Delta_i| \le \delta_i(\bar x_i, t)` ("semi-strict": the *bound* only depends on
:math:`\bar x_i = [x_1..x_i]`).

The law is built symbolically (SymPy) from the user's :math:`\varphi_i`, :math:`\beta`,
:math:`\delta_i` and lambdified to plain floating-point code once. The library differentiates the
virtual controls; nothing is hand-derived per example. The design is the tuning-function
backstepping of (3.7)-(3.37) written in the original coordinates (reading U4 of docs/readings.md, which
avoids the sign ambiguity of the printed p-terms; for :math:`n = 2` it is (3.8), (3.17), (3.23) exactly):

.. math::
    z_1 &= x_1 - x_{1d},\quad z_i = x_i - \alpha_{i-1}(\bar x_{i-1}, \hat\theta, t), \\
    \omega_i &= \varphi_i - \sum_{k<i}\frac{\partial\alpha_{i-1}}{\partial x_k}\varphi_k,\qquad
    \tau_i = \sum_{k\le i} w_k z_k\omega_k \quad (3.12),(3.22), \\
    h_i &= \theta_M^T|\omega_i| + \delta_i
      + \sum_{k<i}\Big|\frac{\partial\alpha_{i-1}}{\partial x_k}\Big|\delta_k
    \quad (3.10),(3.19),(3.33), \\
    \alpha_i &= -\frac{w_{i-1}}{w_i}z_{i-1} - k_i z_i - h_i\tanh\frac{\kappa h_i z_i}{\varepsilon_i}
      - \hat\theta_\pi^T\omega_i + \sum_{k<i}\frac{\partial\alpha_{i-1}}{\partial x_k}x_{k+1}
      + \frac{\partial\alpha_{i-1}}{\partial t} + \frac{\partial\alpha_{i-1}}{\partial\hat\theta}\Gamma\tau_i
      + \Big(\sum_{k=2}^{i-1} w_k z_k\frac{\partial\alpha_{k-1}}{\partial\hat\theta}\Big)\Gamma\omega_i, \\
    u &= \alpha_n/\beta(x)\ (3.36), \qquad \dot{\hat\theta} = \Gamma\tau_n\ (3.37),

with :math:`\hat\theta_\pi = \pi(\hat\theta)` the smooth projection (3.54) and :math:`\theta_M =
\theta_{max} - \theta_{min} + \varepsilon_\theta`. Here :math:`\partial/\partial t` is the total
derivative through the explicit time *and* the reference-filter states
:math:`x_{1d}, \dot x_{1d}, \ldots` (3.43), and :math:`\partial/\partial\hat\theta` includes the chain
rule through :math:`\pi` (factors :math:`\pi'`, :math:`\pi''`). With
:math:`V = \sum_i \tfrac12 w_i z_i^2 + V_\theta` (3.5) this gives
:math:`\dot V = -\sum_i w_i z_i[k_i z_i + h_i\tanh(\kappa h_i z_i/\varepsilon_i) - \tilde\Delta_i]`, so
:math:`\dot V \le -\sum w_i k_i z_i^2` when :math:`\Delta \equiv 0` (3.42).

Absolute values in :math:`h_i`, :math:`i < n`, are replaced by the smooth :math:`A_s(v) = \sqrt{v^2 + r}`
(3.11) so that :math:`h_i` can be differentiated; a factor SymPy proves non-negative (e.g.
:math:`x_1^2`) is used as it is, so :math:`h_1 = 4x_1^2 + 2` of §3.5 comes out exactly.

Controllers: ``"ARC"``; ``"DRC"`` (the same law with adaptation off, :math:`\Gamma = 0`, so every
:math:`\partial\alpha/\partial\hat\theta` term vanishes); ``"AC"`` (:math:`h_i = 0`, :math:`\pi` the
identity: the tuning-function adaptive law of Krstić et al. [62]).

Relative degree: the law needs :math:`\pi^{(n-1)}`; the smooth projection (3.54) of
:mod:`arc_pin.control.projection` provides :math:`\pi'` and :math:`\pi''`, so ARC supports
:math:`n \le 3` (AC and DRC any :math:`n`); a larger :math:`n` raises
:class:`~arc_pin.errors.SystemDefinitionError`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from arc_pin.control.projection import SmoothProjection, SmoothProjectionCk
from arc_pin.control.robust import KAPPA
from arc_pin.errors import BoundsError, GainError, NonFiniteError, ShapeError, SystemDefinitionError
from arc_pin.protocols import state_of
from arc_pin.simulation.integrators import rk4
from arc_pin.simulation.plants.statespace import StateSpacePlant

MODES = ("ARC", "DRC", "AC")


def _sympify_matrix(rows, n: int, p: int, name: str) -> list[list[sp.Expr]]:
    if len(rows) != n:
        raise ShapeError(f"{name} must have one entry per state (n = {n}); got {len(rows)}")
    out = []
    for i, r in enumerate(rows):
        r = list(r) if isinstance(r, (list, tuple, sp.Matrix, np.ndarray)) else [r]
        if len(r) != p:
            raise ShapeError(f"{name}[{i}] must have p = {p} entries (one per parameter); got {len(r)}")
        out.append([sp.sympify(v) for v in r])
    return out


class SemiStrictFeedbackSystem:
    r"""A SISO system in semi-strict feedback form (3.1), defined with SymPy.

    Args:
        x: the state symbols :math:`x_1..x_n` (SymPy symbols).
        t: the time symbol.
        phi: the regressors, ``phi[i]`` a length-p sequence of SymPy expressions in
            :math:`x_1..x_{i+1}, t`; or a callable ``phi(x, t)`` returning that list.
        beta: :math:`\beta(x)` (non-zero), SymPy expression (or constant).
        theta_min: :math:`\theta_{min}`, shape (p,).
        theta_max: :math:`\theta_{max}`, shape (p,).
        delta: bounds :math:`\delta_i(\bar x_i, t)`, length n (constants or SymPy expressions); default 0.

    Raises:
        ShapeError: wrong number of regressors, parameters or bounds.
        BoundsError: :math:`\theta_{min} \ge \theta_{max}`.
        SystemDefinitionError: :math:`\varphi_i` or :math:`\delta_i` depends on :math:`x_j`, :math:`j > i`
            (not semi-strict feedback), an unknown symbol appears, or :math:`\beta` is identically 0.
    """

    def __init__(self, x: Sequence[sp.Symbol], t: sp.Symbol, phi, beta, theta_min, theta_max, delta=None):
        x = list(x)
        if not x or not all(isinstance(s, sp.Symbol) for s in x) or not isinstance(t, sp.Symbol):
            raise SystemDefinitionError("x must be a non-empty sequence of SymPy symbols, t a SymPy symbol")
        self.n = len(x)
        lo = np.atleast_1d(np.asarray(theta_min, dtype=float))
        up = np.atleast_1d(np.asarray(theta_max, dtype=float))
        if lo.ndim != 1 or lo.shape != up.shape:
            raise ShapeError(
                f"theta_min and theta_max must be 1-D of equal length; got {lo.shape}, {up.shape}"
            )
        if np.any(lo >= up):
            raise BoundsError(f"expected theta_min < theta_max componentwise; got {lo} and {up}")
        self.theta_min, self.theta_max = lo, up
        self.p = lo.size
        # internal real symbols so that SymPy can decide signs (x1**2 >= 0)
        self.xs = sp.symbols(f"x1:{self.n + 1}", real=True)
        self.ts = sp.Symbol("t", real=True)
        sub = dict(zip(x, self.xs, strict=True))
        sub[t] = self.ts
        self.user_symbols = dict(sub)  #: the user's symbols -> the internal real ones
        if callable(phi):
            phi = phi(tuple(x), t)
        rows = _sympify_matrix(phi, self.n, self.p, "phi")
        self.phi = [[v.subs(sub) for v in r] for r in rows]
        self.beta = sp.sympify(beta).subs(sub)
        if self.beta == 0:
            raise SystemDefinitionError("beta(x) must be non-zero")
        d = [0] * self.n if delta is None else list(delta)
        if len(d) != self.n:
            raise ShapeError(f"delta must have n = {self.n} entries; got {len(d)}")
        self.delta = [sp.sympify(v).subs(sub) for v in d]
        allowed_all = set(self.xs) | {self.ts}
        for i in range(self.n):
            allowed = set(self.xs[: i + 1]) | {self.ts}
            for name, exprs in (("phi", self.phi[i]), ("delta", [self.delta[i]])):
                for e in exprs:
                    extra = e.free_symbols - allowed
                    if extra - allowed_all:
                        raise SystemDefinitionError(
                            f"{name}[{i}] contains unknown symbols {sorted(map(str, extra - allowed_all))}; "
                            f"only the states and t are allowed"
                        )
                    if extra:
                        raise SystemDefinitionError(
                            f"{name}[{i}] depends on {sorted(map(str, extra))}: not semi-strict feedback; "
                            f"{name}_{i + 1} may only depend on x1..x{i + 1} and t (3.1)-(3.2)"
                        )
        extra = self.beta.free_symbols - allowed_all
        if extra:
            raise SystemDefinitionError(f"beta contains unknown symbols {sorted(map(str, extra))}")
        args = (list(self.xs), self.ts)
        self._phi_num = sp.lambdify(args, [list(r) for r in self.phi], modules="numpy")
        self._beta_num = sp.lambdify(args, self.beta, modules="numpy")

    def regressors(self, x, t: float) -> np.ndarray:
        r""":math:`[\varphi_1 \ldots \varphi_n]` at (x, t), shape (n, p)."""
        return np.asarray(self._phi_num(list(x), t), dtype=float).reshape(self.n, self.p)

    def beta_value(self, x, t: float = 0.0) -> float:
        r""":math:`\beta(x)`."""
        return float(self._beta_num(list(x), t))

    def plant(self, theta, disturbance: Callable | None = None) -> Callable:
        r"""The true plant :math:`f(t, x, u)` (3.1) with parameters ``theta`` and :math:`\Delta(x, t)`.

        Args:
            theta: true :math:`\theta`, shape (p,).
            disturbance: callable ``(x, t) -> (n,)`` giving :math:`\Delta_i`, or ``None``.
        """
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        if th.shape != (self.p,):
            raise ShapeError(f"theta must have shape ({self.p},); got {th.shape}")
        n = self.n

        def f(t, x, u):
            dx = self.regressors(x, t) @ th
            dx[: n - 1] += x[1:]
            dx[n - 1] += self.beta_value(x, t) * u[0]
            if disturbance is not None:
                dx = dx + np.asarray(disturbance(x, t), dtype=float)
            return dx

        return f

    def as_plant(self, theta, disturbance: Callable | None = None) -> StateSpacePlant:
        r"""The true plant :meth:`plant` as a :class:`~arc_pin.simulation.plants.statespace.StateSpacePlant`.

        What :func:`arc_pin.simulate` runs: ``simulate(system.as_plant(theta), controller, t_final,
        x0=x0)``. Arguments as for :meth:`plant`.
        """
        return StateSpacePlant(self.plant(theta, disturbance), self.n, nu=1)


def _sabs(e: sp.Expr, r: float, exact: bool) -> sp.Expr:
    """|e| if SymPy knows its sign, else the smooth A_s(e) = sqrt(e^2 + r) (3.11) (or Abs if exact)."""
    if e == 0:
        return sp.Integer(0)
    if e.is_nonnegative:
        return e
    if e.is_nonpositive:
        return -e
    return sp.Abs(e) if exact or r == 0 else sp.sqrt(e**2 + r)


class BacksteppingController:
    r"""ARC / DRC / AC of chapter 3 for a :class:`SemiStrictFeedbackSystem`, sampled-data.

    Args:
        system: the plant class.
        yd: desired output, a SymPy expression in ``t_symbol`` (differentiated n times) or a callable
            ``t -> (n+1,)`` returning :math:`y_d, \dot y_d, \ldots, y_d^{(n)}`.
        t_symbol: the time symbol used in ``yd`` when it is an expression (default: the system's).
        mode: ``"ARC"``, ``"DRC"`` or ``"AC"``.
        k: gains :math:`k_i > 0`, shape (n,).
        eps: accuracies :math:`\varepsilon_i > 0`, shape (n,), numbers or SymPy expressions of t.
        w: weights :math:`w_i > 0` (:math:`w_1 = 1`), shape (n,) (default ones).
        gamma: adaptation rates :math:`\Gamma = \mathrm{diag}(\gamma)`, shape (p,).
        theta_hat0: initial estimate, shape (p,).
        eps_theta: smooth projection margin :math:`\varepsilon_\theta`, shape (p,) or scalar. The map is
            (3.54) for n <= 2 and :class:`~arc_pin.control.projection.SmoothProjectionCk` (C^n) for n >= 3,
            because (3.54) is only C^1 and (3.3) needs :math:`\pi^{(n-1)}` continuous and bounded.
        filter_beta: coefficients :math:`\beta_1..\beta_n` of the reference filter (3.43)
            (:math:`s^n + \beta_1 s^{n-1} + \ldots + \beta_n` Hurwitz), or ``None`` to use
            :math:`x_{1d} = y_d` directly.
        initialize: trajectory initialization (3.48) of the filter so that :math:`z(0) = 0` (Lemma 2).
        smooth_abs_r: :math:`r` of :math:`A_s(v) = \sqrt{v^2 + r}` used in :math:`h_i`, :math:`i < n`.
        exact_abs_last: use :math:`|\cdot|` in :math:`h_n` (no derivative of :math:`h_n` is needed),
            as (3.55).
        dt: sampling period [s].

    Raises:
        SystemDefinitionError: unknown mode.
        GainError: non-positive gains, weights, accuracies or rates, or a non-Hurwitz filter.
        ShapeError: wrongly sized gains or estimates.
    """

    def __init__(
        self,
        system: SemiStrictFeedbackSystem,
        yd,
        *,
        t_symbol: sp.Symbol | None = None,
        mode: str = "ARC",
        k=None,
        eps=None,
        w=None,
        gamma=None,
        theta_hat0=None,
        eps_theta=1.0,
        filter_beta=None,
        initialize: bool = True,
        smooth_abs_r: float = 1e-4,
        exact_abs_last: bool = True,
        dt: float = 1e-3,
    ):
        if mode not in MODES:
            raise SystemDefinitionError(f"mode must be one of {MODES}; got {mode!r}")
        n, p = system.n, system.p
        self.system, self.mode, self.n, self.p = system, mode, n, p
        self.k = self._vec(k if k is not None else 1.0, n, "k")
        self.w = self._vec(w if w is not None else 1.0, n, "w")
        if self.w[0] != 1.0:
            raise GainError(f"w_1 must be 1 (3.20); got {self.w[0]}")
        self.gamma = self._vec(gamma if gamma is not None else 1.0, p, "gamma")
        eps = [0.1] * n if eps is None else (list(eps) if np.ndim(eps) else [eps] * n)
        if len(eps) != n:
            raise ShapeError(f"eps must have n = {n} entries; got {len(eps)}")
        self.eps_expr = []
        for e in eps:
            ee = sp.sympify(e)
            if ee.is_number and not float(ee) > 0:
                raise GainError(f"eps_i must be > 0; got {e}")
            ee = ee.subs(system.user_symbols)
            self.eps_expr.append(ee.subs(t_symbol, system.ts) if t_symbol is not None else ee)
            if self.eps_expr[-1].free_symbols - {system.ts}:
                raise SystemDefinitionError(f"eps may only depend on time; got {e}")
        th0 = np.zeros(p) if theta_hat0 is None else np.atleast_1d(np.asarray(theta_hat0, dtype=float))
        if th0.shape != (p,):
            raise ShapeError(f"theta_hat0 must have shape ({p},); got {th0.shape}")
        if not np.all(np.isfinite(th0)):
            raise NonFiniteError(f"theta_hat0 must be finite; got {th0}")
        if mode == "DRC" and not (np.all(th0 >= system.theta_min) and np.all(th0 <= system.theta_max)):
            raise BoundsError(
                f"DRC freezes theta_hat0, which must lie in [{system.theta_min}, "
                f"{system.theta_max}] for the bounds h_i to hold; got {th0}"
            )
        self.theta_hat0 = th0
        # (3.3) needs pi^(j) bounded (and, for a continuous control, continuous) up to j = n - 1. The map
        # (3.54) of the dissertation's n = 2 example is C^1 only, so n >= 3 uses the C^n polynomial map.
        self.pi = (
            SmoothProjection(system.theta_min, system.theta_max, eps_theta)
            if n <= 2
            else SmoothProjectionCk(system.theta_min, system.theta_max, eps_theta, k=n - 1)
        )
        self.theta_M = system.theta_max - system.theta_min + self.pi.eps
        if filter_beta is not None:
            fb = np.atleast_1d(np.asarray(filter_beta, dtype=float))
            if fb.shape != (n,):
                raise ShapeError(f"filter_beta must have n = {n} entries; got {fb.shape}")
            if np.any(np.real(np.roots(np.r_[1.0, fb])) >= 0):
                raise GainError(f"reference filter s^n + beta_1 s^(n-1) + ... must be Hurwitz; got {fb}")
            self.filter_beta: np.ndarray | None = fb
        else:
            self.filter_beta = None
        self.initialize = initialize
        self.dt = float(dt)
        self._yd = self._make_yd(yd, t_symbol)
        self.smooth_abs_r, self.exact_abs_last = float(smooth_abs_r), exact_abs_last
        self._build()
        self._reset_done = False

    @staticmethod
    def _vec(v, m: int, name: str) -> np.ndarray:
        a = np.asarray(v, dtype=float)
        a = np.full(m, float(a)) if a.ndim == 0 else a.reshape(-1)
        if a.shape != (m,):
            raise ShapeError(f"{name} must be a scalar or have {m} entries; got {np.shape(v)}")
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise GainError(f"{name} must be finite and > 0; got {a}")
        return a

    def _make_yd(self, yd, t_symbol):
        n = self.n
        if callable(yd) and not isinstance(yd, sp.Basic):

            def f(t):
                v = np.asarray(yd(t), dtype=float).reshape(-1)
                if v.shape != (n + 1,):
                    raise ShapeError(
                        f"yd(t) must return its value and n = {n} derivatives, "
                        f"shape ({n + 1},); "
                        f"got {v.shape}"
                    )
                return v

            return f
        ts = t_symbol if t_symbol is not None else self.system.ts
        e = sp.sympify(yd).subs(self.system.user_symbols)
        if t_symbol is not None:
            e = e.subs(t_symbol, self.system.ts)
        ts = self.system.ts
        if e.free_symbols - {ts}:
            raise SystemDefinitionError(f"yd may only depend on time; got {yd}")
        derivs = [e]
        for _ in range(n):
            derivs.append(sp.diff(derivs[-1], ts))
        g = sp.lambdify(ts, derivs, modules="numpy")
        return lambda t: np.asarray(g(t), dtype=float)

    # -- symbolic construction -------------------------------------------------------------------
    def _build(self) -> None:
        S, n, p = self.system, self.n, self.p
        xs, ts = list(S.xs), S.ts
        P = list(sp.symbols(f"thp1:{p + 1}", real=True))  # theta_hat_pi
        nd = max(n - 1, 1)
        D = [list(sp.symbols(f"d{m}_1:{p + 1}", real=True)) for m in range(1, nd + 1)]  # pi^(m)
        R = list(sp.symbols(f"r0:{n + 1}", real=True))  # x1d, x1d', ..., x1d^(n)
        adapt = self.mode != "DRC"
        G = [sp.Float(g) if adapt else sp.Integer(0) for g in self.gamma]
        robust = self.mode != "AC"
        thM = [sp.Float(v) for v in self.theta_M]

        def d_theta(a: sp.Expr) -> list[sp.Expr]:
            """∂a/∂θ̂ through θ̂π = π(θ̂) and the π-derivative symbols."""
            out = []
            for j in range(p):
                g = sp.diff(a, P[j]) * D[0][j]
                for m in range(nd - 1):
                    g += sp.diff(a, D[m][j]) * D[m + 1][j]
                out.append(g)
            return out

        def d_time(a: sp.Expr) -> sp.Expr:
            """Known time derivative through t and the reference states (3.43)."""
            return sp.diff(a, ts) + sum(sp.diff(a, R[m]) * R[m + 1] for m in range(n))

        z: list[sp.Expr] = []
        omega: list = []
        alphas: list[sp.Expr] = []
        dalpha_dth: list = []
        h_list: list[sp.Expr] = []
        tau = [sp.Integer(0)] * p
        alpha_prev = R[0]
        for i in range(n):
            zi = xs[i] - alpha_prev
            dax = [sp.diff(alpha_prev, xs[k]) for k in range(i)]
            om = [S.phi[i][j] - sum(dax[k] * S.phi[k][j] for k in range(i)) for j in range(p)]
            last = i == n - 1
            if robust:
                hi = (
                    sum(
                        thM[j] * _sabs(om[j], self.smooth_abs_r, last and self.exact_abs_last)
                        for j in range(p)
                    )
                    + S.delta[i]
                    + sum(
                        _sabs(dax[k], self.smooth_abs_r, last and self.exact_abs_last) * S.delta[k]
                        for k in range(i)
                    )
                )
            else:
                hi = sp.Integer(0)
            tau = [tau[j] + sp.Float(self.w[i]) * zi * om[j] for j in range(p)]
            ai = (
                -sp.Float(self.k[i]) * zi
                - hi * sp.tanh(KAPPA * hi * zi / self.eps_expr[i])
                - sum(P[j] * om[j] for j in range(p))
                + sum(dax[k] * xs[k + 1] for k in range(i))
                + d_time(alpha_prev)
            )
            if i >= 1:
                ai += -sp.Float(self.w[i - 1] / self.w[i]) * z[i - 1]
                dth = dalpha_dth[i - 1]
                ai += sum(dth[j] * G[j] * tau[j] for j in range(p))
                # cross term (Σ_{k=2}^{i-1} w_k z_k ∂α_{k-1}/∂θ̂) Γ ω_i
                for kk in range(1, i):
                    dk = dalpha_dth[kk - 1]
                    ai += sp.Float(self.w[kk]) * z[kk] * sum(dk[j] * G[j] * om[j] for j in range(p))
            z.append(zi)
            omega.append(om)
            h_list.append(hi)
            alphas.append(ai)
            dalpha_dth.append(d_theta(ai) if i < n - 1 else [sp.Integer(0)] * p)
            alpha_prev = ai
        self._sym = {
            "x": xs,
            "t": ts,
            "P": P,
            "D": D,
            "R": R,
            "z": z,
            "omega": omega,
            "alpha": alphas,
            "h": h_list,
            "tau": tau,
            "dalpha_dtheta": dalpha_dth,
        }
        args = [xs, P, [s for row in D for s in row], R, ts]
        self._args = args
        outs = [alphas[-1], z, tau, h_list]
        self._law = sp.lambdify(args, outs, modules="math", cse=True)
        # alpha_1..alpha_{n-1} (for initialization and tests)
        self._alpha_num = sp.lambdify(args, alphas, modules="math", cse=True)

    def derivative_functions(self, i: int) -> dict[str, Callable]:
        r"""Lambdified partial derivatives of :math:`\alpha_i` (1-based) for checks.

        Returns callables of ``(x, theta_hat, R, t)`` for ``"alpha"``, ``"dx"`` (shape (n,)),
        ``"dR"`` (shape (n+1,)), ``"dt"`` (explicit time) and, for :math:`i < n` (the ones the law
        uses), ``"dtheta"`` (shape (p,), through :math:`\pi`). ``R`` holds the reference-filter states
        :math:`x_{1d}, \dot x_{1d}, \ldots, x_{1d}^{(n)}`.
        """
        if not 1 <= i <= self.n:
            raise SystemDefinitionError(f"i must be in 1..{self.n}; got {i}")
        s = self._sym
        a = s["alpha"][i - 1]
        exprs = {
            "alpha": a,
            "dx": [sp.diff(a, v) for v in s["x"]],
            "dR": [sp.diff(a, v) for v in s["R"]],
            "dt": sp.diff(a, s["t"]),
        }
        if i < self.n:
            exprs["dtheta"] = s["dalpha_dtheta"][i - 1]
        fns = {k: sp.lambdify(self._args, v, modules="math", cse=True) for k, v in exprs.items()}

        def wrap(f):
            def g(x, theta_hat, R, t):
                return np.asarray(f(*self._arg_values(x, theta_hat, R, t)), dtype=float)

            return g

        return {k: wrap(f) for k, f in fns.items()}

    # -- numeric evaluation ------------------------------------------------------------------------
    def _pi_values(self, theta_hat):
        if self.mode == "AC":
            P = np.asarray(theta_hat, dtype=float)
            D = [np.ones(self.p)] + [np.zeros(self.p) for _ in range(max(self.n - 1, 1) - 1)]
        else:
            P = self.pi(theta_hat)
            D = [self.pi.derivative(theta_hat, 1)]
            for m in range(2, max(self.n - 1, 1) + 1):
                D.append(self.pi.derivative(theta_hat, m))
        return P, D

    def _arg_values(self, x, theta_hat, R, t):
        P, D = self._pi_values(np.asarray(theta_hat, dtype=float))
        return (
            list(map(float, x)),
            list(map(float, P)),
            [float(v) for d in D for v in d],
            list(map(float, R)),
            float(t),
        )

    def _ref_rhs(self, t: float, r: np.ndarray) -> np.ndarray:
        """Reference filter (3.43): x1d^(n) = yd^(n) + Σ β_k (yd^(n-k) - x1d^(n-k))."""
        y = self._yd(t)
        n, beta = self.n, self.filter_beta
        assert beta is not None  # the filter exists only with filter_beta
        top = y[n] + sum(beta[k - 1] * (y[n - k] - r[n - k]) for k in range(1, n + 1))
        return np.r_[r[1:], top]

    def _R_full(self, t: float) -> np.ndarray:
        if self.filter_beta is None:
            return self._yd(t)
        return np.r_[self.r, self._ref_rhs(t, self.r)[-1]]

    @property
    def control_dt(self) -> float:
        """The sampling period [s] (``dt``; :class:`~arc_pin.protocols.Controller`)."""
        return self.dt

    def reset(self, t0: float, y) -> None:
        r"""Initialize :math:`\hat\theta` and the reference filter.

        With ``initialize`` the filter's initial values follow (3.48) so that :math:`z(0) = 0` (Lemma 2).
        """
        x = state_of(y)
        if x.shape != (self.n,):
            raise ShapeError(f"x0 must have shape ({self.n},); got {x.shape}")
        self.theta_hat = self.theta_hat0.copy()
        if self.filter_beta is not None:
            self.r = np.asarray(self._yd(t0)[: self.n], dtype=float).copy()
            if self.initialize:
                self.r[0] = x[0]
                for i in range(1, self.n):
                    # z_{i+1} = x_{i+1} - alpha_i; alpha_i is affine in r_i with unit coefficient
                    R = np.r_[self.r, 0.0]
                    R[i] = 0.0
                    a0 = self._alpha_num(*self._arg_values(x, self.theta_hat, R, t0))[i - 1]
                    R[i] = 1.0
                    a1 = self._alpha_num(*self._arg_values(x, self.theta_hat, R, t0))[i - 1]
                    self.r[i] = (x[i] - a0) / (a1 - a0)
        self._sig: dict[str, np.ndarray] = {}
        self._reset_done = True

    def control(self, t: float, x) -> tuple[float, dict]:
        """The input and signals at (t, x) without advancing the internal states."""
        R = self._R_full(t)
        try:
            an, z, tau, h = self._law(*self._arg_values(x, self.theta_hat, R, t))
        except (ZeroDivisionError, OverflowError, ValueError) as exc:
            raise NonFiniteError(
                f"the virtual controls cannot be evaluated at t = {t} (x = {list(x)}): {exc}"
            ) from None
        b = self.system.beta_value(x, t)
        if b == 0 or not np.isfinite(b):
            raise NonFiniteError(f"beta(x) = {b} at t = {t}: the control (3.36) is undefined")
        u = float(an) / b
        if not np.isfinite(u):
            raise NonFiniteError(
                f"the control (3.36) is not finite at t = {t} (x = {list(x)}, "
                f"theta_hat = {self.theta_hat.tolist()})"
            )
        P, _ = self._pi_values(self.theta_hat)
        return u, {
            "z": np.asarray(z, dtype=float),
            "tau": np.asarray(tau, dtype=float),
            "h": np.asarray(h, dtype=float),
            "theta_hat": self.theta_hat.copy(),
            "theta_hat_pi": np.asarray(P, dtype=float),
            "x1d": np.array([R[0]]),
        }

    def step(self, t: float, y) -> np.ndarray:
        r"""Input held on one period; advances :math:`\hat\theta` (Euler, (3.37)) and the filter (RK4)."""
        xv = state_of(y)
        if xv.shape != (self.n,):
            raise ShapeError(f"state must have shape ({self.n},); got {xv.shape}")
        if not np.all(np.isfinite(xv)):
            raise NonFiniteError(f"state is not finite at t = {t}: {xv}")
        if not self._reset_done:
            self.reset(t, xv)
        u, s = self.control(t, xv)
        self._sig = s
        if self.mode != "DRC":
            self.theta_hat = self.theta_hat + self.dt * self.gamma * s["tau"]
        if self.filter_beta is not None:
            self.r = rk4(self._ref_rhs, t, self.r, self.dt)
        return np.array([u])

    def signals(self) -> dict[str, np.ndarray]:
        """``z``, ``tau``, ``h``, ``theta_hat``, ``theta_hat_pi``, ``x1d`` at the last step."""
        return self._sig

    def lyapunov(self, z, theta_hat, theta) -> float:
        r"""The Lyapunov function :math:`V = \sum_i \tfrac12 w_i z_i^2 + V_\theta` ((3.5), (3.42)).

        :math:`V_\theta` of (3.5) for ARC, :math:`\tfrac12\tilde\theta^T\Gamma^{-1}\tilde\theta` for AC,
        0 for DRC.
        """
        z = np.asarray(z, dtype=float)
        vs = 0.5 * float(np.sum(self.w * z * z))
        if self.mode == "ARC":
            return vs + self.pi.lyapunov(theta_hat, theta, self.gamma)
        if self.mode == "AC":
            d = np.asarray(theta_hat, dtype=float) - np.asarray(theta, dtype=float)
            return vs + 0.5 * float(np.sum(d * d / self.gamma))
        return vs


# --- the chapter 3 example -------------------------------------------------------------------------
def section_3_5_system(d1M: float = 2.0, d2M: float = 2.0) -> SemiStrictFeedbackSystem:
    r"""Plant (3.52) of §3.5 with the bounds (3.53).

    :math:`\dot x_1 = x_2 + \theta_1 x_1^2 + \Delta_1`,
    :math:`\dot x_2 = u + \theta_2(x_1^2 + x_2^2)\sin^3 t + \Delta_2`,
    :math:`\delta_1 = d_{1M}`, :math:`\delta_2 = d_{2M}`, :math:`\theta_1 \in (-3, 0)`,
    :math:`\theta_2 \in (-4, 0)`.
    """
    x1, x2, t = sp.symbols("x1 x2 t", real=True)
    phi = [[x1**2, 0], [0, (x1**2 + x2**2) * sp.sin(t) ** 3]]
    return SemiStrictFeedbackSystem([x1, x2], t, phi, 1, [-3.0, -4.0], [0.0, 0.0], [d1M, d2M])


def section_3_5_disturbance(d1: float, d2: float, r1: float = 2.0, r2: float = 3.0) -> Callable:
    r""":math:`\Delta_1 = d_1\sin(r_1 x_2)`, :math:`\Delta_2 = d_2\cos(r_2 x_1 x_2)` of (3.52)."""
    return lambda x, t: np.array([d1 * np.sin(r1 * x[1]), d2 * np.cos(r2 * x[0] * x[1])])


def third_order_example(delta: float = 0.1) -> SemiStrictFeedbackSystem:
    r"""An :math:`n = 3` example of our own (not in the dissertation), in semi-strict feedback form.

    .. math::
        \dot x_1 = x_2 + \theta_1 x_1^2 + \Delta_1,\quad
        \dot x_2 = x_3 + \theta_2 x_1 x_2 + \Delta_2,\quad
        \dot x_3 = (1 + \tfrac12 x_1^2)u + \theta_1 x_2 x_3 + \theta_2 x_1\sin t + \Delta_3,

    :math:`\theta \in (-1, 1)^2`, :math:`|\Delta_i| \le \delta`.
    """
    x1, x2, x3, t = sp.symbols("x1 x2 x3 t", real=True)
    phi = [[x1**2, 0], [0, x1 * x2], [x2 * x3, x1 * sp.sin(t)]]
    return SemiStrictFeedbackSystem(
        [x1, x2, x3], t, phi, 1 + x1**2 / 2, [-1.0, -1.0], [1.0, 1.0], [delta] * 3
    )
