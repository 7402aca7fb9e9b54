"""The Meshcat viewer, checked in a real (headless) browser.

The browser check renders the scene in headless Chromium (Debian's ``chromium``; WebGL runs on
SwiftShader with ``--disable-gpu``) and asserts on pixels: the robot's region differs between two
poses and from an empty scene. It also checks that the viewer's server listens on 127.0.0.1 only
and that no Meshcat server process is left after ``close``.
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import tempfile
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from arc_pin.errors import FrameError, NonFiniteError, ShapeError, TimingError, ViewerError
from arc_pin.viz import CHROMIUM_FLAGS, Viewer, find_chromium, serve_results

CHROMIUM = find_chromium()
# Skipped on a developer machine without chromium; under CI (CI=true, where .ci/run installs it) the
# browser check must run, so a missing browser fails there instead of passing silently.
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"), reason="no chromium executable (apt-get install chromium)"
)


def _robot():
    """The bundled SCARA (primitive shapes: fast to draw), else example-robot-data's UR5."""
    try:
        from arc_pin.robot import load_robot

        return load_robot("ucb_nsk_scara", payload_mass=2.0)
    except ImportError:  # robot.py not there yet: a stand-in with the same attributes
        import example_robot_data as erd

        r = erd.load("ur5")
        return SimpleNamespace(
            name="ur5",
            model=r.model,
            visual_model=r.visual_model,
            collision_model=r.collision_model,
            urdf_path=None,
            package_dirs=[],
            tip_frame="tool0",
            payload=None,
        )


@pytest.fixture(scope="module")
def robot():
    return _robot()


def _meshcat_servers_of_this_process() -> list[int]:
    """PIDs of live `python -m arc_pin.viz --serve --parent-pid <us>` processes (from /proc)."""
    me = str(os.getpid())
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            argv = (d / "cmdline").read_bytes().split(b"\0")
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        args = [a.decode(errors="replace") for a in argv]
        if "arc_pin.viz" in args and "--serve" in args and state != "Z":
            if "--parent-pid" in args and args[args.index("--parent-pid") + 1] == me:
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    """True if ``pid`` runs (a zombie waiting for its reaper does not count)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _listening_addresses(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process ``pid`` listens on (from /proc/net/tcp{,6})."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found = []
    for table, v6 in (("/proc/net/tcp", False), ("/proc/net/tcp6", True)):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            if f[3] != "0A" or f[9] not in inodes:  # 0A = LISTEN
                continue
            addr_hex, port_hex = f[1].split(":")
            if v6:
                addr = socket.inet_ntop(socket.AF_INET6, bytes.fromhex(addr_hex))
            else:
                addr = socket.inet_ntoa(bytes.fromhex(addr_hex)[::-1])
            found.append((addr, int(port_hex, 16)))
    return found


def _changed(a: np.ndarray, b: np.ndarray, tol: int = 24) -> np.ndarray:
    """Mask of pixels whose RGB differs by more than ``tol`` (of 255) in some channel."""
    assert a.shape == b.shape, (a.shape, b.shape)
    return np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=-1) > tol


def _two_poses(model):
    q_a = np.zeros(model.nq)
    q_b = np.zeros(model.nq)
    q_b[0] = 1.6  # first joint turned by ~90°: the arm points elsewhere
    if model.nq > 1:
        q_b[1] = -1.8
    return q_a, q_b


@needs_chromium
def test_browser_draws_the_robot_in_two_poses_and_server_is_loopback_only(robot, tmp_path):
    q_a, q_b = _two_poses(robot.model)
    with Viewer(robot) as v:
        assert v.url.startswith("http://127.0.0.1:")
        pid = v.server_pid
        listening = _listening_addresses(pid)
        assert len(listening) >= 2, listening  # HTTP/websocket + ZeroMQ
        assert all(addr in ("127.0.0.1", "::1") for addr, _ in listening), listening
        assert int(v.url.split(":")[2].split("/")[0]) in {p for _, p in listening}

        with v.browser(width=640, height=620):
            v.display(q_a)
            img_a = v.screenshot(tmp_path / "a.png")
            v.display(q_b)
            img_b = v.screenshot(tmp_path / "b.png")
            v._vis["arc_pin/robot"].set_property("visible", False)  # the same scene without the robot
            empty = v.screenshot(tmp_path / "empty.png")

    n = img_a.shape[0] * img_a.shape[1]
    robot_a, robot_b = _changed(img_a, empty), _changed(img_b, empty)
    # the robot covers a real part of the picture in both poses (not a blank page)
    assert robot_a.sum() > 0.003 * n and robot_b.sum() > 0.003 * n, (robot_a.sum(), robot_b.sum(), n)
    # ... and a different part: within the union of both silhouettes, many pixels changed
    region = robot_a | robot_b
    assert _changed(img_a, img_b)[region].mean() > 0.3
    overlap = (robot_a & robot_b).sum() / region.sum()
    assert overlap < 0.8, overlap
    # the canvas is not uniform (background gradient + scene)
    assert empty[..., :3].std() > 1.0
    assert (tmp_path / "a.png").stat().st_size > 0

    # no Meshcat server left, by handle and by /proc
    assert not _alive(pid)
    assert _meshcat_servers_of_this_process() == []


@needs_chromium
def test_static_page_screenshot_with_chromium_cli(robot, tmp_path):
    """The self-contained HTML export renders the robot with `chromium --screenshot` too."""
    q_a, _ = _two_poses(robot.model)
    with Viewer(robot, ghost=False) as v:
        v.display(q_a)
        v.save_html(tmp_path / "robot.html")
        v._vis["arc_pin/robot"].set_property("visible", False)
        v.save_html(tmp_path / "empty.html")

    def shot(page: Path) -> np.ndarray:
        from PIL import Image

        out = page.with_suffix(".png")
        with tempfile.TemporaryDirectory() as profile:
            subprocess.run(
                [
                    CHROMIUM,
                    *CHROMIUM_FLAGS,
                    f"--user-data-dir={profile}",
                    f"--screenshot={out}",
                    "--window-size=640,480",
                    "--virtual-time-budget=4000",
                    page.as_uri(),
                ],
                check=True,
                capture_output=True,
                timeout=120,
            )
        return np.asarray(Image.open(out).convert("RGB"))

    img, empty = shot(tmp_path / "robot.html"), shot(tmp_path / "empty.html")
    assert _changed(img, empty).sum() > 0.003 * img.shape[0] * img.shape[1]


@needs_chromium
def test_missing_mesh_warns_and_robot_is_still_drawn(tmp_path):
    import pinocchio as pin

    urdf = tmp_path / "broken.urdf"
    urdf.write_text("""<?xml version="1.0"?>
