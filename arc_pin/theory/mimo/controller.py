r"""The sampled-data MIMO controller of §6.2 (:math:`r = 2`).

Step 1 (6.7)-(6.10) is the SymPy :func:`~arc_pin.theory.mimo.design.step1_design`, lambdified once
with its partial derivatives; step 2 (6.16)-(6.34), the adaptation (6.35) and the reference filters
(6.5) are evaluated numerically at each sample.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from arc_pin.control.projection import SmoothProjection
from arc_pin.errors import BoundsError, GainError, NonFiniteError, ShapeError, SystemDefinitionError
from arc_pin.protocols import state_of
from arc_pin.simulation.integrators import rk4
from arc_pin.theory.mimo.design import step1_design
from arc_pin.theory.mimo.system import MimoSemiStrictSystem

MODES = ("ARC", "DRC", "AC")


class MimoController:
    r"""ARC / DRC / AC of §6.2 (two layers), sampled-data.

    For a :class:`~arc_pin.theory.mimo.system.MimoSemiStrictSystem`.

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
        m1, m2 = S.m1, S.m2
        self.E1, self.Q1 = self._spd(E1, m1, "E1"), self._spd(Q1, m1, "Q1")
        self.E2, self.Q2 = self._spd(E2, m2, "E2"), self._spd(Q2, m2, "Q2")
        if not (kz1 > 0 and kz2 > 0):
            raise GainError(f"kz1, kz2 must be > 0; got {kz1}, {kz2}")
        self.kz1, self.kz2 = float(kz1), float(kz2)
        self._adaptation(gamma, theta_hat0, eps_theta)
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
        self._U2T = np.zeros((m2, m1))
        self._U2T[:m1] = np.eye(m1)
        self._N2 = np.zeros((m2, m2 - m1))
        self._N2[m1:] = np.eye(m2 - m1)
        self._E2i = np.linalg.inv(self.E2)
        self._build()
        self._reset_done = False

    def _adaptation(self, gamma, theta_hat0, eps_theta) -> None:
        r""":math:`\Gamma`, :math:`\hat\theta(0)` (default the middle of the bounds), :math:`\pi` (3.54)."""
        S, p = self.system, self.system.p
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
        if self.mode == "DRC" and not (np.all(th0 >= S.theta_min) and np.all(th0 <= S.theta_max)):
            raise BoundsError(f"DRC freezes theta_hat0, which must lie in the bounds; got {th0}")
        self.theta_hat0 = th0
        self.pi = SmoothProjection(S.theta_min, S.theta_max, eps_theta)
        self.theta_Mv = S.theta_max - S.theta_min + self.pi.eps
        self.theta_M = float(np.linalg.norm(self.theta_Mv))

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

    # -- step 1: symbolic ------------------------------------------------------------------------
    def _build(self) -> None:
        """Step 1 (6.7)-(6.10) in SymPy, lambdified once with its partial derivatives."""
        args, outs, self._sym = step1_design(
            self.system,
            mode=self.mode,
            E1=self.E1,
            Q1=self.Q1,
            kz1=self.kz1,
            theta_M=self.theta_M,
            theta_Mv=self.theta_Mv,
            delta_u1=self.delta_u1_const,
            smooth_r=self.smooth_r,
        )
        self._step1 = sp.lambdify(args, outs, modules="numpy", cse=True)

    # -- numeric ---------------------------------------------------------------------------------
    def _step1_arrays(self, raw, dP: np.ndarray) -> dict:
        r"""The lambdified step-1 outputs as arrays; ``dtheta`` through :math:`\pi` (factor ``dP``)."""
        m1, p = self.system.m1, self.system.p
        a1, Ax, AP, AY, AdY, At, h1, du = raw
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

    def step1(self, x1, theta_hat, yt1, dyt1, t: float) -> dict[str, np.ndarray]:
        r"""Step 1 at a point: :math:`\alpha_1` (6.8) and its partial derivatives.

        Returns ``alpha1`` (m1,), ``dx1`` (m1, m1), ``dtheta`` (m1, p) (through :math:`\pi`), ``dyt1``,
        ``ddyt1`` (m1, m1) (w.r.t. the filter states :math:`y_{t1}, \dot y_{t1}`), ``dt`` (m1,), ``h1``
        and ``delta_u1``.
        """
        P, dP = self._proj(np.asarray(theta_hat, dtype=float))
        raw = self._step1(
            list(map(float, x1)), list(map(float, P)), list(map(float, yt1)), list(map(float, dyt1)), float(t)
        )
        return self._step1_arrays(raw, dP)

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

    def _alpha1(self, x1, P, dP, y1, dy1, t: float) -> dict:
        r"""Step 1 at the sample: :math:`\alpha_1` (6.8) and its partials, checked usable.

        Raises:
            NonFiniteError: :math:`\alpha_1` or a partial is not finite (:math:`L_1` singular).
            SystemDefinitionError: :math:`\delta_{u1} \ge 1` (ARC, DRC).
        """
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            raw = self._step1(list(x1), list(P), list(y1), list(dy1), float(t))
        a = self._step1_arrays(raw, dP)
        if not (
            np.all(np.isfinite(a["alpha1"]))
            and np.all(np.isfinite(a["dx1"]))
            and np.all(np.isfinite(a["dtheta"]))
        ):
            raise NonFiniteError(
                f"alpha_1 (6.8) is not finite at t = {t} (L1 = B1(theta_hat_pi) singular? "
                f"theta_hat = {self.theta_hat.tolist()})"
            )
        if self.mode != "AC" and not a["delta_u1"] < 1.0:
            raise SystemDefinitionError(
                f"delta_u1 = {a['delta_u1']:.3g} >= 1 at t = {t}: the input-channel "
                f"uncertainty is too large for (6.8)"
            )
        return a

    def _step2(self, M: dict, P, a: dict, x2, z1, z2, dy1, ddy1, dy2) -> dict:
        r"""Step 2 (6.16)-(6.35) at the sample, as in the package text.

        Returns :math:`\tau_2` (``tau``), :math:`\dot{\hat\theta} = -\Gamma\tau_2` (``rate``, 0 for DRC),
        :math:`h_2` (``h2``, 0 for AC) and the right-hand side of :math:`B_2u = \ldots` (``rhs``).
        """
        m1, m2, p = self.system.m1, self.system.m2, self.system.p
        a1, Ax, Ath, AY, AdY, At = a["alpha1"], a["dx1"], a["dtheta"], a["dyt1"], a["ddyt1"], a["dt"]
        v = x2[:m1]
        B1j = M["B1j"]
        B1s = np.stack(B1j, axis=2)  # (m1, m1, p)

        def G1(w):
            return np.einsum("ikj,k->ij", B1s, w)

        def G1l(w):
            return np.einsum("kij,k->ij", B1s, w)

        U2T, N2, E2i = self._U2T, self._N2, self._E2i
        E1, E2 = self.E1, self.E2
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
        return {"tau": tau2, "rate": rate, "h2": h2, "rhs": rhs}

    def control(self, t: float, x) -> tuple[np.ndarray, dict]:
        """Input and signals at (t, x) without advancing the internal states."""
        S = self.system
        m1, m2 = S.m1, S.m2
        x = np.asarray(x, dtype=float)
        x1, x2 = x[:m1], x[m1:]
        th = self.theta_hat
        P, dP = self._proj(th)
        s = self.s
        y1, dy1, y2 = s[:m1], s[m1 : 2 * m1], s[2 * m1 :]
        ds = self._filters_rhs(t, s)
        ddy1, dy2 = ds[m1 : 2 * m1], ds[2 * m1 :]
        a = self._alpha1(x1, P, dP, y1, dy1, t)
        M = S.evaluate(x1, x2, t)
        z1 = x1 - y1
        z2 = x2 - np.concatenate([a["alpha1"], y2])
        law = self._step2(M, P, a, x2, z1, z2, dy1, ddy1, dy2)
        B2 = M["B2"].reshape(m2, m2)
        try:
            u = np.linalg.solve(B2, law["rhs"])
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
            "h": np.array([a["h1"], float(law["h2"])]),
            "delta_u1": np.array([a["delta_u1"]]),
            "tau": law["tau"],
            "_rate": law["rate"],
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
