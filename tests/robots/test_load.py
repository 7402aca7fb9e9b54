"""load_robot on hand-made URDFs (continuous, mimic, locked, floating, fixed-only, xacro, limits) and on
every example-robot-data robot."""

from __future__ import annotations

import logging
import os
import warnings

import numpy as np
import pinocchio as pin
import pytest

from arc_pin import errors
from arc_pin.dynamics import slotine_li_regressor
from arc_pin.robots import example_robot_data_names, load_robot

BOX = (
    '<inertial><origin xyz="{c} 0.01 0.02"/><mass value="{m}"/>'
    '<inertia ixx="{i}" ixy="0.001" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>'
)


def link(name, m=1.0, c=0.1, i=0.02, extra=""):
    return f'<link name="{name}">{BOX.format(m=m, c=c, i=i) if m is not None else ""}{extra}</link>\n'


def joint(name, parent, child, jtype="revolute", axis="0 0 1", xyz="0.3 0 0", limit=True, extra=""):
    lim = '<limit lower="-2" upper="2" effort="20" velocity="3"/>' if limit is True else (limit or "")
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="0.1 0.2 0.3"/><axis xyz="{axis}"/>{lim}{extra}</joint>\n'
    )


def robot(*parts, name="arm"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "".join(parts) + "</robot>\n"


def write(tmp_path, text, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(text)
    return p


def chain(types, limits=None):
    """base + one link per joint type, joint axes alternating z / y."""
    parts = [link("base", m=None)]
    for k, jt in enumerate(types):
        parts.append(link(f"l{k}", m=1.0 + k, c=0.1 + 0.05 * k))
        lim = True if limits is None else limits[k]
        parts.append(
            joint(
                f"j{k}", "base" if k == 0 else f"l{k - 1}", f"l{k}", jt, ("0 0 1", "0 1 0")[k % 2], limit=lim
            )
        )
    return robot(*parts)


# ---------------------------------------------------------------------------------------------
# continuous joints: revolute without position limits, the same dynamics as Pinocchio's (cos, sin)
# ---------------------------------------------------------------------------------------------
def test_continuous_joints_load_as_unbounded_revolute_with_rubx_dynamics(tmp_path, rng):
    # joint 0 continuous without <limit>, joint 1 revolute, joint 2 continuous with effort/velocity
    path = write(
        tmp_path,
        chain(["continuous", "revolute", "continuous"], [None, True, '<limit effort="7" velocity="2"/>']),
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


# ---------------------------------------------------------------------------------------------
# mimic joints and lock_joints
# ---------------------------------------------------------------------------------------------
def gripper_urdf():
    return robot(
        link("base", m=None),
        link("l0", m=2.0),
        link("hand", m=0.5),
        link("f1", m=0.1, i=0.001),
        link("f2", m=0.1, i=0.001),
        joint("j0", "base", "l0"),
        joint("wrist", "l0", "hand", axis="0 1 0"),
        joint(
            "f1_joint",
            "hand",
            "f1",
            "prismatic",
            "0 1 0",
            "0 0 0.1",
            '<limit lower="0" upper="0.04" effort="5" velocity="0.1"/>',
        ),
        joint(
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


def test_mimic_joints_are_locked_with_the_joint_they_mimic(tmp_path, caplog):
    path = write(tmp_path, gripper_urdf())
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


def test_lock_joints_names_mapping_and_errors(tmp_path):
    path = write(
        tmp_path,
        chain(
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


# ---------------------------------------------------------------------------------------------
# bases, fixed-only robots, xacro, NaN, parser messages
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("jtype", ["floating", "planar"])
def test_floating_or_planar_base_is_refused_with_the_fix(tmp_path, jtype):
    text = robot(
        link("world", m=None),
        link("base", m=5.0, i=0.2),
        link("l0"),
        f'<joint name="base_joint" type="{jtype}"><parent link="world"/><child link="base"/>'
        '<limit effort="0" velocity="0"/></joint>',
        joint("j0", "base", "l0"),
    )
    path = write(tmp_path, text)
    with pytest.raises(errors.FloatingBaseError, match=r"lock_joints=\['base_joint'\]"):
        load_robot(path, geometry=False)
    r = load_robot(path, lock_joints=["base_joint"], geometry=False)
    assert r.joint_names == ["j0"]


def test_example_robot_data_floating_base_is_refused_and_bolted_by_locking_root_joint():
    with pytest.raises(errors.FloatingBaseError, match="root_joint"):
        load_robot("so100", geometry=False)
    r = load_robot("so100", lock_joints=["root_joint"], geometry=False)
    assert r.nq == r.nv == 6
    np.testing.assert_array_equal(r.locked_joints["root_joint"], [0, 0, 0, 0, 0, 0, 1])


def test_tool_specific_namespace_prefixes_are_accepted(tmp_path):
    # Drake's URDFs use drake: tags without declaring the namespace; urdfdom ignores them
    lim = '<limit lower="-1" upper="1" effort="3" velocity="2"><drake:acceleration value="5"/></limit>'
    text = robot(
        link("base", m=None),
        link("l0"),
        joint("j0", "base", "l0", limit=lim),
        '<drake:collision_filter_group name="g"/>',
    )
    r = load_robot(write(tmp_path, text), geometry=False)
    assert r.joint_names == ["j0"] and r.effort_limit.tolist() == [3.0]


def test_fixed_only_robot_is_a_named_error_naming_the_file(tmp_path):
    text = robot(
        link("a"), link("b"), '<joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint>'
    )
    path = write(tmp_path, text, "statue.urdf")
    with pytest.raises(errors.NoMovingJointError, match="statue.urdf"):
        load_robot(path, geometry=False)


XACRO = """<?xml version="1.0"?>
<robot name="xarm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="reach" default="0.3"/>
  <xacro:property name="m" value="1.5"/>
  <xacro:macro name="seg" params="name parent">
    <link name="${name}">
      <inertial><origin xyz="0.1 0.01 0.02"/><mass value="${m}"/>
        <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    </link>
    <joint name="${name}_joint" type="revolute"><parent link="${parent}"/><child link="${name}"/>
      <origin xyz="$(arg reach) 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
  </xacro:macro>
  <link name="base"/>
  <xacro:seg name="l1" parent="base"/>
  <xacro:seg name="l2" parent="l1"/>
</robot>
"""


@pytest.mark.parametrize("fname", ["arm.urdf.xacro", "arm.xacro", "arm.urdf"])
def test_xacro_is_expanded_with_its_arguments(tmp_path, fname):
    path = write(tmp_path, XACRO, fname)
    r = load_robot(path, xacro_args={"reach": "0.5"}, geometry=False)
    assert r.joint_names == ["l1_joint", "l2_joint"]
    assert r.model.jointPlacements[2].translation[0] == pytest.approx(0.5)
    assert r.model.inertias[1].mass == pytest.approx(1.5)
    default = load_robot(path, geometry=False)
    assert default.model.jointPlacements[2].translation[0] == pytest.approx(0.3)


def test_xacro_find_resolves_in_a_ros_workspace_without_ros(tmp_path, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    pkg = tmp_path / "ws" / "my_arm_description"
    (pkg / "urdf").mkdir(parents=True)
    macro = XACRO[XACRO.index("  <xacro:macro") : XACRO.index("  </xacro:macro>") + len("  </xacro:macro>")]
    (pkg / "urdf" / "seg.xacro").write_text(
        '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '<xacro:property name="m" value="2.5"/>\n' + macro.replace("$(arg reach)", "0.3") + "\n</robot>\n"
    )
    main = (
        '<?xml version="1.0"?>\n<robot name="ws_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '<xacro:include filename="$(find my_arm_description)/urdf/seg.xacro"/>\n<link name="base"/>\n'
        '<xacro:seg name="l1" parent="base"/>\n</robot>\n'
    )
    r = load_robot(write(pkg / "urdf", main, "arm.urdf.xacro"), geometry=False)
    assert r.joint_names == ["l1_joint"] and r.model.inertias[1].mass == pytest.approx(2.5)


def test_broken_xacro_is_a_named_error(tmp_path):
    path = write(
        tmp_path, XACRO.replace('<xacro:seg name="l2"', '<xacro:nosuchmacro name="l2"'), "bad.urdf.xacro"
    )
    with pytest.raises(errors.XacroError, match="nosuchmacro"):
        load_robot(path, geometry=False)


@pytest.mark.parametrize(
    "where, text",
    [
        ("origin", BOX.format(m=1.0, c="nan", i=0.02)),
        ("mass", BOX.format(m="nan", c=0.1, i=0.02)),
        ("inertia", BOX.format(m=1.0, c=0.1, i="inf")),
    ],
)
def test_nan_anywhere_in_an_inertial_names_the_link(tmp_path, where, text):
    urdf = robot(
        link("base", m=None), f'<link name="bad_link">{text}</link>', joint("j0", "base", "bad_link")
    )
    with pytest.raises(errors.InertiaError, match=f"'bad_link' has a non-finite <inertial> {where}"):
        load_robot(write(tmp_path, urdf), geometry=False)


def test_parser_messages_go_into_the_error_not_the_terminal(tmp_path, capfd):
    urdf = robot(link("base", m=None), link("l0"), joint("j0", "base", "no_such_link"))
    with pytest.raises(errors.URDFError) as info:
        load_robot(write(tmp_path, urdf), geometry=False)
    out, err = capfd.readouterr()
    assert "no_such_link" in str(info.value)
    assert "no_such_link" not in err and "Error" not in err


def test_massless_fixed_links_and_world_root_are_fine_in_strict_mode(tmp_path):
    # a world-fixed root with mass 0 and an (inconsistent) inertia, a massless tool frame: never simulated
    urdf = robot(
        '<link name="base"><inertial><mass value="0"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="5"/></inertial></link>\n',
        link("l0"),
        '<link name="tool"/>\n',
        joint("j0", "base", "l0"),
        '<joint name="tool_joint" type="fixed"><parent link="l0"/><child link="tool"/></joint>\n',
    )
    r = load_robot(write(tmp_path, urdf), strict=True, geometry=False)
    assert r.nv == 1 and r.model.existFrame("tool")


def test_massless_leaf_joint_is_a_singular_mass_matrix(tmp_path):
    urdf = robot(
        link("base", m=None),
        link("l0"),
        '<link name="l1"/>',
        joint("j0", "base", "l0"),
        joint("j1", "l0", "l1"),
    )
    with pytest.raises(errors.InertiaError, match=r"joint\(s\) \['j1'\] move no mass"):
        load_robot(write(tmp_path, urdf), geometry=False)
    assert load_robot(write(tmp_path, urdf), armature=0.01, geometry=False).nv == 2  # an armature fixes it


def test_limits_of_zero_are_not_given_and_options_override(tmp_path):
    lim = '<limit lower="-1" upper="1" effort="0" velocity="0"/>'
    path = write(tmp_path, chain(["revolute", "revolute"], [lim, True]))
    with pytest.warns(
        UserWarning, match=r"no effort limit for joints \['j0'\] and no velocity limit for joints \['j0'\]"
    ):
        r = load_robot(path, geometry=False)
    np.testing.assert_array_equal(r.effort_limit, [np.inf, 20])
    np.testing.assert_array_equal(r.velocity_limit, [np.inf, 3])
    np.testing.assert_array_equal(r.limits_given["velocity"], [False, True])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = load_robot(path, effort_limit=[5, 6], velocity_limit=2.0, geometry=False)
    np.testing.assert_array_equal(r.effort_limit, [5, 6])
    assert r.limits_given["effort"].all()
    with pytest.raises(errors.ParameterError, match="> 0"):
        load_robot(path, effort_limit=0.0, geometry=False)


# ---------------------------------------------------------------------------------------------
# meshes
# ---------------------------------------------------------------------------------------------
def test_example_robot_data_urdf_by_path_keeps_its_meshes(panda):
    r = load_robot(str(panda.urdf_path), strict=False)
    vis = r.visual_model
    assert vis is not None and vis.ngeoms == panda.visual_model.ngeoms > 0
    assert r.missing_meshes == []
    for g in vis.geometryObjects:
        assert os.path.isabs(g.meshPath) and os.path.isfile(g.meshPath), g.meshPath
        assert g.parentJoint < r.model.njoints  # the geometry of the reduced (7-joint) model


def _mesh_robot(filename):
    stl = (
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )
    vis = f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>'
    return stl, robot(link("base", m=None), link("l0", extra=vis), joint("j0", "base", "l0"))


@pytest.mark.parametrize(
    "how", ["relative", "package_dirs", "ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH", "ancestor"]
)
def test_meshes_resolve_relative_and_package_uris(tmp_path, monkeypatch, how):
    fname = "meshes/part.stl" if how == "relative" else "package://my_pkg/meshes/part.stl"
    stl, urdf = _mesh_robot(fname)
    pkg_root = {"AMENT_PREFIX_PATH": tmp_path / "prefix" / "share", "ancestor": tmp_path / "ws"}.get(
        how, tmp_path / "ws"
    )
    (pkg_root / "my_pkg" / "meshes").mkdir(parents=True)
    (pkg_root / "my_pkg" / "meshes" / "part.stl").write_text(stl)
    if how == "relative":
        (tmp_path / "meshes").mkdir()
        (tmp_path / "meshes" / "part.stl").write_text(stl)
        path = write(tmp_path, urdf)
    elif how == "ancestor":
        (pkg_root / "my_pkg" / "urdf").mkdir()
        path = write(pkg_root / "my_pkg" / "urdf", urdf)
    else:
        (tmp_path / "elsewhere").mkdir()
        path = write(tmp_path / "elsewhere", urdf)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    kw = {}
    if how == "package_dirs":
        kw["package_dirs"] = [str(pkg_root)]
    elif how == "ROS_PACKAGE_PATH":
        monkeypatch.setenv("ROS_PACKAGE_PATH", str(pkg_root / "my_pkg"))
    elif how == "AMENT_PREFIX_PATH":
        monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    r = load_robot(path, **kw)
    (g,) = r.visual_model.geometryObjects
    assert os.path.samefile(
        g.meshPath,
        pkg_root / "my_pkg" / "meshes" / "part.stl"
        if how != "relative"
        else tmp_path / "meshes" / "part.stl",
    )


def test_missing_mesh_is_reported_and_dropped(tmp_path):
    _, urdf = _mesh_robot("package://nowhere/x.stl")
    with pytest.warns(UserWarning, match="mesh.*not found.*package://nowhere/x.stl"):
        r = load_robot(write(tmp_path, urdf))
    assert r.missing_meshes == ["package://nowhere/x.stl"] and r.visual_model.ngeoms == 0


# ---------------------------------------------------------------------------------------------
# the whole example-robot-data collection: loads with nq == nv, or a named error
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", example_robot_data_names())
def test_every_example_robot_data_robot_loads_or_is_refused_by_name(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = load_robot(name, geometry=False)
        except errors.ArcPinError as exc:
            assert isinstance(
                exc, (errors.FloatingBaseError, errors.URDFError, errors.JointError, errors.InertiaError)
            )
            assert name in str(exc) or ".urdf" in str(exc)
            return
    assert r.nq == r.nv >= 1
    for i in range(1, r.model.njoints):
        assert r.model.joints[i].nq == 1
    q = np.clip(pin.neutral(r.model), r.model.lowerPositionLimit, r.model.upperPositionLimit)
    tau = pin.aba(r.model, r.model.createData(), q, np.zeros(r.nv), np.zeros(r.nv))
    assert np.all(np.isfinite(tau))
