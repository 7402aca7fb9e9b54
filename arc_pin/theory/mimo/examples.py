r"""The example of §6.3: the plant (6.40) with the bounds of the text and the disturbances (6.41)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import sympy as sp

from arc_pin.theory.mimo.system import MimoSemiStrictSystem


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
