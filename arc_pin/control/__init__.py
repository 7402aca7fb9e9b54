"""Chapter-7 controllers: one composable ARC law and its ten presets (Table 7.1).

* :mod:`~arc_pin.control.sliding` — dynamic sliding mode (7.5)–(7.12), Lyapunov gain (7.11);
* :mod:`~arc_pin.control.controller` — :class:`ARCController`, the one law;
* :mod:`~arc_pin.control.gains` — gain adaptation (7.55)/(7.66);
* :mod:`~arc_pin.control.presets` — :func:`make_controller` and :data:`PRESET_NAMES`;
* :mod:`~arc_pin.control.projection`, :mod:`~arc_pin.control.robust` — parts shared with chapters 2–8.
"""

from arc_pin.control.controller import ARCController
from arc_pin.control.gains import GainAdaptation
from arc_pin.control.presets import PARTS, PRESET_NAMES, make_controller
from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.control.robust import BoundaryLayer, ModifiedBoundaryLayer, NoRobust, TanhRobust
from arc_pin.control.sliding import DynamicCompensator, solve_lyapunov

__all__ = [
    "ARCController",
    "GainAdaptation",
    "PARTS",
    "PRESET_NAMES",
    "make_controller",
    "BoxProjection",
    "SmoothProjection",
    "BoundaryLayer",
    "ModifiedBoundaryLayer",
    "NoRobust",
    "TanhRobust",
    "DynamicCompensator",
    "solve_lyapunov",
]
