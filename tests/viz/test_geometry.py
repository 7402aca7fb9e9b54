"""What the viewer draws: the robot's Pinocchio geometry, the fall-backs, the overlays."""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.errors import ViewerError
from arc_pin.viz import geometry as geo


def erd_urdf(name: str) -> Path:
    """The .urdf file of an example-robot-data robot in its share folder (found by the package)."""
    import example_robot_data as erd
    from example_robot_data.robots_loader import getModelPath

    cls = erd.ROBOTS[name]
    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    return Path(os.path.normpath(os.path.join(getModelPath(sub), sub)))


def _world_points(model, gm, q):
    data, gdata = model.createData(), pin.GeometryData(gm)
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, gm, gdata)
    return data, {go.name: gdata.oMg[i] for i, go in enumerate(gm.geometryObjects)}


def test_stick_figure_cylinders_join_the_joints_in_any_pose(ur5, rng):
    model = ur5.model
    gm = geo.stick_figure(model)
    q = pin.randomConfiguration(model)
    data, placed = _world_points(model, gm, q)
    for j in range(1, model.njoints):
        # a sphere sits on every joint
        np.testing.assert_allclose(
            placed[f"stick_{model.names[j]}_joint"].translation, data.oMi[j].translation
        )
    for c in range(2, model.njoints):
        p, a, b = model.parents[c], data.oMi[model.parents[c]].translation, data.oMi[c].translation
        if np.linalg.norm(a - b) < 1e-6:
            continue
        # some cylinder of the parent joint is centred on the midpoint, along the segment, of its length
        cyl = [
            (M, go.geometry)
            for go in gm.geometryObjects
            if go.name.startswith(f"stick_{model.names[p]}_link")
            for M in [placed[go.name]]
            if np.allclose(M.translation, (a + b) / 2, atol=1e-9)
        ]
        assert len(cyl) == 1, model.names[c]
        M, shape = cyl[0]
        assert math.isclose(2 * shape.halfLength, float(np.linalg.norm(b - a)), rel_tol=1e-9)
        np.testing.assert_allclose(abs(M.rotation[:, 2] @ (b - a)) / np.linalg.norm(b - a), 1.0, atol=1e-9)


def test_robot_geometry_is_drawn_from_its_own_visual_model(panda):
    """The Panda (fingers locked) is drawn from the GeometryModel its loader built, meshes and all."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no substitution, no warning
        gm = geo.drawable_visuals(panda, panda.model, "panda")
    ref = panda.visual_model
    assert [g.name for g in gm.geometryObjects] == [g.name for g in ref.geometryObjects]
    assert all(g.parentJoint < panda.model.njoints for g in gm.geometryObjects)
    assert {p.suffix for p in geo.mesh_files(gm)} == {".dae"} and len(geo.mesh_files(gm)) >= 8


def test_an_unreadable_mesh_is_named_and_its_link_drawn_from_collision_geometry(ur5, tmp_path):
    vm, cm = ur5.visual_model.copy(), ur5.collision_model
    victim = vm.geometryObjects[3]
    victim.meshPath = str(tmp_path / "gone" / "forearm.dae")
    stand_in = SimpleNamespace(visual_model=vm, collision_model=cm)
    with pytest.warns(UserWarning, match="forearm.dae"):
        gm = geo.drawable_visuals(stand_in, ur5.model, "ur5")
    names = [g.name for g in gm.geometryObjects]
    assert victim.name not in names and len(names) == vm.ngeoms  # the other visuals are kept
    subs = [g for g in gm.geometryObjects if g.name.startswith("collision_")]
    assert [g.parentJoint for g in subs] == [victim.parentJoint]


def test_no_geometry_at_all_is_a_stick_figure_with_a_warning(ur5):
    bare = SimpleNamespace(visual_model=None, collision_model=None)
    with pytest.warns(UserWarning, match="no visual geometry"):
        gm = geo.drawable_visuals(bare, ur5.model, "bare")
    assert {g.parentJoint for g in gm.geometryObjects} == set(range(1, ur5.model.njoints))
    assert all(g.name.startswith("stick_") for g in gm.geometryObjects)


def test_geometry_of_another_model_is_a_viewer_error(panda, scara):
    """The 9-joint Panda's geometry on the 2-joint SCARA: refused, never drawn on wrong joints."""
    other = SimpleNamespace(visual_model=panda.visual_model, collision_model=None)
    with pytest.raises(ViewerError, match="does not belong"):
        geo.drawable_visuals(other, scara.model, "scara")


