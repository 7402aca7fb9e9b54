r"""The examples of chapter 3.

The plant (3.52) of §3.5 with its bounds (3.53) and disturbances, and an :math:`n = 3` system of our own.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import sympy as sp

from arc_pin.theory.backstepping.system import SemiStrictFeedbackSystem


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
