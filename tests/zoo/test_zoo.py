"""The robot zoo (issue 8): every example-robot-data name is loaded and run, or refused by name.

The full 10 s table (docs/robots.md) comes from ``arc-pin zoo``; here every name is classified
(loaded, or refused with a named ArcPinError whose class is in docs/robots.md's table), and the
verified arms run DCARC and ASMC for 3 s with the default gains and the payload unknown; the accepted
arms also run DCRC(I) (no adaptation: the payload is held by the integrator of the hold design).
"""

from pathlib import Path

import pytest

from arc_pin.experiments import zoo
from arc_pin.experiments.run_arm import run

pytest.importorskip("example_robot_data")
DOC = (Path(__file__).resolve().parents[2] / "docs" / "robots.md").read_text()


def test_names_come_from_example_robot_data_itself():
    import example_robot_data as erd

    assert zoo.robot_names() == sorted(erd.ROBOTS) and len(zoo.robot_names()) > 50


@pytest.mark.parametrize("name", zoo.robot_names())
def test_every_name_loads_or_is_refused_with_a_documented_named_error(name):
    row = zoo.survey(name, controllers=())  # load, payload box and trajectory, physics sub-steps
    if row["status"] == "refused":
        assert f"`{row['error']}`" in DOC, f"{row['error']} is not in docs/robots.md's zoo table"
        assert row["reason"].strip()
        return
    assert row["nv"] >= 1 and row["payload_bound"] > 0


#: the short runs of the acceptance: DCARC and ASMC on every verified arm, DCRC(I) on the accepted ones
RUNS = [(c, a) for c in ("DCARC", "ASMC") for a in zoo.VERIFIED] + [("DCRC(I)", a) for a in zoo.ACCEPTED]


@pytest.mark.parametrize(("controller", "name"), RUNS, ids=[f"{c}-{a}" for c, a in RUNS])
def test_zoo_arms_track_with_default_gains(controller, name):
    # ASMC on z1 and xarm7 ended at 0.62 and 2.6 rad (10 s) while its model took the friction at the
    # measured velocity; DCRC(I) with the defaults before the hold design (omega_sigma = 20 everywhere)
    # ended these 3 s at 0.023 (Panda) and 0.022 rad (UR3)
    rep = run(name, controller, "payload", t_final=3.0, progress=False)
    d = rep.data
    assert d["verdict"]["ok"], d["verdict"]["reasons"]
    assert d["eF"] <= zoo.EF_MAX
    if controller == "DCARC":
        assert abs(d["payload_final"] - d["payload_true"]) <= 0.25 * d["payload_true"]  # 3 s: not yet Tf
    if controller == "DCRC(I)":
        assert d["payload_final"] == 0.0  # the estimate never moved: no adaptation


@pytest.mark.parametrize("name", zoo.VERIFIED)
def test_the_default_trajectory_is_a_real_test_or_no_trajectory_can_be(name):
    # every joint reaches a third of its velocity limit; the most loaded joint a fifth of its effort
    # limit, except on arms where even the full velocity limits cannot load it that much
    import numpy as np

    from arc_pin.excitation import exciting_trajectory
    from arc_pin.parameters import make_parameter_space
    from arc_pin.robots import load_robot
    from arc_pin.robots.feasibility import feasibility_report

    row = zoo.survey(name, controllers=())
    tr = row["trajectory"]
    assert tr["speed_fraction"] >= zoo.SPEED_MIN * (1 - 1e-9)
    if tr["effort_use"] is None:  # the URDF gives no effort limit (the double pendulums)
        return
    if name not in zoo.LIGHT_LOAD:
        assert tr["effort_use"] >= zoo.EFFORT_MIN
        return
    assert tr["effort_use"] < zoo.EFFORT_MIN
    robot = load_robot(name, strict=False)
    space = make_parameter_space(robot, "payload", lower=0.0, upper=row["payload_bound"], nominal=0.0)
    fastest = exciting_trajectory(robot, space=space, velocity_fraction=1.0)  # at the velocity limits
    rep = feasibility_report(robot, fastest, space, t_final=10.0, dt=0.005)
    assert np.nanmax(rep.effort_use) < zoo.EFFORT_MIN