def test_geometry_of_the_unlocked_model_on_a_locked_one_is_a_viewer_error(ur5):
    """The full UR5's geometry on the UR5 with its shoulder locked: joints shift by one below it."""
    from arc_pin.robots import load_robot

    locked = load_robot("ur5", lock_joints={"shoulder_lift_joint": 0.0})
    assert locked.model.nq == 5
    geo.drawable_visuals(locked, locked.model, "ur5-locked")  # its own geometry fits
    other = SimpleNamespace(visual_model=ur5.visual_model, collision_model=None)
    with pytest.raises(ViewerError, match="upper_arm_link"):
        geo.drawable_visuals(other, locked.model, "ur5-locked")


def test_payload_sphere_has_the_volume_of_its_mass_in_steel(scara):
    r = 0.05  # m: a steel ball of this radius weighs 4/3 pi r^3 rho
    robot = scara.with_payload_mass(4.0 / 3.0 * math.pi * r**3 * geo.PAYLOAD_DENSITY)
    go = geo.payload_geometry(robot, robot.model)
    assert math.isclose(go.geometry.radius, r, rel_tol=1e-9)
    f = robot.model.frames[robot.model.getFrameId(robot.payload.frame)]
    assert go.parentJoint == f.parentJoint
    assert geo.payload_geometry(scara, scara.model) is None  # no payload, no sphere


def test_tinted_copy_overrides_every_material(panda):
    gm = geo.tinted(panda.visual_model, geo.GHOST_RGBA)
    assert gm.ngeoms == panda.visual_model.ngeoms
    assert all(g.overrideMaterial for g in gm.geometryObjects)
    np.testing.assert_allclose([g.meshColor for g in gm.geometryObjects], [geo.GHOST_RGBA] * gm.ngeoms)
    # the Panda's Collada files (which keep their own materials in Meshcat) become triangle meshes
    assert geo.mesh_files(gm) == [] and all(g.geometry.num_vertices > 0 for g in gm.geometryObjects)
    assert len(geo.mesh_files(panda.visual_model)) == gm.ngeoms  # the original is untouched


def test_arrow_points_along_the_force_with_its_length():
    force = np.array([0.0, 3.0, -4.0])
    T, parts = geo.arrow_parts(np.array([1.0, 2.0, 3.0]), force, 0.5, 0.01, geo.FORCE_COLOR)
    np.testing.assert_allclose(T[:3, 3], [1.0, 2.0, 3.0])
    np.testing.assert_allclose(T[:3, 1], force / 5.0, atol=1e-12)  # the local y axis (three.js cylinders)
    tips = {name: T_part[1, 3] for name, _, T_part in parts}
    head = min(0.3 * 0.5, 6 * 0.01)
    assert math.isclose(tips["head"] + head / 2, 0.5) and math.isclose(2 * tips["shaft"], 0.5 - head)


def test_ground_grid_spans_the_robot(ur5):
    size, height = geo.neutral_extent(ur5.model)
    data = ur5.model.createData()
    pin.forwardKinematics(ur5.model, data, pin.neutral(ur5.model))
    pin.updateFramePlacements(ur5.model, data)
    pts = np.array([m.translation for m in list(data.oMi) + list(data.oMf)])
    assert (
        math.isclose(size, float(np.linalg.norm(pts, axis=1).max())) and size > 0.5
    )  # the UR5 reaches ~0.9 m
    assert math.isclose(height, float(pts[:, 2].max()))
    grid = np.asarray(geo.ground_grid(size).geometry.position)
    assert grid.shape[0] == 3 and np.all(grid[2] == 0.0)
    assert math.isclose(float(np.abs(grid[:2]).max()), 2.5 * size, rel_tol=1e-6)
