r"""The sampled-data backstepping controller of chapter 3.

The law (3.36), the adaptation (3.37), the reference filter (3.43) and its initialization (3.48),
around the symbolic :class:`~arc_pin.theory.backstepping.design.BacksteppingDesign` lambdified once.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import sympy as sp

from arc_pin.control.projection import SmoothProjection, SmoothProjectionCk
from arc_pin.errors import BoundsError, GainError, NonFiniteError, ShapeError, SystemDefinitionError
from arc_pin.protocols import state_of
from arc_pin.simulation.integrators import rk4
from arc_pin.theory.backstepping.design import BacksteppingDesign
from arc_pin.theory.backstepping.system import SemiStrictFeedbackSystem

MODES = ("ARC", "DRC", "AC")


class BacksteppingController:
    r"""ARC / DRC / AC of chapter 3, sampled-data.

    For a :class:`~arc_pin.theory.backstepping.system.SemiStrictFeedbackSystem`.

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
        self.eps_expr = self._eps_expressions(eps, t_symbol)
        self.theta_hat0 = self._initial_estimate(theta_hat0)
        # (3.3) needs pi^(j) bounded (and, for a continuous control, continuous) up to j = n - 1. The map
        # (3.54) of the dissertation's n = 2 example is C^1 only, so n >= 3 uses the C^n polynomial map.
        self.pi = (
            SmoothProjection(system.theta_min, system.theta_max, eps_theta)
            if n <= 2
            else SmoothProjectionCk(system.theta_min, system.theta_max, eps_theta, k=n - 1)
        )
        self.theta_M = system.theta_max - system.theta_min + self.pi.eps
        self.filter_beta = self._filter_coefficients(filter_beta)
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

    def _eps_expressions(self, eps, t_symbol) -> list[sp.Expr]:
        r"""The accuracies :math:`\varepsilon_i > 0` as SymPy expressions of the system's time symbol."""
        S, n = self.system, self.n
        eps = [0.1] * n if eps is None else (list(eps) if np.ndim(eps) else [eps] * n)
        if len(eps) != n:
            raise ShapeError(f"eps must have n = {n} entries; got {len(eps)}")
        out = []
        for e in eps:
            ee = sp.sympify(e)
            if ee.is_number and not float(ee) > 0:
                raise GainError(f"eps_i must be > 0; got {e}")
            ee = ee.subs(S.user_symbols)
            out.append(ee.subs(t_symbol, S.ts) if t_symbol is not None else ee)
            if out[-1].free_symbols - {S.ts}:
                raise SystemDefinitionError(f"eps may only depend on time; got {e}")
        return out

    def _initial_estimate(self, theta_hat0) -> np.ndarray:
        r""":math:`\hat\theta(0)`, finite, shape (p,); inside the bounds for DRC (it stays there)."""
        S, p = self.system, self.p
        th0 = np.zeros(p) if theta_hat0 is None else np.atleast_1d(np.asarray(theta_hat0, dtype=float))
        if th0.shape != (p,):
            raise ShapeError(f"theta_hat0 must have shape ({p},); got {th0.shape}")
        if not np.all(np.isfinite(th0)):
            raise NonFiniteError(f"theta_hat0 must be finite; got {th0}")
        if self.mode == "DRC" and not (np.all(th0 >= S.theta_min) and np.all(th0 <= S.theta_max)):
            raise BoundsError(
                f"DRC freezes theta_hat0, which must lie in [{S.theta_min}, "
                f"{S.theta_max}] for the bounds h_i to hold; got {th0}"
            )
        return th0

    def _filter_coefficients(self, filter_beta) -> np.ndarray | None:
        r""":math:`\beta_1..\beta_n` of the reference filter (3.43), checked Hurwitz; ``None``: no filter."""
        if filter_beta is None:
            return None
        n = self.n
        fb = np.atleast_1d(np.asarray(filter_beta, dtype=float))
        if fb.shape != (n,):
            raise ShapeError(f"filter_beta must have n = {n} entries; got {fb.shape}")
        if np.any(np.real(np.roots(np.r_[1.0, fb])) >= 0):
            raise GainError(f"reference filter s^n + beta_1 s^(n-1) + ... must be Hurwitz; got {fb}")
        return fb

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
        """The design (3.7)-(3.37) in SymPy, lambdified once: the law and the virtual controls."""
        design = BacksteppingDesign(
            self.system,
            mode=self.mode,
            k=self.k,
            w=self.w,
            gamma=self.gamma,
            theta_M=self.theta_M,
            eps=self.eps_expr,
            smooth_abs_r=self.smooth_abs_r,
            exact_abs_last=self.exact_abs_last,
        )
        self._sym = design.symbols
        s = self._sym
        args = design.args
        self._args = args
        outs = [s["alpha"][-1], s["z"], s["tau"], s["h"]]
        self._law = sp.lambdify(args, outs, modules="math", cse=True)
        # alpha_1..alpha_{n-1} (for initialization and tests)
        self._alpha_num = sp.lambdify(args, s["alpha"], modules="math", cse=True)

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
