"""arc_pin.robots.joints: continuous joints (= RUBX dynamics), mimic joints, lock_joints, bases, no joints."""

from __future__ import annotations

import logging
import warnings

import numpy as np
import pinocchio as pin
import pytest

from arc_pin import errors
from arc_pin.dynamics import slotine_li_regressor
from arc_pin.robots import load_robot


def test_continuous_joints_load_as_unbounded_revolute_with_rubx_dynamics(kit, tmp_path, rng):
    # joint 0 continuous without <limit>, joint 1 revolute, joint 2 continuous with effort/velocity
    path = kit.write(
        tmp_path,
        kit.chain(["continuous", "revolute", "continuous"], [None, True, '<limit effort="7" velocity="2"/>']),
    )
    with pytest.warns(UserWarning, match=r"no effort limit for joints \['j0'\]"):
        r = load_robot(path, geometry=False)
    m = r.model
    assert m.nq == m.nv == 3
    assert r.urdf_text.count('type="continuous"') == 2  # the description as it is, for other consumers
    np.testing.assert_array_equal(m.lowerPositionLimit, [-np.inf, -2, -np.inf])
    np.testing.assert_array_equal(m.upperPositionLimit, [np.inf, 2, np.inf])
    np.testing.assert_array_equal(r.effort_limit, [np.inf, 20, 7])
    np.testing.assert_array_equal(r.limits_given["effort"], [False, True, True])
    rubx = pin.buildModelFromUrdf(str(path))  # Pinocchio's continuous joints: nq = 5, nv = 3
    assert (rubx.nq, rubx.nv) == (5, 3)
    d, dx = m.createData(), rubx.createData()
    for _ in range(5):
        q, v, a = rng.uniform(-7, 7, 3), rng.normal(size=3), rng.normal(size=3)
        x = np.array([np.cos(q[0]), np.sin(q[0]), q[1], np.cos(q[2]), np.sin(q[2])])  # (cos, sin) map
        for f in (pin.rnea, pin.computeJointTorqueRegressor):
            np.testing.assert_allclose(f(m, d, q, v, a), f(rubx, dx, x, v, a), atol=1e-12)
        np.testing.assert_allclose(pin.crba(m, d, q), pin.crba(rubx, dx, x), atol=1e-12)
        np.testing.assert_allclose(pin.aba(m, d, q, v, a), pin.aba(rubx, dx, x, v, a), atol=1e-10)
        C, Cx = pin.computeCoriolisMatrix(m, d, q, v), pin.computeCoriolisMatrix(rubx, dx, x, v)
        np.testing.assert_allclose(C, Cx, atol=1e-12)
        # Slotine–Li regressor of the rebuilt model against the (cos, sin) model's M, C, G
        vr, ar = rng.normal(size=3), rng.normal(size=3)
        Y = slotine_li_regressor(m, d, q, v, vr, ar)
        phi = np.concatenate([m.inertias[i].toDynamicParameters() for i in range(1, m.njoints)])
        M = pin.crba(rubx, dx, x)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(rubx, dx, x)
        np.testing.assert_allclose(
            Y @ phi, M @ ar + pin.computeCoriolisMatrix(rubx, dx, x, v) @ vr + g, atol=1e-10
        )


def test_example_robot_data_continuous_double_pendulum_matches_its_revolute_twin():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no effort/velocity limits in these files
        cont = load_robot("double_pendulum_continuous", geometry=False)
        rev = load_robot("double_pendulum", geometry=False)
    assert cont.nq == cont.nv == 2 and np.all(np.isinf(cont.model.upperPositionLimit))
    q, v = np.array([4.0, -5.0]), np.array([0.3, -0.2])
    for r in (cont, rev):
        r.tau = pin.rnea(r.model, r.model.createData(), q, v, np.zeros(2))
    np.testing.assert_allclose(cont.tau, rev.tau, atol=1e-12)


