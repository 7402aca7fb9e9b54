"""Robots: the chapter-7 SCARA against (7.80), payloads, example-robot-data arms, validation errors."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arc_pin import errors
from arc_pin.dynamics import mass_matrix
from arc_pin.parameters import ParameterSpace, make_parameter_space
from arc_pin.robots import Payload, available_robots, load_robot

# ---------------------------------------------------------------------------------------------
# small URDFs written into tmp_path
# ---------------------------------------------------------------------------------------------
LINK = """  <link name="{name}">
    <inertial><origin xyz="{com} 0 0"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>
  </link>
"""
JOINT = """  <joint name="{name}" type="{jtype}">
    <parent link="{parent}"/><child link="{child}"/><origin xyz="{x} 0 0"/>
    <axis xyz="{axis}"/><limit lower="{lower}" upper="{upper}" effort="10" velocity="3"/>
    <dynamics damping="0.5" friction="0.25"/>
  </joint>
"""


def two_link_urdf(
    *,
    mass2="1.0",
    inertia2=("0.01", "0.02", "0.02"),
    axis2="0 0 1",
    lower2="-2",
    upper2="2",
    jtype2="revolute",
    tail="</robot>",
) -> str:
    ixx, iyy, izz = inertia2
    return (
        '<?xml version="1.0"?>\n<robot name="two_link">\n  <link name="base"/>\n'
        + LINK.format(name="l1", com=0.2, mass=2.0, ixx=0.01, iyy=0.03, izz=0.03)
        + LINK.format(name="l2", com=0.1, mass=mass2, ixx=ixx, iyy=iyy, izz=izz)
        + JOINT.format(
            name="j1", jtype="revolute", parent="base", child="l1", x=0, axis="0 0 1", lower=-2, upper=2
        )
        + JOINT.format(
            name="j2", jtype=jtype2, parent="l1", child="l2", x=0.4, axis=axis2, lower=lower2, upper=upper2
        )
        + tail
    )


def _write(tmp_path, text, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ---------------------------------------------------------------------------------------------
# the chapter-7 SCARA
# ---------------------------------------------------------------------------------------------
def test_scara_description(scara):
    assert scara.nq == scara.nv == 2
    assert scara.joint_names == ["joint_1", "joint_2"]
    np.testing.assert_array_equal(scara.effort_limit, [245.0, 39.2])
    np.testing.assert_allclose(scara.velocity_limit, 2 * np.pi * 1.1)
    np.testing.assert_array_equal(scara.armature, [0.267, 0.0])
    np.testing.assert_array_equal(scara.viscous, [1.0, 0.3])  # from the URDF <dynamics>
    np.testing.assert_array_equal(scara.coulomb, [3.0, 1.0])
    assert scara.metadata["encoder_counts_per_rev"] == [153600, 153600]
    assert scara.tip_frame == "tip"
    # joint spacing 0.36 m and 0.24 m
    m = scara.model
    d = m.createData()
    for q in ([0.0, 0.0], [0.7, -1.1]):
        pin.framesForwardKinematics(m, d, np.array(q))
        p2 = d.oMi[2].translation - d.oMi[1].translation
        tip = d.oMf[scara.frame_id("tip")].translation - d.oMi[2].translation
        assert np.linalg.norm(p2[:2]) == pytest.approx(0.36)
        assert np.linalg.norm(tip[:2]) == pytest.approx(0.24)
    # vertical axes: G = 0
    for q in np.random.default_rng(0).uniform(-3, 3, (5, 2)):
        np.testing.assert_allclose(pin.computeGeneralizedGravity(m, d, q), 0.0, atol=1e-12)


@pytest.mark.parametrize("mp", [0.0, 1.0, 9.0, 10.0])
def test_scara_mass_matrix_is_7_80_exactly(scara, mp, rng):
    robot = load_robot("ucb_nsk_scara", payload_mass=mp, geometry=False)
    assert robot.payload is not None and robot.payload.mass == mp
    p1, p2, p3 = 3.1623 + 0.194 * mp, 0.1062 + 0.0644 * mp, 0.17285 + 0.0864 * mp
    m = robot.model
    d = m.createData()
    for q in rng.uniform(-np.pi, np.pi, (6, 2)):
        c = np.cos(q[1])
        M780 = np.array([[p1 + 2 * p3 * c, p2 + p3 * c], [p2 + p3 * c, p2]])
        np.testing.assert_allclose(mass_matrix(m, d, q), M780, rtol=0, atol=1e-13)
    # with_payload_mass on the session robot gives the same model
    np.testing.assert_allclose(mass_matrix(scara.with_payload_mass(mp).model, d, q), M780, atol=1e-13)


@settings(max_examples=40, deadline=None)
@given(mp=st.floats(0.0, 10.0), q=st.tuples(st.floats(-6.0, 6.0), st.floats(-2.9, 2.9)))
def test_scara_mass_matrix_property(scara, mp, q):
    m = scara.with_payload_mass(mp).model
    p1, p2, p3 = 3.1623 + 0.194 * mp, 0.1062 + 0.0644 * mp, 0.17285 + 0.0864 * mp
    c = np.cos(q[1])
    M = mass_matrix(m, m.createData(), np.array(q))
    np.testing.assert_allclose(M, [[p1 + 2 * p3 * c, p2 + p3 * c], [p2 + p3 * c, p2]], rtol=0, atol=1e-13)


@pytest.mark.parametrize("name", available_robots())
def test_every_catalogued_robot_loads(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # some shipped models warn (consistency check)
        robot = load_robot(name, geometry=False)
    assert robot.nq == robot.nv >= 2
    assert robot.model.existFrame(robot.tip_frame)
    assert np.all(robot.effort_limit >= 0) and len(robot.joint_names) == robot.nv


def test_scara_has_drawable_geometry(scara):
    vis = scara.visual_model
    assert vis is not None and vis.ngeoms >= 4
    assert scara.collision_model is not None


def test_payload_adds_its_rigid_body_inertia(ur5, rng):
    """M_with − M_without = Jv^T m Jv + Jw^T R I R^T Jw at the payload's centre of mass."""
    com = np.array([0.02, -0.01, 0.05])
    inertia = np.array([[0.004, 0.0005, 0.0], [0.0005, 0.003, 0.0], [0.0, 0.0, 0.005]])
    payload = Payload(2.0, com, inertia)
    loaded = ur5.with_payload(payload)
    assert loaded.payload.frame == ur5.tip_frame
    m0, m1 = ur5.model, loaded.model
    d0, d1 = m0.createData(), m1.createData()
    fid = ur5.frame_id(ur5.tip_frame)
    for _ in range(3):
        q = pin.randomConfiguration(m0)
        # a frame at the payload's centre of mass
        pin.computeJointJacobians(m0, d0, q)
        pin.updateFramePlacements(m0, d0)
        oMc = d0.oMf[fid] * pin.SE3(np.eye(3), com)
        J = pin.getFrameJacobian(m0, d0, fid, pin.LOCAL_WORLD_ALIGNED)
        r = oMc.translation - d0.oMf[fid].translation
        Jv = J[:3] - pin.skew(r) @ J[3:]
        Jw = J[3:]
        R = oMc.rotation
        expected = 2.0 * Jv.T @ Jv + Jw.T @ (R @ inertia @ R.T) @ Jw
        np.testing.assert_allclose(mass_matrix(m1, d1, q) - mass_matrix(m0, d0, q), expected, atol=1e-12)
    # the session robot is untouched; with_payload(None) is the bare robot
    assert ur5.payload is None
    np.testing.assert_allclose(mass_matrix(loaded.with_payload(None).model, d0, q), mass_matrix(m0, d0, q))


