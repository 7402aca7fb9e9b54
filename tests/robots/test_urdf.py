"""arc_pin.robots.urdf: xacro (arguments, $(find)), tool prefixes, NaN inertials, parser messages, meshes."""

from __future__ import annotations

import os
import re

import pytest

from arc_pin import errors
from arc_pin.robots import load_robot


def test_tool_specific_namespace_prefixes_are_accepted(kit, tmp_path):
    # Drake's URDFs use drake: tags without declaring the namespace; urdfdom ignores them
    lim = '<limit lower="-1" upper="1" effort="3" velocity="2"><drake:acceleration value="5"/></limit>'
    text = kit.robot(
        kit.link("base", m=None),
        kit.link("l0"),
        kit.joint("j0", "base", "l0", limit=lim),
        '<drake:collision_filter_group name="g"/>',
    )
    r = load_robot(kit.write(tmp_path, text), geometry=False)
    assert r.joint_names == ["j0"] and r.effort_limit.tolist() == [3.0]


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
def test_xacro_is_expanded_with_its_arguments(kit, tmp_path, fname):
    path = kit.write(tmp_path, XACRO, fname)
    r = load_robot(path, xacro_args={"reach": "0.5"}, geometry=False)
    assert r.joint_names == ["l1_joint", "l2_joint"]
    assert r.model.jointPlacements[2].translation[0] == pytest.approx(0.5)
    assert r.model.inertias[1].mass == pytest.approx(1.5)
    default = load_robot(path, geometry=False)
    assert default.model.jointPlacements[2].translation[0] == pytest.approx(0.3)


def test_xacro_find_resolves_in_a_ros_workspace_without_ros(kit, tmp_path, monkeypatch):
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
    r = load_robot(kit.write(pkg / "urdf", main, "arm.urdf.xacro"), geometry=False)
    assert r.joint_names == ["l1_joint"] and r.model.inertias[1].mass == pytest.approx(2.5)


def test_broken_xacro_is_a_named_error(kit, tmp_path):
    path = kit.write(
        tmp_path, XACRO.replace('<xacro:seg name="l2"', '<xacro:nosuchmacro name="l2"'), "bad.urdf.xacro"
    )
    with pytest.raises(errors.XacroError, match="nosuchmacro"):
        load_robot(path, geometry=False)


@pytest.mark.parametrize(
    "where, values",
    [
        ("origin", dict(m=1.0, c="nan", i=0.02)),
        ("mass", dict(m="nan", c=0.1, i=0.02)),
        ("inertia", dict(m=1.0, c=0.1, i="inf")),
    ],
)
def test_nan_anywhere_in_an_inertial_names_the_link(kit, tmp_path, where, values):
    text = kit.BOX.format(**values)
    urdf = kit.robot(
        kit.link("base", m=None), f'<link name="bad_link">{text}</link>', kit.joint("j0", "base", "bad_link")
    )
    with pytest.raises(errors.InertiaError, match=f"'bad_link' has a non-finite <inertial> {where}"):
        load_robot(kit.write(tmp_path, urdf), geometry=False)


def test_parser_messages_go_into_the_error_not_the_terminal(kit, tmp_path, capfd):
    urdf = kit.robot(kit.link("base", m=None), kit.link("l0"), kit.joint("j0", "base", "no_such_link"))
    with pytest.raises(errors.URDFError) as info:
        load_robot(kit.write(tmp_path, urdf), geometry=False)
    out, err = capfd.readouterr()
    assert "no_such_link" in str(info.value)
    assert "no_such_link" not in err and "Error" not in err


def _mesh_robot(kit, filename):
    stl = (
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )
    vis = f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>'
    return stl, kit.robot(kit.link("base", m=None), kit.link("l0", extra=vis), kit.joint("j0", "base", "l0"))


@pytest.mark.parametrize(
    "how", ["relative", "package_dirs", "ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH", "ancestor"]
)
def test_meshes_resolve_relative_and_package_uris(kit, tmp_path, monkeypatch, how):
    fname = "meshes/part.stl" if how == "relative" else "package://my_pkg/meshes/part.stl"
    stl, urdf = _mesh_robot(kit, fname)
    pkg_root = {"AMENT_PREFIX_PATH": tmp_path / "prefix" / "share", "ancestor": tmp_path / "ws"}.get(
        how, tmp_path / "ws"
    )
    (pkg_root / "my_pkg" / "meshes").mkdir(parents=True)
    (pkg_root / "my_pkg" / "meshes" / "part.stl").write_text(stl)
    if how == "relative":
        (tmp_path / "meshes").mkdir()
        (tmp_path / "meshes" / "part.stl").write_text(stl)
        path = kit.write(tmp_path, urdf)
    elif how == "ancestor":
        (pkg_root / "my_pkg" / "urdf").mkdir()
        path = kit.write(pkg_root / "my_pkg" / "urdf", urdf)
    else:
        (tmp_path / "elsewhere").mkdir()
        path = kit.write(tmp_path / "elsewhere", urdf)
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


def test_missing_mesh_is_reported_and_dropped(kit, tmp_path):
    _, urdf = _mesh_robot(kit, "package://nowhere/x.stl")
    with pytest.warns(UserWarning, match="mesh.*not found.*package://nowhere/x.stl"):
        r = load_robot(kit.write(tmp_path, urdf))
    assert r.missing_meshes == ["package://nowhere/x.stl"] and r.visual_model.ngeoms == 0


@pytest.mark.parametrize(
    "joint_extra, match",
    [
        ('<origin xyz="0.3 nan 0"/>', "non-finite <origin>"),
        ('<dynamics damping="nan"/>', "<dynamics> damping=nan"),
    ],
)
def test_nan_in_a_joint_names_the_joint(kit, tmp_path, joint_extra, match):
    j = (
        '<joint name="bad_joint" type="revolute"><parent link="base"/><child link="l0"/>'
        f'{joint_extra}<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    )
    with pytest.raises(errors.JointError, match=f"'bad_joint' .*{re.escape(match)}"):
        load_robot(
            kit.write(tmp_path, kit.robot(kit.link("base", m=None), kit.link("l0"), j)), geometry=False
        )