def gripper_urdf(kit):
    return kit.robot(
        kit.link("base", m=None),
        kit.link("l0", m=2.0),
        kit.link("hand", m=0.5),
        kit.link("f1", m=0.1, i=0.001),
        kit.link("f2", m=0.1, i=0.001),
        kit.joint("j0", "base", "l0"),
        kit.joint("wrist", "l0", "hand", axis="0 1 0"),
        kit.joint(
            "f1_joint",
            "hand",
            "f1",
            "prismatic",
            "0 1 0",
            "0 0 0.1",
            '<limit lower="0" upper="0.04" effort="5" velocity="0.1"/>',
        ),
        kit.joint(
            "f2_joint",
            "hand",
            "f2",
            "prismatic",
            "0 -1 0",
            "0 0 0.1",
            '<limit lower="0" upper="0.04" effort="5" velocity="0.1"/>',
            '<mimic joint="f1_joint" multiplier="1" offset="0"/>',
        ),
    )


def test_mimic_joints_are_locked_with_the_joint_they_mimic(kit, tmp_path, caplog):
    path = kit.write(tmp_path, gripper_urdf(kit))
    with caplog.at_level(logging.INFO, logger="arc_pin.robots"):
        r = load_robot(path, geometry=False)
    assert r.joint_names == ["j0", "wrist"]
    assert set(r.locked_joints) == {"f1_joint", "f2_joint"}
    assert "f1_joint" in caplog.text and "f2_joint" in caplog.text
    total = sum(r.model.inertias[i].mass for i in range(1, r.model.njoints))
    assert total == pytest.approx(2.0 + 0.5 + 0.1 + 0.1)  # the fingers' mass merged, not lost
    with pytest.raises(errors.MimicJointError, match="lock_joints") as info:
        load_robot(path, keep_mimic=True, geometry=False)
    assert "f2_joint mimics f1_joint" in str(info.value)
    # locking the mimicked joint elsewhere moves the mimic joint with it (q2 = 1 * q1 + 0)
    r = load_robot(path, lock_joints={"f1_joint": 0.03}, geometry=False)
    np.testing.assert_array_equal(r.locked_joints["f2_joint"], [0.03])


def test_panda_loaded_by_path_is_the_seven_dof_arm(panda):
    r = load_robot(str(panda.urdf_path), geometry=False, strict=False)
    assert r.nv == 7 and r.joint_names == panda.joint_names


def test_lock_joints_names_mapping_and_errors(kit, tmp_path):
    path = kit.write(
        tmp_path,
        kit.chain(
            ["revolute", "revolute", "prismatic"],
            [True, True, '<limit lower="0.1" upper="0.5" effort="9" velocity="1"/>'],
        ),
    )
    r = load_robot(path, lock_joints=["j2"], geometry=False)
    assert r.joint_names == ["j0", "j1"]
    np.testing.assert_array_equal(r.locked_joints["j2"], [0.1])  # neutral 0 clipped into [0.1, 0.5]
    full = load_robot(path, geometry=False)
    d, df = r.model.createData(), full.model.createData()
    q = np.array([0.3, -0.4])
    # the locked arm's gravity torques are those of the full arm at q2 = 0.1 (a rigid body lock)
    g = pin.computeGeneralizedGravity(r.model, d, q)
    np.testing.assert_allclose(
        g, pin.computeGeneralizedGravity(full.model, df, np.r_[q, 0.1])[:2], atol=1e-12
    )
    r = load_robot(path, lock_joints={"j1": 0.5}, geometry=False)
    np.testing.assert_array_equal(r.locked_joints["j1"], [0.5])
    for locks, err, msg in (
        (["nope"], errors.JointError, "cannot lock 'nope'"),
        ({"j1": 3.0}, errors.JointError, "outside its limits"),
        ({"j1": [0.1, 0.2]}, errors.ShapeError, "1 entries"),
        (["j0", "j1", "j2"], errors.NoMovingJointError, "arm.urdf"),
    ):
        with pytest.raises(err, match=msg):
            load_robot(path, lock_joints=locks, geometry=False)


