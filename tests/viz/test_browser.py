"""The viewer checked in a real (headless) browser: Debian's chromium, WebGL on SwiftShader.

Each check renders the scene and asserts on pixels: the robot's region differs between two poses
and from an empty scene; an example-robot-data arm loaded by its URDF path is drawn from its meshes,
which look different from the simple-shape fall-back of the same arm in the same pose.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from arc_pin.robots import load_robot
from arc_pin.viz import Viewer, screenshot_page
from arc_pin.viz.geometry import mesh_files


def erd_urdf(name: str) -> Path:
    """The .urdf file of an example-robot-data robot in its share folder (found by the package)."""
    import example_robot_data as erd
    from example_robot_data.robots_loader import getModelPath

    cls = erd.ROBOTS[name]
    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    return Path(os.path.normpath(os.path.join(getModelPath(sub), sub)))


def _two_poses(model):
    q_a, q_b = np.zeros(model.nq), np.zeros(model.nq)
    q_b[0] = 1.6  # first joint turned by ~90°: the arm points elsewhere
    if model.nq > 1:
        q_b[1] = -1.8
    return q_a, q_b


def _with_and_without_robot(v, q, **shot):
    """Screenshots of the scene with the robot at q, then of the same scene without the robot."""
    v.display(q)
    img = v.screenshot(shot.get("path"))
    v.set_visible("robot", False)
    empty = v.screenshot()
    v.set_visible("robot", True)
    return img, empty


def test_browser_draws_the_robot_in_two_poses(robot, chromium, probe, tmp_path):
    q_a, q_b = _two_poses(robot.model)
    with Viewer(robot) as v:
        pid = v.server_pid
        assert all(addr in ("127.0.0.1", "::1") for addr, _ in probe.listening(pid))
        with v.browser(width=640, height=620, chromium=chromium):
            img_a, empty = _with_and_without_robot(v, q_a, path=tmp_path / "a.png")
            img_b, _ = _with_and_without_robot(v, q_b)
    n = img_a.shape[0] * img_a.shape[1]
    robot_a, robot_b = probe.changed(img_a, empty), probe.changed(img_b, empty)
    # the robot covers a real part of the picture in both poses (not a blank page)
    assert robot_a.sum() > 0.003 * n and robot_b.sum() > 0.003 * n, (robot_a.sum(), robot_b.sum(), n)
    # ... and a different part: within the union of both silhouettes, many pixels changed
    region = robot_a | robot_b
    assert probe.changed(img_a, img_b)[region].mean() > 0.3
    assert (robot_a & robot_b).sum() / region.sum() < 0.8
    assert empty[..., :3].std() > 1.0  # the canvas is not uniform (background gradient + grid)
    assert (tmp_path / "a.png").stat().st_size > 0
    assert not probe.alive(pid) and probe.servers() == []


def test_erd_arm_loaded_by_path_is_drawn_from_its_meshes(chromium, probe, tmp_path):
    """The UR5's own .urdf file: its package:// Collada meshes resolve and are what the browser shows."""
    path = erd_urdf("ur5")
    ur5 = load_robot(path)
    q = np.array([0.4, -1.0, 1.3, -0.6, 1.2, 0.0])
    bare = SimpleNamespace(
        name="ur5-shapes", model=ur5.model, visual_model=None, collision_model=None, tip_frame=ur5.tip_frame
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # every mesh found: no substitution warning
        meshed = Viewer(ur5)
    with meshed as v:
        files = mesh_files(v.visual_model)
        assert len(files) == v.visual_model.ngeoms == 7 and {f.suffix for f in files} == {".dae"}
        assert all(path.parents[1] in f.parents for f in files)  # ur_description/meshes/ur5/visual/*.dae
        with v.browser(width=640, height=620, chromium=chromium):
            img, empty = _with_and_without_robot(v, q, path=tmp_path / "ur5_meshes.png")
            v.set_visible("robot", False)
            v.display_ghost(q)  # the translucent copy, alone
            ghost = v.screenshot(tmp_path / "ur5_ghost.png")
    with pytest.warns(UserWarning, match="no visual geometry"), Viewer(bare, ghost=False) as v:
        with v.browser(width=640, height=620, chromium=chromium):
            sticks, empty2 = _with_and_without_robot(v, q, path=tmp_path / "ur5_shapes.png")
    n = img.shape[0] * img.shape[1]
    mesh_px, stick_px = probe.changed(img, empty), probe.changed(sticks, empty2)
    assert mesh_px.sum() > 0.005 * n and stick_px.sum() > 0.005 * n, (mesh_px.sum(), stick_px.sum())
    # the same arm in the same pose: the meshes cover a visibly different region than the shapes
    region = mesh_px | stick_px
    assert (mesh_px ^ stick_px)[region].mean() > 0.25, (mesh_px ^ stick_px)[region].mean()
    assert probe.changed(img, sticks)[region].mean() > 0.3
    # the ghost covers the arm's place in other colours than the opaque meshes (not the Collada materials)
    ghost_px = probe.changed(ghost, empty)
    assert ghost_px.sum() > 0.5 * mesh_px.sum() and probe.changed(ghost, img)[mesh_px].mean() > 0.5
    assert probe.servers() == []


def test_static_page_screenshot_with_chromium_cli(robot, chromium, tmp_path):
    """The self-contained HTML export renders the robot with `chromium --screenshot` too."""
    from PIL import Image

    q_a, _ = _two_poses(robot.model)
    with Viewer(robot, ghost=False) as v:
        v.display(q_a)
        v.save_html(tmp_path / "robot.html")
        v.set_visible("robot", False)
        v.save_html(tmp_path / "empty.html")
    shots = [
        np.asarray(
            Image.open(screenshot_page(tmp_path / f"{k}.html", tmp_path / f"{k}.png", chromium=chromium))
        )
        for k in ("robot", "empty")
    ]
    img, empty = (s[..., :3] for s in shots)
    assert (np.abs(img.astype(int) - empty.astype(int)).max(axis=-1) > 24).mean() > 0.003


def test_missing_mesh_warns_and_robot_is_still_drawn(chromium, probe, tmp_path):
    urdf = tmp_path / "broken.urdf"
    inertial = (
        '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
        "</inertial>"
    )
    urdf.write_text(f"""<?xml version="1.0"?>
<robot name="broken">
  <link name="base"/>
  <link name="l1">{inertial}
    <visual><geometry><mesh filename="package://nopkg/meshes/missing_link1.stl"/></geometry></visual></link>
  <link name="l2">{inertial}
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
</robot>""")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        v = Viewer(load_robot(urdf), ghost=False)
    text = "\n".join(str(w.message) for w in caught)
    assert "missing_link1.stl" in text and "drawing the links of joints ['j1']" in text, text
    with v:
        names = [g.name for g in v.visual_model.geometryObjects]
        assert any(n.startswith("l2") for n in names)  # the readable box is kept
        assert any(n.startswith("stick_j1") for n in names)  # the link without its mesh: simple shapes
        assert not any(n.startswith("stick_j2") for n in names)
        with v.browser(width=480, height=480, chromium=chromium):
            img, empty = _with_and_without_robot(v, np.array([0.5, 0.5]))
    assert probe.changed(img, empty).sum() > 0.002 * img.shape[0] * img.shape[1]


_STL = "".join(
    f"facet normal {n}\nouter loop\n" + "".join(f"vertex {v}\n" for v in tri) + "endloop\nendfacet\n"
    for n, tri in [
        ("0 0 -1", ("0 0 0", "0.3 0 0", "0 0.06 0")),
        ("0 -1 0", ("0 0 0", "0.3 0 0", "0 0 0.06")),
        ("-1 0 0", ("0 0 0", "0 0.06 0", "0 0 0.06")),
        ("1 1 1", ("0.3 0 0", "0 0.06 0", "0 0 0.06")),
    ]
)


def test_user_urdf_with_package_meshes_in_a_ros_layout_is_drawn(chromium, probe, tmp_path):
    """<ws>/mypkg/urdf/arm.urdf referencing package://mypkg/meshes/link.stl (a user's own arm)."""
    (tmp_path / "mypkg" / "urdf").mkdir(parents=True)
    (tmp_path / "mypkg" / "meshes").mkdir()
    (tmp_path / "mypkg" / "meshes" / "link.stl").write_text(f"solid t\n{_STL}endsolid t\n")
    inertial = (
        '<inertial><origin xyz="0.15 0 0"/><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
    )
    mesh = '<visual><geometry><mesh filename="package://mypkg/meshes/link.stl"/></geometry></visual>'
    urdf = tmp_path / "mypkg" / "urdf" / "arm.urdf"
    urdf.write_text(f"""<?xml version="1.0"?>
<robot name="myarm">
  <link name="base"/>
  <link name="l1">{inertial}{mesh}</link>
  <link name="l2">{inertial}{mesh}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
</robot>""")
    with Viewer(load_robot(urdf), ghost=False) as v:
        assert mesh_files(v.visual_model) == [(tmp_path / "mypkg" / "meshes" / "link.stl").resolve()] * 2
        with v.browser(width=480, height=480, chromium=chromium):
            img, empty = _with_and_without_robot(v, np.array([0.3, -0.8]))
    assert probe.changed(img, empty).sum() > 0.001 * img.shape[0] * img.shape[1]
