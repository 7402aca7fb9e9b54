"""The robot-loading flags of the command line."""

from __future__ import annotations

import argparse

import pytest

from arc_pin import errors
from arc_pin.robots.cli import add_loading_arguments, loading_options, robot_from_args


def _parse(*argv):
    p = argparse.ArgumentParser()
    p.add_argument("--robot")
    add_loading_arguments(p)
    return p.parse_args(list(argv))


def test_flags_become_load_robot_options():
    args = _parse(
        "--lock-joint", "a", "--lock-joint", "b=0.5", "--lock-joint", "root_joint=0,0,0,0,0,0,1",
        "--xacro-arg", "reach=0.4", "--package-dir", "/x", "--package-dir", "/y", "--lenient",
    )  # fmt: skip
    opts = loading_options(args)
    assert opts["lock_joints"] == {"a": None, "b": 0.5, "root_joint": [0, 0, 0, 0, 0, 0, 1]}
    assert opts["xacro_args"] == {"reach": "0.4"}
    assert opts["package_dirs"] == ["/x", "/y"] and opts["strict"] is False
    assert loading_options(_parse("--strict"))["strict"] is True
    assert loading_options(_parse()) == {
        "lock_joints": None,
        "xacro_args": None,
        "package_dirs": None,
        "strict": None,
    }
    with pytest.raises(SystemExit):
        _parse("--strict", "--lenient")


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--xacro-arg", "reach"], "NAME=VALUE"),
        (["--lock-joint", "a=fast"], "numbers"),
        (["--lock-joint", "=1"], "NAME"),
    ],
)
def test_bad_flags_are_named_errors(argv, match):
    with pytest.raises(errors.ParameterError, match=match):
        loading_options(_parse(*argv))


def test_robot_from_args_locks_and_bolts():
    r = robot_from_args(_parse("--robot", "so100", "--lock-joint", "root_joint"), geometry=False)
    assert r.nv == 6 and "root_joint" in r.locked_joints
    r = robot_from_args(
        _parse("--robot", "ur5", "--lock-joint", "wrist_3_joint=0.5", "--strict"), geometry=False
    )
    assert r.nv == 5 and r.locked_joints["wrist_3_joint"].tolist() == [0.5]


def test_arc_pin_run_has_the_loading_flags():
    from arc_pin.cli import build_parser

    args = build_parser().parse_args(
        ["run", "--robot", "tiago", "--lock-joint", "torso_lift_joint=0.1", "--lenient"]
    )
    assert loading_options(args)["lock_joints"] == {"torso_lift_joint": 0.1}
    assert args.strict is False
