r"""Plants for :func:`arc_pin.simulate`: each implements :class:`arc_pin.protocols.Plant`.

* :class:`~arc_pin.simulation.plants.pinocchio.PinocchioPlant`: the free arm (ABA of the true
  robot, friction, saturation, disturbance), what ``simulate(robot, ...)`` builds;
* :class:`~arc_pin.simulation.plants.statespace.StateSpacePlant`: :math:`\dot x = f(t, x, u)`
  (Part I);
* ``MujocoPlant`` (:mod:`~arc_pin.simulation.plants.mujoco`, needs the ``[mujoco]`` extra): the same
  arm simulated by MuJoCo, imported on first use.

The chapter-8 contact plants live with their models in :mod:`arc_pin.constrained`.
"""

from __future__ import annotations

import importlib

from arc_pin.simulation.plants.pinocchio import PinocchioPlant
from arc_pin.simulation.plants.statespace import StateSpacePlant

__all__ = ["PinocchioPlant", "StateSpacePlant", "MujocoPlant"]


def __getattr__(name: str):
    if name == "MujocoPlant":
        return importlib.import_module("arc_pin.simulation.plants.mujoco").MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
