r"""The SISO plant class (3.1)-(3.2) in semi-strict feedback form, written with SymPy.

.. math::
    \dot x_i = x_{i+1} + \theta^T\varphi_i(\bar x_i, t) + \Delta_i(x, t),\ 1 \le i < n, \qquad
    \dot x_n = \beta(x)u + \theta^T\varphi_n(x, t) + \Delta_n(x, t), \qquad y = x_1,

with :math:`\theta_{min} < \theta < \theta_{max}` and :math:`|\Delta_i| \le \delta_i(\bar x_i, t)`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from arc_pin.errors import BoundsError, ShapeError, SystemDefinitionError
from arc_pin.simulation.plants.statespace import StateSpacePlant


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


def _parameter_bounds(theta_min, theta_max) -> tuple[np.ndarray, np.ndarray]:
    r""":math:`\theta_{min}, \theta_{max}` as 1-D float arrays with :math:`\theta_{min} < \theta_{max}`."""
    lo = np.atleast_1d(np.asarray(theta_min, dtype=float))
    up = np.atleast_1d(np.asarray(theta_max, dtype=float))
    if lo.ndim != 1 or lo.shape != up.shape:
        raise ShapeError(f"theta_min and theta_max must be 1-D of equal length; got {lo.shape}, {up.shape}")
    if np.any(lo >= up):
        raise BoundsError(f"expected theta_min < theta_max componentwise; got {lo} and {up}")
    return lo, up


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
        self.theta_min, self.theta_max = _parameter_bounds(theta_min, theta_max)
        self.p = self.theta_min.size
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
        self._check_semi_strict()
        args = (list(self.xs), self.ts)
        self._phi_num = sp.lambdify(args, [list(r) for r in self.phi], modules="numpy")
        self._beta_num = sp.lambdify(args, self.beta, modules="numpy")

    def _check_semi_strict(self) -> None:
        r""":math:`\varphi_i, \delta_i` depend on :math:`x_1..x_i, t` only, (3.1)-(3.2)."""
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
