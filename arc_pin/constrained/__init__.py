r"""Constrained motion and force control (dissertation chapter 8).

§8.1, a rigid frictional surface:

* :mod:`~arc_pin.constrained.surface`: rigid hypersurfaces :math:`\Phi(x) = 0` (``Circle``, ``Plane``).
* :mod:`~arc_pin.constrained.model`: task coordinates (8.5)–(8.7), the transformed model
  (8.8)–(8.12) and the regressor of Property 6 (8.13).
* :mod:`~arc_pin.constrained.controller`: the ARC law (8.27) with adaptation (8.44); DRC = no adaptation.
* :mod:`~arc_pin.constrained.plant`: the robot sliding with friction on the rigid surface, and the
  sampled-data loop ``simulate_constrained``.

§8.2, several arms holding one object: :mod:`~arc_pin.constrained.multiarm` (model, plant) and
:mod:`~arc_pin.constrained.coordinated` (the coordinated ARC law).

§8.3, an environment of unknown stiffness: :mod:`~arc_pin.constrained.compliant` (plant) and
:mod:`~arc_pin.constrained.stiffness` (the backstepping ARC force-tracking law).
"""

from arc_pin.constrained.compliant import CompliantPlant, simulate_compliant
from arc_pin.constrained.controller import ConstrainedARC, MotionForceTrajectory
from arc_pin.constrained.coordinated import CoordinatedARC, ObjectTrajectory
from arc_pin.constrained.model import (
    ConstrainedModel,
    TaskSpace,
    TaskState,
    friction_direction,
    robot_with_parameters,
)
from arc_pin.constrained.multiarm import MultiArmPlant, MultiArmSystem, simulate_multiarm
from arc_pin.constrained.plant import ConstrainedPlant, simulate_constrained, static_preload
from arc_pin.constrained.stiffness import CompliantTrajectory, StiffnessARC
from arc_pin.constrained.surface import Circle, Plane, Surface

__all__ = [
    "Circle",
    "Plane",
    "Surface",
    "TaskSpace",
    "TaskState",
    "ConstrainedModel",
    "friction_direction",
    "robot_with_parameters",
    "ConstrainedPlant",
    "simulate_constrained",
    "static_preload",
    "ConstrainedARC",
    "MotionForceTrajectory",
    "CompliantPlant",
    "simulate_compliant",
    "StiffnessARC",
    "CompliantTrajectory",
    "MultiArmSystem",
    "MultiArmPlant",
    "simulate_multiarm",
    "CoordinatedARC",
    "ObjectTrajectory",
]