def test_with_payload_keeps_joint_data_edited_on_the_model(scara):
    robot = scara.copy()
    robot.model.armature[:] = [0.3, 0.01]
    robot.model.friction[:] = [2.0, 0.5]
    loaded = robot.with_payload_mass(2.0)
    np.testing.assert_array_equal(loaded.armature, [0.3, 0.01])
    np.testing.assert_array_equal(loaded.coulomb, [2.0, 0.5])
    np.testing.assert_array_equal(scara.armature, [0.267, 0.0])  # the session robot is untouched


def test_panda_is_seven_dof_and_keeps_finger_mass(panda):
    """The fingers (a mimic pair) are locked; their mass is merged into link 7, not lost."""
    assert panda.nq == panda.nv == 7 and panda.joint_names[-1] == "panda_joint7"
    assert set(panda.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    full = pin.buildModelFromUrdf(str(panda.urdf_path))  # Pinocchio's own parse: 9 joints
    assert full.nv == 9
    mass = [sum(m.inertias[i].mass for i in range(1, m.njoints)) for m in (panda.model, full)]
    assert mass[0] == pytest.approx(mass[1], rel=1e-12)
    for keep in ({"keep_fingers": True}, {"keep_mimic": True}):
        with pytest.raises(errors.MimicJointError, match="Pinocchio 4.1 cannot simulate"):
            load_robot("panda", geometry=False, **keep)


def test_ur5_and_catalogue(ur5):
    assert ur5.nv == 6 and ur5.tip_frame == "tool0"
    names = available_robots()
    assert names[0] == "ucb_nsk_scara" and {"panda", "ur5"} <= set(names)


def test_friction_and_armature_options_override_the_file(tmp_path):
    path = _write(tmp_path, two_link_urdf())
    r = load_robot(path)
    np.testing.assert_array_equal(r.viscous, [0.5, 0.5])  # URDF <dynamics damping>
    np.testing.assert_array_equal(r.coulomb, [0.25, 0.25])  # URDF <dynamics friction>
    np.testing.assert_array_equal(r.armature, [0.0, 0.0])
    r = load_robot(str(path), armature=[0.1, 0.2], viscous=0.0, coulomb=[1.0, 2.0])
    np.testing.assert_array_equal(r.armature, [0.1, 0.2])
    np.testing.assert_array_equal(r.viscous, [0.0, 0.0])
    np.testing.assert_array_equal(r.coulomb, [1.0, 2.0])
    np.testing.assert_array_equal(r.effort_limit, [10.0, 10.0])
    # the side-car JSON supplies what the URDF cannot carry
    (tmp_path / "arm.json").write_text(
        '{"armature": [0.3, 0.4], "metadata": {"encoder_counts_per_rev": [4096, 4096]}}'
    )
    r = load_robot(path)
    np.testing.assert_array_equal(r.armature, [0.3, 0.4])
    assert r.metadata["encoder_counts_per_rev"] == [4096, 4096]


def test_user_urdf_inconsistent_inertia_loads_with_strict_false(tmp_path):
    path = _write(tmp_path, two_link_urdf(inertia2=("0.01", "0.01", "0.05")))
    with pytest.warns(UserWarning, match="triangle"):
        r = load_robot(path, strict=False)
    assert r.nv == 2


def test_payload_validation_and_scaling():
    law = Payload(1.0, [0, 0, 0.1], np.diag([0.01, 0.01, 0.02]), frame="tip")
    big = law.scaled(4.0)
    assert big.mass == 4.0 and np.allclose(big.inertia, np.diag([0.04, 0.04, 0.08]))
    assert Payload(0.0).scaled(3.0).mass == 3.0
    with pytest.raises(ValueError):
        law.com[0] = 1.0  # read-only


def test_parameter_space_and_robot_errors_are_rooted_at_arcpinerror():
    assert issubclass(errors.RobotNotFoundError, errors.ArcPinError)
    assert issubclass(errors.BoundsError, errors.ArcPinError)


# ---------------------------------------------------------------------------------------------
# one table of bad inputs, each asserting its named error and what the message says
# ---------------------------------------------------------------------------------------------
def _robot_case(text, **kw):
    def run(tmp_path, scara):
        load_robot(_write(tmp_path, text), geometry=False, **kw)

    return run


def _call(fn):
    def run(tmp_path, scara):
        fn(scara)

    return run


def _space(**kw):
    base = dict(
        names=["a", "b"],
        nominal=[1.0, 1.0],
        lower=[0.0, 0.0],
        upper=[2.0, 2.0],
        phi0=np.zeros(26),
        P=np.zeros((26, 2)),
        nv=2,
    )
    base.update(kw)
    return _call(lambda scara: ParameterSpace(**base))


def _regress(**bad):
    def fn(scara):
        from arc_pin.dynamics import slotine_li_regressor

        args = dict(q=np.zeros(2), dq=np.zeros(2), dqr=np.zeros(2), ddqr=np.zeros(2))
        args.update(bad)
        slotine_li_regressor(scara.model, scara.model.createData(), **args)

    return _call(fn)


BAD = [
    (
        "missing file",
        lambda tmp_path, scara: load_robot(tmp_path / "nope.urdf"),
        errors.RobotNotFoundError,
        "does not exist",
    ),
    ("bad XML", _robot_case(two_link_urdf(tail="</robt>")), errors.URDFError, "not well-formed"),
    ("not a robot", _robot_case("<?xml version='1.0'?><sdf/>"), errors.URDFError, "expected <robot>"),
    ("bad number", _robot_case(two_link_urdf(mass2="heavy")), errors.URDFError, "expected numbers"),
    ("negative mass", _robot_case(two_link_urdf(mass2="-1.0")), errors.InertiaError, "expected a positive"),
    ("NaN mass", _robot_case(two_link_urdf(mass2="nan")), errors.InertiaError, "finite"),
    (
        "inconsistent inertia",
        _robot_case(two_link_urdf(inertia2=("0.01", "0.01", "0.05"))),
        errors.InertiaError,
        "triangle inequalities",
    ),
    (
        "negative inertia",
        _robot_case(two_link_urdf(inertia2=("-0.01", "0.02", "0.02"))),
        errors.InertiaError,
        "pseudo-inertia",
    ),
    ("zero axis", _robot_case(two_link_urdf(axis2="0 0 0")), errors.JointError, "non-zero vector"),
    (
        "lower > upper",
        _robot_case(two_link_urdf(lower2="1.5", upper2="-1.5")),
        errors.JointError,
        "above upper limit",
    ),
    (
        "unknown robot",
        lambda tmp_path, scara: load_robot("no_such_arm"),
        errors.RobotNotFoundError,
        "ucb_nsk_scara",
    ),
    (
        "bad tip frame",
        lambda tmp_path, scara: load_robot("ucb_nsk_scara", tip_frame="hand", geometry=False),
        errors.FrameError,
        "does not exist",
    ),
    (
        "armature shape",
        lambda tmp_path, scara: load_robot("ucb_nsk_scara", armature=[1, 2, 3]),
        errors.ShapeError,
        "shape (2,)",
    ),
    (
        "negative friction",
        lambda tmp_path, scara: load_robot("ucb_nsk_scara", coulomb=-1.0),
        errors.ParameterError,
        ">= 0",
    ),
    (
        "payload and payload_mass",
        lambda tmp_path, scara: load_robot("ucb_nsk_scara", payload_mass=1, payload=Payload(1.0)),
        errors.ParameterError,
        "not both",
    ),
    ("payload negative mass", _call(lambda scara: Payload(-1.0)), errors.InertiaError, ">= 0"),
    ("payload NaN mass", _call(lambda scara: Payload(float("nan"))), errors.InertiaError, "finite"),
    ("payload com shape", _call(lambda scara: Payload(1.0, com=[0, 0])), errors.ShapeError, "(3,)"),
    (
        "payload inertia shape",
        _call(lambda scara: Payload(1.0, inertia=np.eye(2))),
        errors.ShapeError,
        "(3, 3)",
    ),
    (
        "payload inconsistent",
        _call(lambda scara: Payload(1.0, inertia=np.diag([0.1, 0.1, 0.5]))),
        errors.InertiaError,
        "triangle",
    ),
    (
        "payload unknown frame",
        _call(lambda scara: scara.with_payload(Payload(1.0, frame="hand"))),
        errors.FrameError,
        "does not exist",
    ),
    ("unknown frame", _call(lambda scara: scara.frame_id("hand")), errors.FrameError, "frames:"),
    ("bounds lower >= upper", _space(lower=[0.0, 2.0]), errors.BoundsError, "lower bounds must be < upper"),
    ("nominal outside bounds", _space(nominal=[1.0, 3.0]), errors.BoundsError, "b (3.0 not in [0.0, 2.0])"),
    ("bounds shape", _space(upper=[2.0, 2.0, 2.0]), errors.ShapeError, "shape (2,)"),
    ("P shape", _space(P=np.zeros((26, 3))), errors.ShapeError, "P must have shape (26, 2)"),
    ("phi0 shape", _space(phi0=np.zeros(25)), errors.ShapeError, "phi0"),
    ("NaN nominal", _space(nominal=[np.nan, 1.0]), errors.NonFiniteError, "finite"),
    ("duplicate names", _space(names=["a", "a"]), errors.ParameterError, "unique"),
    (
        "unknown preset",
        _call(lambda scara: make_parameter_space(scara, "everything")),
        errors.ParameterError,
        "expected one of",
    ),
    (
        "unknown option",
        _call(lambda scara: make_parameter_space(scara, "payload", margn=0.1)),
        errors.ParameterError,
        "margn",
    ),
    (
        "preset bounds inverted",
        _call(lambda scara: make_parameter_space(scara, "payload", bounds=(5.0, 1.0))),
        errors.BoundsError,
        "m_p",
    ),
    (
        "preset nominal outside",
        _call(lambda scara: make_parameter_space(scara, "payload", nominal=11.0)),
        errors.BoundsError,
        "m_p",
    ),
    (
        "negative margin",
        _call(lambda scara: make_parameter_space(scara, "links", margin=-0.1)),
        errors.ParameterError,
        "margin",
    ),
    ("regressor q shape", _regress(q=np.zeros(3)), errors.ShapeError, "q must have shape (2,)"),
    ("regressor NaN velocity", _regress(dq=np.array([0.0, np.nan])), errors.NonFiniteError, "dq"),
    ("regressor inf acceleration", _regress(ddqr=np.array([np.inf, 0.0])), errors.NonFiniteError, "ddqr"),
]


@pytest.mark.parametrize("case, action, error, message", BAD, ids=[b[0] for b in BAD])
def test_bad_inputs_raise_named_errors(case, action, error, message, tmp_path, scara):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(error) as info:
            action(tmp_path, scara)
    assert isinstance(info.value, errors.ArcPinError)
    assert message in str(info.value), f"{case}: message {str(info.value)!r} lacks {message!r}"


def test_ur3_is_not_the_ur5():
    # example-robot-data 5.0 maps "ur3" to its UR5 loader; arc_pin loads the UR3's own URDF
    ur3, ur5 = load_robot("ur3"), load_robot("ur5")
    assert ur3.urdf_path.name == "ur3_robot.urdf"
    assert ur3.model.inertias[1].mass != ur5.model.inertias[1].mass
