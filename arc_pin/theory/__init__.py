"""Part I of the dissertation: ARC for nonlinear systems you write down yourself (chapters 2, 3, 6).

* :mod:`~arc_pin.theory.first_order`: DRC / AC / ARC for the first-order system (chapter 2).
* :mod:`~arc_pin.theory.backstepping`: backstepping ARC of SISO semi-strict-feedback systems of any
  relative degree, with every derivative built by SymPy (chapter 3).
* :mod:`~arc_pin.theory.mimo`: the MIMO semi-strict-feedback design of §6.2 (chapter 6).

Each controller is a :class:`~arc_pin.protocols.Controller`; a system's ``plant(theta, disturbance)``
is the right-hand side :math:`f(t, x, u)` of a
:class:`~arc_pin.simulation.plants.statespace.StateSpacePlant`, and both run in the one loop
:func:`arc_pin.simulate` (ZOH control at ``dt``, RK4 plant sub-steps, divergence guard).
"""

from arc_pin.theory.backstepping import BacksteppingController, SemiStrictFeedbackSystem
from arc_pin.theory.first_order import FirstOrderController, FirstOrderSystem
from arc_pin.theory.mimo import MimoController, MimoSemiStrictSystem

__all__ = [
    "BacksteppingController",
    "SemiStrictFeedbackSystem",
    "FirstOrderController",
    "FirstOrderSystem",
    "MimoController",
    "MimoSemiStrictSystem",
]
