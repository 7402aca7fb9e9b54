"""Former home of :class:`Robot`, :class:`Payload` and :func:`load_robot`: see :mod:`arc_pin.robots`."""

from arc_pin.robots import (
    EXAMPLE_ROBOT_DATA_ARMS,
    Payload,
    Robot,
    available_robots,
    check_model_inertias,
    load_robot,
    pseudo_inertia_min_eigenvalue,
)

__all__ = [
    "EXAMPLE_ROBOT_DATA_ARMS",
    "Payload",
    "Robot",
    "available_robots",
    "check_model_inertias",
    "load_robot",
    "pseudo_inertia_min_eigenvalue",
]
