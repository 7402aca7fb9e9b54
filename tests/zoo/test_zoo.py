"""The robot zoo (issue 8): every example-robot-data name is loaded and run, or refused by name.

The full 10 s table (docs/robots.md) comes from ``arc-pin zoo``; here every name is classified
(loaded, or refused with a named ArcPinError whose class is in docs/robots.md's table), and the
verified arms run DCARC for 3 s with the default gains and the payload unknown; the accepted arms
also run DCRC(I) (no adaptation: the payload is held by the integrator of the hold design) for 3 s.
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


@pytest.mark.parametrize("name", zoo.VERIFIED)
def test_verified_arms_track_and_estimate_with_default_gains(name):
    rep = run(name, "DCARC", "payload", t_final=3.0, progress=False)
    d = rep.data
    assert d["verdict"]["ok"], d["verdict"]["reasons"]
    assert d["eF"] <= zoo.EF_MAX
    assert abs(d["payload_final"] - d["payload_true"]) <= 0.25 * d["payload_true"]  # 3 s: not yet Tf


@pytest.mark.parametrize("name", zoo.ACCEPTED)
def test_accepted_arms_hold_the_unknown_payload_without_adaptation(name):
    # with the defaults before the hold design (omega_sigma = 20 everywhere) the Panda and the UR3 end
    # these 3 s at 0.023 and 0.022 rad
    rep = run(name, "DCRC(I)", "payload", t_final=3.0, progress=False)
    d = rep.data
    assert d["verdict"]["ok"], d["verdict"]["reasons"]
    assert d["eF"] <= zoo.EF_MAX
    assert "payload_final" in d and d["payload_final"] == 0.0  # the estimate never moved: no adaptation
