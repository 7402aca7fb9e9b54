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
