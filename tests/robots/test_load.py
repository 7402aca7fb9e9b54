"""arc_pin.robots.load: inertias of the simulated bodies, limits not given, meshes of a URDF by path,
every example-robot-data robot by name."""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from arc_pin import errors
from arc_pin.robots import example_robot_data_names, load_robot


def test_massless_fixed_links_and_world_root_are_fine_in_strict_mode(kit, tmp_path):
    # a world-fixed root with mass 0 and an (inconsistent) inertia, a massless tool frame: never simulated
    urdf = kit.robot(
        '<link name="base"><inertial><mass value="0"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="5"/></inertial></link>\n',
        kit.link("l0"),
        '<link name="tool"/>\n',
        kit.joint("j0", "base", "l0"),
        '<joint name="tool_joint" type="fixed"><parent link="l0"/><child link="tool"/></joint>\n',
    )
    r = load_robot(kit.write(tmp_path, urdf), strict=True, geometry=False)
    assert r.nv == 1 and r.model.existFrame("tool")


def test_massless_leaf_joint_is_a_singular_mass_matrix(kit, tmp_path):
    urdf = kit.robot(
        kit.link("base", m=None),
        kit.link("l0"),
        '<link name="l1"/>',
        kit.joint("j0", "base", "l0"),
        kit.joint("j1", "l0", "l1"),
    )
    with pytest.raises(errors.InertiaError, match=r"joint\(s\) \['j1'\] move no mass"):
        load_robot(kit.write(tmp_path, urdf), geometry=False)
    assert (
        load_robot(kit.write(tmp_path, urdf), armature=0.01, geometry=False).nv == 2
    )  # an armature fixes it


def test_limits_of_zero_are_not_given_and_options_override(kit, tmp_path):
    lim = '<limit lower="-1" upper="1" effort="0" velocity="0"/>'
    path = kit.write(tmp_path, kit.chain(["revolute", "revolute"], [lim, True]))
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


def test_example_robot_data_urdf_by_path_keeps_its_meshes(panda):
    r = load_robot(str(panda.urdf_path), strict=False)
    vis = r.visual_model
    assert vis is not None and vis.ngeoms == panda.visual_model.ngeoms > 0
    assert r.missing_meshes == []
    for g in vis.geometryObjects:
        assert os.path.isabs(g.meshPath) and os.path.isfile(g.meshPath), g.meshPath
        assert g.parentJoint < r.model.njoints  # the geometry of the reduced (7-joint) model


def _documented() -> dict[str, str]:
    """docs/robots.md's table of every example-robot-data robot: name -> "nq, nv" or the error class."""
    text = (Path(__file__).parents[2] / "docs" / "robots.md").read_text()
    table = text[text.index("**Every example-robot-data robot, loaded by name**") :]
    rows = {}
    for line in table.splitlines()[1:]:
        if line.startswith("| `"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            outcome = cells[2] if cells[1] == "loads" else re.match(r"`(\w+)`", cells[3]).group(1)
            for name in re.findall(r"`([\w-]+)`", cells[0]):
                rows[name] = outcome
        elif rows and not line.strip():
            break
    return rows


DOCUMENTED = _documented()


@pytest.mark.parametrize("name", example_robot_data_names())
def test_every_example_robot_data_robot_loads_or_is_refused_as_documented(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = load_robot(name, geometry=False)
        except errors.ArcPinError as exc:
            assert isinstance(
                exc, (errors.FloatingBaseError, errors.URDFError, errors.JointError, errors.InertiaError)
            )
            assert name in str(exc) or ".urdf" in str(exc)
            assert DOCUMENTED[name] == type(exc).__name__
            return
    assert DOCUMENTED[name] == f"{r.nq}, {r.nv}"
    assert r.nq == r.nv >= 1
    for i in range(1, r.model.njoints):
        assert r.model.joints[i].nq == 1
    q = np.clip(pin.neutral(r.model), r.model.lowerPositionLimit, r.model.upperPositionLimit)
    tau = pin.aba(r.model, r.model.createData(), q, np.zeros(r.nv), np.zeros(r.nv))
    assert np.all(np.isfinite(tau))


def test_a_geometry_that_cannot_be_built_warns_and_the_other_is_still_reduced(kit, tmp_path):
    (tmp_path / "part.stl").write_text("not a mesh")
    vis = '<visual><geometry><mesh filename="part.stl"/></geometry></visual>'
    col = '<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>'
    text = kit.robot(
        kit.link("base", m=None), kit.link("l0", extra=vis + col), kit.link("l1"),
        kit.joint("j0", "base", "l0"), kit.joint("j1", "l0", "l1"),
    )  # fmt: skip
    r = load_robot(kit.write(tmp_path, text), lock_joints=["j1"])
    with pytest.warns(UserWarning, match="cannot build the VISUAL geometry"):
        assert r.visual_model is None
    (box,) = r.collision_model.geometryObjects
    assert box.parentJoint == 1 and r.model.njoints == 2
