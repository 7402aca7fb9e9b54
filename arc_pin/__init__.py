"""arc_pin: Bin Yao's Adaptive Robust Control (1996) for any URDF robot arm, on Pinocchio.

ARC = a deterministic robust baseline (guaranteed transient and final accuracy) + parameter
adaptation with projection (estimates never leave known bounds). The top-level names are
imported lazily so that ``import arc_pin`` stays cheap.
"""

from __future__ import annotations

import importlib

from arc_pin.errors import *  # noqa: F401,F403
from arc_pin.errors import ArcPinError

__version__ = "0.1.0"

_LAZY = {
    "load_robot": "arc_pin.robots",
    "Robot": "arc_pin.robots",
    "Payload": "arc_pin.robots",
    "ParameterSpace": "arc_pin.parameters",
    "make_parameter_space": "arc_pin.parameters",
    "make_controller": "arc_pin.control.presets",
    "simulate": "arc_pin.simulation.loop",
    "Result": "arc_pin.simulation.result",
    "Sensor": "arc_pin.simulation.sensors",
    "Plant": "arc_pin.protocols",
    "Controller": "arc_pin.protocols",
    "Measurement": "arc_pin.protocols",
    "PinocchioPlant": "arc_pin.simulation.plants",
    "StateSpacePlant": "arc_pin.simulation.plants",
    "exciting_trajectory": "arc_pin.trajectories",
    "tracking_indexes": "arc_pin.metrics",
    "chapter7_trajectory": "arc_pin.trajectories",
    "dynamics": "arc_pin.dynamics",
    "experiments": "arc_pin.experiments",
    "Viewer": "arc_pin.viz",
    "sweep": "arc_pin.sweeps",
}

__all__ = ["ArcPinError", *_LAZY]


def __getattr__(name: str):
    try:
        mod = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'arc_pin' has no attribute {name!r}") from None
    m = importlib.import_module(mod)
    return m if mod.endswith("." + name) or mod == f"arc_pin.{name}" else getattr(m, name)
