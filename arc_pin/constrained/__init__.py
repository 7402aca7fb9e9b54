r"""Constrained motion and force control (dissertation chapter 8).

Every plant here is a :class:`~arc_pin.protocols.Plant` and every law a
:class:`~arc_pin.protocols.Controller`: they run in the one loop :func:`arc_pin.simulate`, which records
what the plant's ``record`` adds (contact forces, task errors) into the one
:class:`~arc_pin.simulation.result.Result`.

§8.1, a rigid frictional surface:

* :mod:`~arc_pin.constrained.surface`: rigid hypersurfaces :math:`\Phi(x) = 0` (``Circle``, ``Plane``).
* :mod:`~arc_pin.constrained.model`: task coordinates (8.5)–(8.7), the transformed model
  (8.8)–(8.12) and the regressor of Property 6 (8.13).
* :mod:`~arc_pin.constrained.controller`: the ARC law (8.27) with adaptation (8.44); DRC = no
  adaptation; the reference ``MotionForceTrajectory``.
* :mod:`~arc_pin.constrained.plant`: the robot sliding with friction on the rigid surface.

§8.2, several arms holding one object: :mod:`~arc_pin.constrained.multiarm` (model),
:mod:`~arc_pin.constrained.multiarm_plant` (plant) and :mod:`~arc_pin.constrained.coordinated` (the
coordinated ARC law and its ``ObjectTrajectory``).

§8.3, an environment of unknown stiffness: :mod:`~arc_pin.constrained.compliant` (plant),
:mod:`~arc_pin.constrained.compliant_trajectory` (reference), :mod:`~arc_pin.constrained.force_layer`
(the force layer and the Lyapunov function) and :mod:`~arc_pin.constrained.stiffness` (the
backstepping ARC force-tracking law).
"""

from arc_pin.constrained.compliant import CompliantPlant
from arc_pin.constrained.compliant_trajectory import CompliantTrajectory
from arc_pin.constrained.controller import ConstrainedARC, MotionForceTrajectory
from arc_pin.constrained.coordinated import CoordinatedARC, ObjectTrajectory
from arc_pin.constrained.model import (
    ConstrainedModel,
    TaskSpace,
    TaskState,
    friction_direction,
    robot_with_parameters,
)
from arc_pin.constrained.multiarm import MultiArmSystem
from arc_pin.constrained.multiarm_plant import MultiArmPlant
from arc_pin.constrained.plant import ConstrainedPlant, static_preload
from arc_pin.constrained.stiffness import StiffnessARC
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
    "static_preload",
    "ConstrainedARC",
    "MotionForceTrajectory",
    "CompliantPlant",
    "CompliantTrajectory",
    "StiffnessARC",
    "MultiArmSystem",
    "MultiArmPlant",
    "CoordinatedARC",
    "ObjectTrajectory",
]
