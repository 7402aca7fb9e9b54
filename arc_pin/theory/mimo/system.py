r"""The two-layer MIMO plant class (6.3) with input-channel uncertainty, written with SymPy.

.. math::
    \dot x_1 &= f_1(x_1,t) + F_1(x_1,t)\theta + B_1(x_1,\theta,t)\,U_2x_2 + D_1(x_1,t)\Delta_1, \\
    \dot x_2 &= f_2(x,t) + F_2(x,t)\theta + B_2(x,t)\,u + D_2(x,t)\Delta_2,

with :math:`B_1 = B_1^0 + \sum_j\theta_j B_{1j}` affine in :math:`\theta` (Assumption 14) and
:math:`U_2 = [I_{m_1}\ 0]`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sp

from arc_pin.errors import BoundsError, ShapeError, SystemDefinitionError
from arc_pin.simulation.plants.statespace import StateSpacePlant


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
        self.f1 = self._prep(f1, m1, None, "f1", 1, theta)
        self.F1 = self._prep(F1, m1, p, "F1", 1, theta)
        B1m = self._prep(B1, m1, m1, "B1", 1, theta)
        self.D1 = self._D(D1, m1, sub, 1)
        self.delta1 = sp.sympify(delta1).subs(sub)
        self.f2 = self._prep(f2, m2, None, "f2", 2, theta)
        self.F2 = self._prep(F2, m2, p, "F2", 2, theta)
        self.B2 = self._prep(B2, m2, m2, "B2", 2, theta)
        self.D2 = self._D(D2, m2, sub, 2)
        self.delta2 = sp.sympify(delta2).subs(sub)
        for name, e, layer in (("delta1", self.delta1, 1), ("delta2", self.delta2, 2)):
            if e.free_symbols - self._allowed(layer):
                raise SystemDefinitionError(
                    f"{name} depends on {sorted(map(str, e.free_symbols - self._allowed(layer)))}"
                )
        self.B10, self.B1j = self._split_B1(B1m, theta)
        self.q1, self.q2 = self.D1.cols, self.D2.cols
        self._lambdify_model()
        self._lambdify_rhs()

    def _allowed(self, layer: int) -> set:
        """The symbols layer 1 (x1, t) or layer 2 (x1, x2, t) may depend on (6.3)."""
        return set(self.x1s) | {self.ts} | (set(self.x2s) if layer == 2 else set())

    def _prep(self, v, r, c, name, layer, theta):
        """A model matrix of shape (r, c) in the internal symbols; only ``B1`` may hold ``theta``."""
        m = _mat(v, r, c, name).subs(self.user_symbols)
        th_set = set(theta)
        extra = m.free_symbols - self._allowed(layer)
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

    def _D(self, D, m, sub, layer):
        M = sp.Matrix([[D]]) if not isinstance(D, (list, tuple, sp.MatrixBase, np.ndarray)) else sp.Matrix(D)
        if M.rows != m:
            if M.cols == m and M.rows == 1:
                M = M.T
            else:
                raise ShapeError(f"D{layer} must have {m} rows; got shape {M.shape}")
        M = M.subs(sub)
        allowed = self._allowed(layer)
        if M.free_symbols - allowed:
            raise SystemDefinitionError(f"D{layer} depends on {sorted(map(str, M.free_symbols - allowed))}")
        return M

    def _split_B1(self, B1m: sp.Matrix, theta: list) -> tuple[sp.Matrix, list[sp.Matrix]]:
        r""":math:`B_1 = B_1^0 + \sum_j\theta_jB_{1j}`, checked affine in :math:`\theta` (Assumption 14)."""
        m1, th_set = self.m1, set(theta)
        B10 = B1m.subs({s: 0 for s in theta})
        B1j = [sp.diff(B1m, s) for s in theta]
        for j in range(self.p):
            if any(sp.diff(B1j[j], q) != sp.zeros(m1, m1) for q in theta):
                raise SystemDefinitionError(
                    f"B1 must be affine in theta (Assumption 14); d2B1/dtheta{j + 1}dtheta != 0"
                )
            if B1j[j].free_symbols & th_set:
                raise SystemDefinitionError("B1 must be affine in theta (Assumption 14)")
        return B10, B1j

    def _lambdify_model(self) -> None:
        """One flat, scalar ("math") function for all model matrices: fast per-sample evaluation."""
        args = (list(self.x1s), list(self.x2s), self.ts)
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
        self._parts += [(f"B1_{j}", self.B1j[j].shape) for j in range(self.p)]
        mats = [self.f1, self.F1, self.B10, self.D1, self.f2, self.F2, self.B2, self.D2, *self.B1j]
        flat = [e for m in mats for e in m] + [self.delta1, self.delta2]
        self._flat = sp.lambdify(args, flat, modules="math", cse=True)

    def _lambdify_rhs(self) -> None:
        """The true plant right-hand side (6.3) in one function of (x1, x2, u, theta, Delta1, Delta2, t)."""
        m1, m2, p, q1, q2 = self.m1, self.m2, self.p, self.q1, self.q2
        us = sp.symbols(f"u1:{m2 + 1}", real=True)
        ths = sp.symbols(f"th1:{p + 1}", real=True)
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