<robot name="broken">
  <link name="base"/>
  <link name="l1">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://nopkg/meshes/missing_link1.stl"/></geometry></visual>
  </link>
  <link name="l2">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
</robot>""")
    model = pin.buildModelFromUrdf(str(urdf))
    broken = SimpleNamespace(
        name="broken",
        model=model,
        visual_model=None,
        collision_model=None,
        urdf_path=urdf,
        package_dirs=[str(tmp_path)],
        tip_frame="l2",
        payload=None,
    )
    with pytest.warns(UserWarning, match="missing_link1.stl"):
        v = Viewer(broken, ghost=False)
    try:
        names = [g.name for g in v.visual_model.geometryObjects]
        assert any(n.startswith("l2") for n in names)  # the readable box is kept
        assert any(n.startswith("stick_j1") for n in names)  # the missing link as simple shapes
        with v.browser(width=480, height=480):
            v.display(np.array([0.5, 0.5]))
            img = v.screenshot()
            v._vis["arc_pin/robot"].set_property("visible", False)
            empty = v.screenshot()
    finally:
        v.close()
    assert _changed(img, empty).sum() > 0.002 * img.shape[0] * img.shape[1]


_STL = """solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0.3 0 0
vertex 0 0.06 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 0.3 0 0
vertex 0 0 0.06
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0.06 0
vertex 0 0 0.06
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 0.3 0 0
vertex 0 0.06 0
vertex 0 0 0.06
endloop
endfacet
endsolid t
"""


@needs_chromium
def test_user_urdf_with_package_meshes_in_a_ros_layout_is_drawn(tmp_path):
    """<ws>/mypkg/urdf/arm.urdf referencing package://mypkg/meshes/link.stl (a user's own arm)."""
    from arc_pin.robot import load_robot

    (tmp_path / "mypkg" / "urdf").mkdir(parents=True)
    (tmp_path / "mypkg" / "meshes").mkdir()
    (tmp_path / "mypkg" / "meshes" / "link.stl").write_text(_STL)
    inertial = (
        '<inertial><origin xyz="0.15 0 0"/><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
    )
    urdf = tmp_path / "mypkg" / "urdf" / "arm.urdf"
    urdf.write_text(f"""<?xml version="1.0"?>
<robot name="myarm">
  <link name="base"/>
  <link name="l1">{inertial}
    <visual><geometry><mesh filename="package://mypkg/meshes/link.stl"/></geometry></visual></link>
  <link name="l2">{inertial}
    <visual><geometry><mesh filename="package://mypkg/meshes/link.stl"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
</robot>""")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the loader may not resolve package:// itself
        robot = load_robot(urdf)
        viewer = Viewer(robot, ghost=False)
    with viewer as v:
        meshes = [Path(g.meshPath).resolve() for g in v.visual_model.geometryObjects]
        assert meshes == [(tmp_path / "mypkg" / "meshes" / "link.stl").resolve()] * 2
        with v.browser(width=480, height=480):
            v.display(np.array([0.3, -0.8]))
            img = v.screenshot()
            v._vis["arc_pin/robot"].set_property("visible", False)
            empty = v.screenshot()
    assert _changed(img, empty).sum() > 0.001 * img.shape[0] * img.shape[1]


