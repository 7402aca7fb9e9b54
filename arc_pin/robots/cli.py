"""The robot-loading flags of the ``arc-pin`` command line, in one place.

``add_loading_arguments(parser)`` adds them to any sub-command that takes ``--robot``;
``robot_from_args(args)`` is the matching :func:`~arc_pin.robots.load_robot` call.
"""

from __future__ import annotations

import argparse

from arc_pin.errors import ParameterError
from arc_pin.robots.load import load_robot
from arc_pin.robots.robot import Robot

__all__ = ["add_loading_arguments", "loading_options", "robot_from_args"]


def _key_value(text: str, flag: str, *, value_required: bool) -> tuple[str, str | None]:
    key, sep, value = text.partition("=")
    if not key or (value_required and not sep):
        form = "NAME=VALUE" if value_required else "NAME[=VALUE]"
        raise ParameterError(f"{flag} expects {form}, got {text!r}")
    return key.strip(), (value.strip() if sep else None)


def add_loading_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--lock-joint``, ``--xacro-arg``, ``--package-dir`` and ``--strict/--lenient``."""
    g = parser.add_argument_group("robot loading")
    g.add_argument(
        "--lock-joint",
        action="append",
        default=[],
        metavar="NAME[=VALUE]",
        help="lock a joint (repeatable) at VALUE [rad or m; comma-separated for a free-flyer], default its "
        "neutral value clipped into its limits; e.g. --lock-joint root_joint to bolt a floating base",
    )
    g.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a <xacro:arg> value for a .xacro description (repeatable)",
    )
    g.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="a folder that resolves package:// and relative mesh names (repeatable, searched first)",
    )
    mode = g.add_mutually_exclusive_group()
    mode.add_argument(
        "--strict",
        dest="strict",
        action="store_const",
        const=True,
        default=None,
        help="refuse a moving body whose inertia is not physically consistent (default for a URDF path)",
    )
    mode.add_argument(
        "--lenient",
        dest="strict",
        action="store_const",
        const=False,
        help="repair it by the nearest consistent pseudo-inertia, with a warning (default: shipped robots)",
    )


def loading_options(args: argparse.Namespace) -> dict:
    """The keyword arguments of :func:`load_robot` given by the loading flags."""
    locks: dict[str, object] = {}
    for text in getattr(args, "lock_joint", []) or []:
        name, value = _key_value(text, "--lock-joint", value_required=False)
        if value is None:
            locks[name] = None
            continue
        try:
            nums = [float(v) for v in value.split(",")]
        except ValueError:
            raise ParameterError(f"--lock-joint {text!r}: VALUE must be numbers, got {value!r}") from None
        locks[name] = nums[0] if len(nums) == 1 else nums
    xacro_args = dict(
        _key_value(t, "--xacro-arg", value_required=True) for t in getattr(args, "xacro_arg", []) or []
    )
    return {
        "lock_joints": locks or None,
        "xacro_args": xacro_args or None,
        "package_dirs": list(getattr(args, "package_dir", []) or []) or None,
        "strict": getattr(args, "strict", None),
    }


def robot_from_args(args: argparse.Namespace, **overrides) -> Robot:
    """``load_robot(args.robot, **loading_options(args), **overrides)``."""
    return load_robot(args.robot, **{**loading_options(args), **overrides})
