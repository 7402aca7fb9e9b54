r"""Step 1 of the §6.2 design (6.7)-(6.10) in SymPy: the virtual control :math:`\alpha_1` and its bounds.

.. math::
    L_1 &= B_1(x_1, \hat\theta_\pi, t), \qquad z_1 = x_1 - y_{t1}, \\
    \alpha_{1a} &= L_1^{-1}[\dot y_{t1} - f_1 - F_1\hat\theta_\pi - E_1^{-1}Q_1z_1], \qquad
    \alpha_1 = \alpha_{1a} - \frac{k_{z1}}{1-\delta_{u1}}h_1^2L_1^{-1}E_1^{-1}z_1, \\
    h_1 &= \theta_M\|E_1[F_1 + G_1(\alpha_{1a})]\| + \|E_1D_1\|\delta_1, \qquad
    \delta_{u1} = \sum_j\theta_{jM}\|E_1B_{1j}L_1^{-1}E_1^{-1}\|,

with smooth Frobenius norms :math:`\sqrt{\|\cdot\|_F^2 + r}` so that :math:`\alpha_1` can be
differentiated (step 2 needs :math:`\partial\alpha_1/\partial x_1`,
:math:`\partial\alpha_1/\partial\hat\theta`, ...). AC: :math:`\alpha_1 = \alpha_{1a}`
(:math:`h_1 = \delta_{u1} = 0`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from arc_pin.theory.mimo.system import MimoSemiStrictSystem


def _snorm(M: sp.MatrixBase, r: float) -> sp.Expr:
    """Smooth Frobenius norm sqrt(sum m_ij^2 + r); exact when M is constant."""
    s = sum(e**2 for e in M)
    if M.free_symbols:
        return sp.sqrt(s + r)
    return sp.sqrt(s)


def _G1(S: MimoSemiStrictSystem, v: sp.Matrix) -> sp.Matrix:
    r""":math:`G_1(v) = [B_{11}v, \ldots, B_{1p}v]`, so that :math:`G_1(v)\theta = B_1^1(\theta)v`."""
    m1, p = S.m1, S.p
    return sp.Matrix.hstack(*[S.B1j[j] * v for j in range(p)]) if p else sp.zeros(m1, 0)


def _delta_u1(S: MimoSemiStrictSystem, E1s, E1i, L1i, theta_Mv, smooth_r: float) -> sp.Expr:
    r"""The smooth bound :math:`\delta_{u1} = \sum_j\theta_{jM}\|E_1B_{1j}L_1^{-1}E_1^{-1}\|` (6.9)."""
    m1, p = S.m1, S.p
    return sum(
        (
            sp.Float(theta_Mv[j]) * _snorm(E1s * S.B1j[j] * L1i * E1i, smooth_r)
            for j in range(p)
            if S.B1j[j] != sp.zeros(m1, m1)
        ),
        sp.Integer(0),
    )


def step1_design(
    system: MimoSemiStrictSystem,
    *,
    mode: str,
    E1: np.ndarray,
    Q1: np.ndarray,
    kz1: float,
    theta_M: float,
    theta_Mv: np.ndarray,
    delta_u1: float | None,
    smooth_r: float,
) -> tuple[list, list, dict[str, Any]]:
    r"""The step-1 expressions (6.7)-(6.10) of the module text.

    Args:
        system: the plant class.
        mode: ``"ARC"``, ``"DRC"`` or ``"AC"`` (no robust term).
        E1: the step-1 weight :math:`E_1` (s.p.d., (m1, m1)).
        Q1: the step-1 gain :math:`Q_1` (s.p.d., (m1, m1)).
        kz1: :math:`k_{z1} = 1/(4\varepsilon_{e1})` (U7).
        theta_M: :math:`\theta_M = \|\theta_{max} - \theta_{min} + \varepsilon_\theta\|`.
        theta_Mv: :math:`\theta_{jM}`, the components of that vector, shape (p,).
        delta_u1: a constant :math:`\delta_{u1}`, or ``None`` for the smooth bound above.
        smooth_r: :math:`r` of the smooth norms.

    Returns:
        ``(args, outs, symbols)``: the argument lists ``[x1, theta_hat_pi, y_t1, dy_t1, t]``; the
        expressions :math:`\alpha_1`, :math:`\partial\alpha_1/\partial x_1`,
        :math:`\partial\alpha_1/\partial\hat\theta_\pi`, :math:`\partial\alpha_1/\partial y_{t1}`,
        :math:`\partial\alpha_1/\partial\dot y_{t1}`, :math:`\partial\alpha_1/\partial t`, :math:`h_1`,
        :math:`\delta_{u1}`; and the named symbols (``alpha1``, ``h1``, ``delta_u1``, ``x1``, ``P``, ``Y``,
        ``dY``).
    """
    S = system
    m1, p = S.m1, S.p
    x1 = sp.Matrix(S.x1s)
    P = sp.Matrix(sp.symbols(f"thp1:{p + 1}", real=True))
    Y = sp.Matrix(sp.symbols(f"yt1_1:{m1 + 1}", real=True))
    dY = sp.Matrix(sp.symbols(f"dyt1_1:{m1 + 1}", real=True))
    E1s, Q1s = sp.Matrix(E1), sp.Matrix(Q1)
    E1i = E1s.inv()
    L1 = S.B10 + sum((P[j] * S.B1j[j] for j in range(p)), sp.zeros(m1, m1))
    L1i = L1.inv() if m1 > 1 else sp.Matrix([[1 / L1[0, 0]]])
    z1 = x1 - Y
    a1a = L1i * (dY - S.f1 - S.F1 * P - E1i * Q1s * z1)

    if mode == "AC":
        a1 = a1a
        h1: sp.Expr = sp.Integer(0)
        du: sp.Expr = sp.Integer(0)
    else:
        h1 = (
            sp.Float(theta_M) * _snorm(E1s * (S.F1 + _G1(S, a1a)), smooth_r)
            + _snorm(E1s * S.D1, smooth_r) * S.delta1
        )
        du = sp.Float(delta_u1) if delta_u1 is not None else _delta_u1(S, E1s, E1i, L1i, theta_Mv, smooth_r)
        a1 = a1a - sp.Float(kz1) / (1 - du) * h1**2 * L1i * E1i * z1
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
    symbols = {"alpha1": a1, "h1": h1, "delta_u1": du, "x1": x1, "P": P, "Y": Y, "dY": dY}
    return args, outs, symbols
