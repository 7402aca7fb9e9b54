"""Robot descriptions: any URDF (or xacro) arm as a validated fixed-base Pinocchio model.

* :mod:`arc_pin.robots.urdf`: the one reader of descriptions (xacro, yourdfpy, meshes);
* :mod:`arc_pin.robots.joints`: continuous, mimic and locked joints, floating bases;
* :mod:`arc_pin.robots.load`: :func:`load_robot` (sources, friction, limits, the :class:`Robot`);
* :mod:`arc_pin.robots.inertia`: physical consistency of the simulated bodies, lenient repair;
* :mod:`arc_pin.robots.robot`: the :class:`Robot` and :class:`Payload` values;
* :mod:`arc_pin.robots.cli`: the loading flags of the ``arc-pin`` command line.
"""

from arc_pin.robots.inertia import check_model_inertias, pseudo_inertia_min_eigenvalue
from arc_pin.robots.load import (
    EXAMPLE_ROBOT_DATA_ARMS,
    available_robots,
    example_robot_data_names,
    load_robot,
)
from arc_pin.robots.robot import Payload, Robot

__all__ = [
    "EXAMPLE_ROBOT_DATA_ARMS",
    "Payload",
    "Robot",
    "available_robots",
    "check_model_inertias",
    "example_robot_data_names",
    "load_robot",
    "pseudo_inertia_min_eigenvalue",
]