def test_no_visual_geometry_at_all_falls_back_to_simple_shapes(robot):
    bare = SimpleNamespace(
        name="bare",
        model=robot.model,
        visual_model=None,
        collision_model=None,
        urdf_path=None,
        package_dirs=[],
        tip_frame=None,
        payload=None,
    )
    with pytest.warns(UserWarning, match="no visual geometry"), Viewer(bare, ghost=False) as v:
        assert v.visual_model.ngeoms >= robot.model.njoints - 1


def _fake_result(nq: int, n: int = 50, dt: float = 0.02, meta=None):
    t = np.arange(n) * dt
    q = 0.3 * np.sin(np.outer(t, np.arange(1, nq + 1)))
    return SimpleNamespace(t=t, q=q, qd=q + 0.05, meta=meta or {})


def test_play_at_real_time_base_and_overlays(robot):
    with Viewer(robot) as v:
        res = _fake_result(robot.model.nq)
        if getattr(robot, "payload", None) is not None:  # the estimate drives the payload's size
            v.play(res, payload_mass=np.linspace(0.0, robot.payload.mass, len(res.t)))
            with pytest.raises(ShapeError):
                v.play(res, payload_mass=np.ones(3))
        duration = v.play(res, speed=2.0)
        assert math.isclose(duration, (res.t[-1] - res.t[0]) / 2.0)
        np.testing.assert_allclose(v.q, res.q[-1])
        ee = v.ee_positions(res.q)
        assert ee.shape == (len(res.t), 3) and np.all(np.isfinite(ee))
        name = v.add_force_arrow(robot.tip_frame, [0.0, 0.0, -20.0])
        v.display(res.q[0])  # arrows follow their frame
        v.remove_force_arrow(name)
        v.display_ghost(res.qd[0])
        v.display_ghost(None)
        cell = v.jupyter_cell()
        assert v.url in cell.data and "<iframe" in v._repr_html_()


def test_bad_input_is_a_named_error(robot):
    with Viewer(robot, ghost=False) as v:
        other = _fake_result(robot.model.nq + 5, meta={"robot": "panda"})
        with pytest.raises(ShapeError, match=f"nq = {robot.model.nq}"):
            v.play(other)
        bad = _fake_result(robot.model.nq)
        bad.q[3, 0] = np.nan
        with pytest.raises(NonFiniteError):
            v.play(bad)
        backwards = _fake_result(robot.model.nq)
        backwards.t = backwards.t[::-1].copy()
        with pytest.raises(TimingError):
            v.play(backwards)
        with pytest.raises(ShapeError):
            v.display(np.zeros(robot.model.nq + 1))
        with pytest.raises(NonFiniteError):
            v.display(np.full(robot.model.nq, np.inf))
        with pytest.raises(FrameError):
            v.add_force_arrow("no_such_frame", [1.0, 0.0, 0.0])
        with pytest.raises(ShapeError):
            v.add_force_arrow(robot.tip_frame, [1.0, 0.0])
        with pytest.raises(ViewerError):
            v.play(_fake_result(robot.model.nq), speed=0.0)
        with pytest.raises(ViewerError, match="ghost=False"):
            v.display_ghost(np.zeros(robot.model.nq))


