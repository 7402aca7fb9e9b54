"""run_arm: an unknown payload on arms where gravity matters (Panda, UR5, a user URDF)."""

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.cli import main
from arc_pin.experiments.run_arm import arm_trajectory, run

URDF = """<?xml version="1.0"?>
<robot name="vertical_2link">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="3.0"/>
    <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="1.5"/>
    <inertia ixx="0.005" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="120" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="60" velocity="3"/></joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>
"""


def test_gravity_matters_for_the_payload(panda):
    # the 2 kg payload's gravity torque along the run's trajectory is far above the tracking torques' noise
    traj = arm_trajectory(panda)
    loaded = panda.with_payload_mass(2.0)
    d0, d1 = panda.model.createData(), loaded.model.createData()
    g = max(
        np.abs(
            pin.computeGeneralizedGravity(loaded.model, d1, traj(t)[0])
            - pin.computeGeneralizedGravity(panda.model, d0, traj(t)[0])
        ).max()
        for t in np.arange(0.0, 5.0, 0.25)  # one period of the 0.2 Hz multi-sine
    )
    assert g > 3.0  # the run starts at the least-gravity offset (arm_setup), 2 kg still weighs > 3 N·m


def test_panda_dcarc_payload_estimate_converges():
    rep = run("panda", "DCARC", "payload", t_final=4.0, payload_mass=2.0, out_dir=None, progress=False)
    r = rep.results["DCARC"]
    assert r.theta_hat[0, 0] == 0.0
    assert abs(rep.data["payload_final"] - 2.0) < 0.3
    e = np.linalg.norm(r.q - r.qd, axis=1)
    assert e[r.t > 3.0].max() < 0.5 * e.max()
    assert "payload estimate" in rep.text


def test_adaptation_beats_the_payload_free_model_under_gravity():
    a = run("ur5", "DCARC", "payload", t_final=3.0, payload_mass=2.0, out_dir=None, progress=False)
    b = run("ur5", "DCRC(I)", "payload", t_final=3.0, payload_mass=2.0, out_dir=None, progress=False)
    assert a.data["Lef"] < 0.5 * b.data["Lef"]


def test_user_urdf_path(tmp_path):
    p = tmp_path / "vertical_2link.urdf"
    p.write_text(URDF)
    rep = run(str(p), "ASMC", "payload", t_final=3.0, payload_mass=1.0, out_dir=tmp_path, progress=False)
    assert abs(rep.data["payload_final"] - 1.0) < 0.3
    assert len(rep.figures) == 2 and all(f.exists() for f in rep.figures)


def test_links_uncertainty_runs_on_ur5():
    rep = run("ur5", "DCARC", "links", t_final=0.5, payload_mass=2.0, out_dir=None, progress=False)
    assert np.isfinite(rep.data["eM"]) and "mass_sum_final" in rep.data


@pytest.mark.parametrize("ctrl", ["NPID(I)", "PIDAC"])
def test_model_free_presets_run(ctrl):
    rep = run("ur5", ctrl, "payload", t_final=0.5, payload_mass=2.0, out_dir=None, progress=False)
    assert "payload_final" not in rep.data and np.isfinite(rep.data["L2e"])


def test_cli_run(capsys):
    assert main(["run", "--robot", "ur5", "--controller", "ASMC", "--t-final", "0.5", "--no-progress"]) == 0
    assert "ASMC on ur5" in capsys.readouterr().out


def test_stiff_friction_arm_gets_substeps_and_tracks_with_the_actual_state_law():
    # xArm7 (example-robot-data): viscous friction up to 10 N.m.s/rad and Coulomb 1-2 N.m on links of
    # ~1e-4 kg.m^2. ASMC compensates it at the reference velocity (parameters.map_columns); at the
    # measured velocity this run ended at eF = 2.6 rad (docs/robots.md, "ASMC on z1 and xArm7")
    rep = run("xarm7", "ASMC", "payload", t_final=2.0, payload_mass=0.05, out_dir=None, progress=False)
    assert rep.data["physics_substeps"] > 1
    assert rep.data["eM"] < 0.01 and rep.data["eF"] < 0.01, (rep.data["eM"], rep.data["eF"])
    assert rep.data["verdict"]["ok"], rep.data["verdict"]


def test_a_plant_too_stiff_for_the_substep_cap_is_refused_with_the_joint_named():
    from arc_pin.errors import StiffPlantError
    from arc_pin.experiments.run_arm import MAX_SUBSTEPS, friction_rate, physics_substeps
    from arc_pin.robots import load_robot

    robot = load_robot("xarm7")
    q = pin.neutral(robot.model)
    lam = friction_rate(robot, q)
    assert physics_substeps(robot, q, 1e-3) == int(np.ceil(lam * 1e-3)) > 1
    dt = 2 * MAX_SUBSTEPS / lam  # a period that would need 2 x the cap
    with pytest.raises(StiffPlantError, match=r"joint 'joint\d'.*needs 10\d sub-steps"):
        physics_substeps(robot, q, dt)


def test_arm_setup_is_kept_per_arm_and_searched_again_when_the_arm_changes():
    from arc_pin.experiments.run_arm import arm_setup
    from arc_pin.robots import load_robot

    robot = load_robot("ur5", geometry=False)
    first = arm_setup(robot)
    assert arm_setup(load_robot("ur5", geometry=False)) is first  # same arm, same arguments
    assert arm_setup(robot, seed=1) is not first
    heavier = load_robot("ur5", geometry=False, viscous=2.0 * robot.viscous + 1.0)
    again = arm_setup(heavier)
    assert again is not first and again[0] is not first[0]


def test_payload_bound_never_above_the_arms_moving_mass():
    # the double pendulum (example-robot-data) has no effort limits (0 in its URDF) and 0.6 kg of links: the
    # ladder used to keep 10 kg (DCARC eF 0.37 rad, estimate held at the bound); now 0.5 kg, with notes
    from arc_pin.experiments.run_arm import PAYLOAD_LADDER, arm_setup, moving_mass
    from arc_pin.robots import load_robot

    pytest.importorskip("example_robot_data")
    robot = load_robot("double_pendulum", strict=False)
    mass = moving_mass(robot)
    _, bound = arm_setup(robot)
    assert mass < PAYLOAD_LADDER[0] and bound == max(m for m in PAYLOAD_LADDER if m <= mass)
    rep = run(robot, "DCARC", "payload", t_final=3.0, progress=False)
    d = rep.data
    assert d["payload_bound"] == bound and d["payload_true"] == 0.5 * bound
    assert any("effort limit not given" in n for n in d["notes"])
    assert any("moving mass" in n for n in d["notes"])
    assert d["verdict"]["ok"], d["verdict"]["reasons"]
    assert abs(d["payload_final"] - d["payload_true"]) <= 0.1 * d["payload_true"]


def test_payload_bound_of_a_heavy_arm_is_not_capped(panda):
    # the Panda's 16.8 kg of links: the cap does not bind; its bound comes from feasibility and control
    from arc_pin.experiments.run_arm import moving_mass

    rep = run(panda, "DCARC", "payload", t_final=0.2, progress=False)
    assert moving_mass(panda) > rep.data["payload_bound"]
    assert not any("moving mass" in n for n in rep.data["notes"])