@pytest.mark.parametrize("jtype", ["floating", "planar"])
def test_floating_or_planar_base_is_refused_with_the_fix(kit, tmp_path, jtype):
    text = kit.robot(
        kit.link("world", m=None),
        kit.link("base", m=5.0, i=0.2),
        kit.link("l0"),
        f'<joint name="base_joint" type="{jtype}"><parent link="world"/><child link="base"/>'
        '<limit effort="0" velocity="0"/></joint>',
        kit.joint("j0", "base", "l0"),
    )
    path = kit.write(tmp_path, text)
    with pytest.raises(errors.FloatingBaseError, match=r"lock_joints=\['base_joint'\]"):
        load_robot(path, geometry=False)
    r = load_robot(path, lock_joints=["base_joint"], geometry=False)
    assert r.joint_names == ["j0"]
    bad = {"floating": [0, 0, 0, 0.5, 0, 0, 0.5], "planar": [0, 0, 0.5, 0.5]}[jtype]  # within the limits
    with pytest.raises(errors.JointError, match="unit quaternion"):
        load_robot(path, lock_joints={"base_joint": bad}, geometry=False)


def test_example_robot_data_floating_base_is_refused_and_bolted_by_locking_root_joint():
    with pytest.raises(errors.FloatingBaseError, match="root_joint"):
        load_robot("so100", geometry=False)
    r = load_robot("so100", lock_joints=["root_joint"], geometry=False)
    assert r.nq == r.nv == 6
    np.testing.assert_array_equal(r.locked_joints["root_joint"], [0, 0, 0, 0, 0, 0, 1])


def test_fixed_only_robot_is_a_named_error_naming_the_file(kit, tmp_path):
    text = kit.robot(
        kit.link("a"),
        kit.link("b"),
        '<joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint>',
    )
    path = kit.write(tmp_path, text, "statue.urdf")
    with pytest.raises(errors.NoMovingJointError, match="statue.urdf"):
        load_robot(path, geometry=False)


def test_mobile_manipulator_arm_by_locking_wheels_torso_and_head():
    base = ["torso_lift_joint", "head_1_joint", "head_2_joint", "wheel_left_joint", "wheel_right_joint"]
    full = load_robot("tiago_no_hand", geometry=False)
    arm = load_robot("tiago_no_hand", lock_joints=base, geometry=False)
    assert arm.joint_names == [f"arm_{k}_joint" for k in range(1, 8)]
    assert set(arm.locked_joints) == set(base)
    again = load_robot("tiago_no_hand", **arm.metadata["load_options"], geometry=False)  # JSON-able recipe
    assert again.joint_names == arm.joint_names
    # the continuous wheels are unbounded, so their neutral 0 is kept; the torso sits at its lower limit 0
    q_full = np.zeros(full.nq)
    keep = [full.joint_names.index(n) for n in arm.joint_names]
    q = np.array([0.3, -0.2, 0.5, 1.0, -0.4, 0.2, 0.1])
    q_full[keep] = q
    g_full = pin.computeGeneralizedGravity(full.model, full.model.createData(), q_full)[keep]
    np.testing.assert_allclose(
        pin.computeGeneralizedGravity(arm.model, arm.model.createData(), q), g_full, atol=1e-10
    )


def test_a_joint_mimicked_only_by_fixed_joints_is_a_gripper_drive_and_locked():
    """talos_arm: the fingers are fixed joints that mimic gripper_left_joint."""
    arm = load_robot("talos_arm", geometry=False)
    assert "gripper_left_joint" in arm.locked_joints and arm.nv == 6
    assert load_robot("talos_arm", keep_mimic=True, geometry=False).nv == 7  # no moving mimic joint: kept