def test_use_after_close_is_a_viewer_error(robot):
    v = Viewer(robot, ghost=False)
    pid = v.server_pid
    v.close()
    v.close()  # idempotent
    assert v.closed
    for call in (
        lambda: v.display(np.zeros(robot.model.nq)),
        lambda: v.url,
        lambda: v.play(_fake_result(robot.model.nq)),
        lambda: v.static_html(),
        lambda: v.add_force_arrow(robot.tip_frame, [0, 0, 1.0]),
    ):
        with pytest.raises(ViewerError, match="closed"):
            call()
    assert "closed" in v._repr_html_()
    assert not _alive(pid)


def test_port_taken_is_a_viewer_error_and_default_picks_a_free_port(robot):
    blocker = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen(1)
        taken = blocker.getsockname()[1]
        with pytest.raises(ViewerError, match=str(taken)):
            Viewer(robot, port=taken, ghost=False)
        # without a port, a free one is chosen (never the taken one)
        with Viewer(robot, ghost=False) as v:
            assert f":{taken}/" not in v.url
    finally:
        blocker.close()
    assert _meshcat_servers_of_this_process() == []


def test_unreachable_zmq_url_is_a_viewer_error(robot):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    with pytest.raises(ViewerError, match="no Meshcat server"):
        Viewer(robot, zmq_url=f"tcp://127.0.0.1:{port}")


def test_serve_results_plays_and_leaves_no_server(robot, capsys):
    res = _fake_result(robot.model.nq, n=10, dt=0.01, meta={"robot": getattr(robot, "name", "x")})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        serve_results({"a": res, "skip": object()}, robot=robot, speed=10.0, max_cycles=1, pause_s=0.0)
    out = capsys.readouterr().out
    assert "http://127.0.0.1:" in out and "playing a" in out
    assert _meshcat_servers_of_this_process() == []
    with pytest.raises(ViewerError, match="no playable"):
        serve_results({"x": object()}, robot=robot)


def test_server_exits_when_its_owner_dies_without_close():
    """The meshcat-python trap: a killed kernel leaves its server running. Ours watches its parent."""
    import signal
    import sys
    import time

    code = (
        "import sys; import example_robot_data as erd; from arc_pin.viz import Viewer; "
        "r = erd.load('double_pendulum'); v = Viewer(r, ghost=False); "
        "print(v.server_pid, flush=True); sys.stdin.read()"
    )
    owner = subprocess.Popen(
        [sys.executable, "-c", code],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        server = int(owner.stdout.readline())
        assert Path(f"/proc/{server}").exists()
        owner.send_signal(signal.SIGKILL)  # no close(), no atexit
        owner.wait()
        deadline = time.monotonic() + 30.0  # the server polls its parent every 0.5 s
        while _alive(server) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(server), f"orphan Meshcat server {server} still running"
    finally:
        if owner.poll() is None:
            owner.kill()
            owner.wait()


def test_robot_of_a_result_comes_from_its_meta():
    from arc_pin.viz import _robot_of

    assert _robot_of(SimpleNamespace(meta={"robot": "ucb_nsk_scara"})).model.nq == 2
    with pytest.raises(ViewerError, match="cannot tell which robot"):
        _robot_of(SimpleNamespace(meta={}))
    with pytest.raises(ViewerError, match="no_such_robot_xyz"):
        _robot_of(SimpleNamespace(meta={"robot": "no_such_robot_xyz"}))


def test_failed_constructor_leaves_no_server(robot):
    class Broken:
        name, model = "broken", robot.model
        collision_model = urdf_path = payload = None
        package_dirs = []

        @property
        def visual_model(self):
            raise RuntimeError("geometry exploded")

    with pytest.raises(RuntimeError, match="exploded"):
        Viewer(Broken())
    assert _meshcat_servers_of_this_process() == []


def test_frames_show_the_sample_at_the_real_time_base():
    from arc_pin.viz import frame_samples

    t = np.arange(50) * 0.02  # 0 .. 0.98 s
    idx, fps, duration = frame_samples(t, 2.0, 30.0, 6000)
    assert fps == 30.0 and duration == pytest.approx(0.49)
    # frame i at wall time i/30 s shows simulated time 2 i/30 s: the nearest sample is round(i/15 / 0.02)
    np.testing.assert_array_equal(idx, np.rint(np.arange(15) * (2.0 / 30.0) / 0.02).astype(int))
    # too many frames: the frame rate drops so that the run still lasts duration seconds
    idx, fps, duration = frame_samples(t, 0.01, 30.0, 100)
    assert len(idx) == 100 and fps == pytest.approx(99 / 98.0) and idx[0] == 0 and idx[-1] == 49
