"""Meshcat browser viewer: robots, simulation playback and overlays, served on 127.0.0.1 only.

:class:`Viewer` draws a robot's visual meshes with Pinocchio's ``MeshcatVisualizer`` in a Meshcat
scene served by a server process that the viewer owns: the server binds the loopback interface
only (meshcat-python's own server listens on every interface for HTTP), it watches its parent and
exits with it, and :meth:`Viewer.close` ends it (no Meshcat server is left after a test or a
notebook). A simulation :class:`~arc_pin.simulation.result.Result` is played at its real time base
as a Meshcat animation (the browser runs it; Python does not block), with the desired trajectory as
a translucent ghost robot, the desired and actual end-effector paths, the payload body and force
arrows as overlays.

Missing meshes are never a silent empty scene: the file is named in a warning and the link is drawn
from its collision geometry or from simple shapes (spheres at the joints, cylinders along the links).

Example:
    >>> from arc_pin.viz import Viewer                          # doctest: +SKIP
    >>> with Viewer("panda") as v:                              # doctest: +SKIP
    ...     print(v.url)
    ...     v.display(v.robot.neutral())
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
import weakref
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import NonFiniteError, ShapeError, ViewerError
from arc_pin.io import atomic_path

__all__ = ["Viewer", "serve_results", "find_chromium", "HOST"]

#: The only interface the viewer's servers bind (HTTP/websocket and ZeroMQ).
HOST = "127.0.0.1"
#: Seconds to wait for an answer of the Meshcat server before raising ViewerError.
ZMQ_TIMEOUT_S = 30.0
#: Seconds to wait for the server process to report its URLs.
SERVER_START_TIMEOUT_S = 60.0
#: Colors (RGBA in [0, 1]) of the overlays.
GHOST_RGBA = (0.25, 0.55, 1.0, 0.35)
PAYLOAD_RGBA = (0.95, 0.55, 0.1, 1.0)
STICK_RGBA = (0.55, 0.6, 0.68, 1.0)
ACTUAL_PATH_COLOR = 0xE03C1E
DESIRED_PATH_COLOR = 0x1E6EE0
FORCE_COLOR = 0xD4141E
#: Density [kg/m³] used to size the sphere that shows a payload of known mass (steel).
PAYLOAD_DENSITY = 7800.0
_MESH_SUFFIXES = (".dae", ".obj", ".stl")
_ROOT = "arc_pin"


# ------------------------------------------------------------------------------------------------
# The server process (runs as ``python -m arc_pin.viz --serve ...``)
# ------------------------------------------------------------------------------------------------
def _serve_main(argv: list[str] | None = None) -> int:
    """Run a Meshcat ZMQ/websocket bridge bound to :data:`HOST`; exit when the parent process dies."""
    ap = argparse.ArgumentParser(prog="arc_pin.viz --serve")
    ap.add_argument("--serve", action="store_true")
    ap.add_argument("--port", type=int, default=None, help="HTTP port (default: first free from 7000)")
    ap.add_argument("--zmq-port", type=int, default=None, help="ZeroMQ port (default: first free from 6000)")
    ap.add_argument("--parent-pid", type=int, default=None)
    a = ap.parse_args(argv)

    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class _LoopbackBridge(ZMQWebSocketBridge):
        # meshcat-python's bridge calls ``app.listen(port)``, which binds every interface; bind
        # the loopback interface only.
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=HOST, **kw)
            return app

    zmq_url = None if a.zmq_port is None else f"tcp://{HOST}:{a.zmq_port}"
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(err):
            bridge = _LoopbackBridge(zmq_url=zmq_url, host=HOST, port=a.port)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises ViewerError
        print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}), flush=True)
        return 3
    print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
    # The parent reads one line only; from now on nothing may block on a full pipe.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)

    loop = tornado.ioloop.IOLoop.current()
    if a.parent_pid is not None:

        def _watch_parent():
            if os.getppid() != a.parent_pid:  # re-parented: the owner died without close()
                loop.stop()

        tornado.ioloop.PeriodicCallback(_watch_parent, 500).start()
    signal.signal(signal.SIGTERM, lambda *_: loop.add_callback_from_signal(loop.stop))
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


def _start_server(port: int | None) -> tuple[subprocess.Popen, str, str]:
    """Start the loopback Meshcat server; returns (process, zmq_url, web_url)."""
    cmd = [sys.executable, "-u", "-m", "arc_pin.viz", "--serve", "--parent-pid", str(os.getpid())]
    if port is not None:
        if not (isinstance(port, int | np.integer) and 0 < int(port) < 65536):
            raise ViewerError(f"port must be an integer in [1, 65535], got {port!r}")
        cmd += ["--port", str(int(port))]
    proc = subprocess.Popen(
        cmd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    import selectors

    with selectors.DefaultSelector() as sel:  # never block forever on a silent server
        sel.register(proc.stdout, selectors.EVENT_READ)
        ready = sel.select(timeout=SERVER_START_TIMEOUT_S)
    line = proc.stdout.readline().decode("utf-8", "replace").strip() if ready else ""
    proc.stdout.close()
    if not ready:
        _stop_process(proc)
        raise ViewerError(f"the Meshcat server did not start within {SERVER_START_TIMEOUT_S} s")
    try:
        info = json.loads(line)
    except json.JSONDecodeError:
        info = {"error": f"no answer from the Meshcat server (exit code {proc.poll()}, output {line!r})"}
    if "error" in info:
        _stop_process(proc)
        hint = f" (is port {port} already taken? pass port=None to pick a free one)" if port else ""
        raise ViewerError(f"could not start the Meshcat server on {HOST}: {info['error']}{hint}")
    return proc, info["zmq_url"], info["web_url"]


def _stop_process(proc: subprocess.Popen | None) -> None:
    """Terminate a process started here and reap it (SIGTERM, then SIGKILL after 5 s)."""
    if proc is None or proc.poll() is not None:
        if proc is not None:
            proc.wait()
        return
    with contextlib.suppress(ProcessLookupError):
        proc.terminate()
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
        proc.wait()


def _shutdown(proc, window) -> None:
    """Finalizer of a Viewer: close its ZeroMQ socket, end its server process."""
    if window is not None:
        with contextlib.suppress(Exception):
            window.zmq_socket.close(linger=0)
    _stop_process(proc)


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable (``$ARC_PIN_CHROMIUM`` first), or None."""
    env = os.environ.get("ARC_PIN_CHROMIUM")
    if env:
        return env if Path(env).is_file() else None
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        p = shutil.which(name)
        if p:
            return p
    return None


#: Flags of headless Chromium that work here (Debian chromium 156, no GPU): ``--disable-gpu``
#: leaves WebGL on the SwiftShader software rasterizer (an automatic fallback Chromium logs as
#: deprecated); ``--enable-unsafe-swiftshader`` opts in explicitly. ``--use-gl=swiftshader``
#: gives a blank page.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
    "--mute-audio",
)


# ------------------------------------------------------------------------------------------------
# Geometry: drawable visual model with fall-backs
# ------------------------------------------------------------------------------------------------
def _resolve_mesh(filename: str, urdf_dir: Path | None, package_dirs: list[str]) -> Path | None:
    """File of a URDF mesh reference (``package://``, ``file://``, absolute or relative), or None."""
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        pkg, _, rel = rest.partition("/")
        dirs = list(package_dirs) + [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(":") if d]
        if urdf_dir is not None:  # a ROS package layout: <ws>/<pkg>/urdf/robot.urdf
            dirs += [str(a) for a in [urdf_dir, *urdf_dir.parents][:4]]
        for d in dirs:
            for cand in (Path(d) / pkg / rel, Path(d) / rel if Path(d).name == pkg else None):
                if cand is not None and cand.is_file():
                    return cand
        return None
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    p = Path(filename)
    if not p.is_absolute() and urdf_dir is not None:
        p = urdf_dir / p
    return p if p.is_file() else None


def _floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    return np.array([float(x) for x in text.split()]) if text else np.array(default, dtype=float)


def _origin(el) -> Any:
    import pinocchio as pin

    o = el.find("origin") if el is not None else None
    xyz = _floats(o.get("xyz") if o is not None else None, (0.0, 0.0, 0.0))
    rpy = _floats(o.get("rpy") if o is not None else None, (0.0, 0.0, 0.0))
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _geometry_from_urdf(model, urdf_path: Path, package_dirs: list[str], kind: str = "visual"):
    """A GeometryModel of the ``<visual>`` (or ``<collision>``) elements of a URDF, file by file.

    Unlike Pinocchio's loader, which stops at the first unreadable mesh, an unresolved mesh here
    gives a warning naming it and that element is skipped (the caller draws simple shapes instead).

    Returns:
        (geometry model, set of link names whose geometry is missing).
    """
    import coal
    import pinocchio as pin

    root = ET.parse(str(urdf_path)).getroot()
    gm = pin.GeometryModel()
    missing: set[str] = set()
    for link in root.iter("link"):
        name = link.get("name")
        if not model.existFrame(name):
            continue
        fid = model.getFrameId(name)
        frame = model.frames[fid]
        for i, el in enumerate(link.findall(kind)):
            g = el.find("geometry")
            if g is None or len(g) == 0:
                continue
            shape = g[0]
            placement = frame.placement * _origin(el)
            mesh_path, scale = "", np.ones(3)
            if shape.tag == "mesh":
                ref = shape.get("filename", "")
                f = _resolve_mesh(ref, urdf_path.parent, package_dirs)
                if f is None or f.suffix.lower() not in _MESH_SUFFIXES:
                    why = "cannot be found" if f is None else f"has an unsupported format {f.suffix!r}"
                    warnings.warn(
                        f"arc_pin.viz: mesh {ref!r} of link {name!r} in {urdf_path} {why} "
                        f"(package_dirs={package_dirs}); drawing that link from its collision "
                        f"geometry or simple shapes",
                        stacklevel=3,
                    )
                    missing.add(name)
                    continue
                geom, mesh_path = coal.BVHModelOBBRSS(), str(f)
                scale = _floats(shape.get("scale"), (1.0, 1.0, 1.0))
            elif shape.tag == "box":
                geom = coal.Box(*_floats(shape.get("size"), (0.1, 0.1, 0.1)))
            elif shape.tag == "cylinder":
                geom = coal.Cylinder(float(shape.get("radius", 0.05)), float(shape.get("length", 0.1)))
            elif shape.tag == "sphere":
                geom = coal.Sphere(float(shape.get("radius", 0.05)))
            else:
                missing.add(name)
                continue
            go = pin.GeometryObject(f"{name}_{i}", frame.parentJoint, fid, placement, geom)
            go.meshPath, go.meshScale = mesh_path, scale
            mat = el.find("material/color")
            if mat is not None:
                go.meshColor = _floats(mat.get("rgba"), (0.8, 0.8, 0.8, 1.0))
            gm.addGeometryObject(go)
    return gm, missing


def _usable(go) -> bool:
    """True if the viewer can draw this geometry object (a primitive or an existing mesh file)."""
    p = go.meshPath
    if p and Path(p).suffix.lower() in _MESH_SUFFIXES:
        return Path(p).is_file()
    import coal

    return isinstance(go.geometry, coal.ShapeBase)


def _link_size(model) -> float:
    """A length scale of the robot [m]: the largest distance of a joint from the base at q = neutral."""
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    pts = [d.translation for d in data.oMi] + [f.translation for f in data.oMf]
    return max(0.2, float(max(np.linalg.norm(p) for p in pts)))


def _height(model) -> float:
    """Height [m] of the highest joint or frame above the base at q = neutral (at least 0)."""
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    return max(0.0, max(float(p.translation[2]) for p in list(data.oMi) + list(data.oMf)))


def _stick_figure(model, joints: set[int] | None = None, radius: float | None = None):
    r"""Simple shapes for ``joints`` (all when None): a sphere at each joint, a cylinder to each child.

    .. math::  \\text{cylinder axis } z \\parallel {}^{j}p_{c}, \\quad
               \\text{length} = \\|{}^{j}p_{c}\\|,\\ \\text{centre } {}^{j}p_{c}/2
    """
    import coal
    import pinocchio as pin

    r = radius if radius is not None else 0.035 * _link_size(model)
    gm = pin.GeometryModel()
    children: dict[int, list[np.ndarray]] = {j: [] for j in range(model.njoints)}
    for c in range(1, model.njoints):
        children[model.parents[c]].append(model.jointPlacements[c].translation.copy())
    for f in model.frames:  # frames at the end of a chain (tool, tip) extend the last link
        if f.parentJoint > 0 and not any(model.parents[c] == f.parentJoint for c in range(model.njoints)):
            if np.linalg.norm(f.placement.translation) > 1e-6:
                children[f.parentJoint].append(f.placement.translation.copy())
    for j in range(1, model.njoints):
        if joints is not None and j not in joints:
            continue
        jname = model.names[j]
        go = pin.GeometryObject(f"stick_{jname}_joint", j, pin.SE3.Identity(), coal.Sphere(1.4 * r))
        go.meshColor = np.array(STICK_RGBA)
        gm.addGeometryObject(go)
        seen: list[np.ndarray] = []
        for k, p in enumerate(children[j]):
            n = float(np.linalg.norm(p))
            if n < 1e-6 or any(np.linalg.norm(p - s) < 1e-6 for s in seen):
                continue
            seen.append(p)
            R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), p / n).toRotationMatrix()
            go = pin.GeometryObject(f"stick_{jname}_link{k}", j, pin.SE3(R, p / 2), coal.Cylinder(r, n))
            go.meshColor = np.array(STICK_RGBA)
            gm.addGeometryObject(go)
    return gm


def _drawable_visuals(robot, model, name: str):
    """The geometry the viewer draws: visual meshes, else collision geometry, else simple shapes.

    Every substitution is announced by a warning naming the missing file or model.
    """
    import pinocchio as pin

    vm = getattr(robot, "visual_model", None)
    cm = getattr(robot, "collision_model", None)
    urdf = getattr(robot, "urdf_path", None)
    pkgs = [str(p) for p in (getattr(robot, "package_dirs", None) or [])]
    missing_links: set[str] = set()
    if (vm is None or vm.ngeoms == 0) and urdf is not None and Path(urdf).is_file():
        vm, missing_links = _geometry_from_urdf(model, Path(urdf), pkgs, "visual")
        if cm is None or cm.ngeoms == 0:
            cm, _ = _geometry_from_urdf(model, Path(urdf), pkgs, "collision")
    out = pin.GeometryModel()
    missing_joints: set[int] = {model.frames[model.getFrameId(n)].parentJoint for n in missing_links}
    for go in vm.geometryObjects if vm is not None else []:
        if _usable(go):
            out.addGeometryObject(go.copy())
        else:
            warnings.warn(
                f"arc_pin.viz: mesh file {go.meshPath!r} of {go.name!r} ({name}) cannot be read; "
                f"drawing that link from its collision geometry or simple shapes",
                stacklevel=3,
            )
            missing_joints.add(go.parentJoint)
    if out.ngeoms == 0 and not missing_joints:
        warnings.warn(
            f"arc_pin.viz: robot {name!r} has no visual geometry; drawing its collision "
            f"geometry (or simple shapes)",
            stacklevel=3,
        )
        missing_joints = set(range(1, model.njoints))
    if missing_joints:
        covered: set[int] = set()
        for go in cm.geometryObjects if cm is not None else []:
            if go.parentJoint in missing_joints and _usable(go):
                c = go.copy()
                c.name = "collision_" + c.name
                out.addGeometryObject(c)
                covered.add(go.parentJoint)
        rest = missing_joints - covered
        if rest:
            for go in _stick_figure(model, rest).geometryObjects:
                out.addGeometryObject(go)
    return out


def _payload_geometry(robot, model):
    """A sphere at the payload's centre of mass, sized by its mass at :data:`PAYLOAD_DENSITY`."""
    import coal
    import pinocchio as pin

    pl = getattr(robot, "payload", None)
    if pl is None or not model.existFrame(pl.frame):
        return None
    f = model.frames[model.getFrameId(pl.frame)]
    r = float(np.clip((3.0 * max(pl.mass, 1e-6) / (4.0 * math.pi * PAYLOAD_DENSITY)) ** (1 / 3), 0.015, 0.15))
    go = pin.GeometryObject(
        "payload", f.parentJoint, f.placement * pin.SE3(np.eye(3), np.asarray(pl.com)), coal.Sphere(r)
    )
    go.meshColor = np.array(PAYLOAD_RGBA)
    return go


# ------------------------------------------------------------------------------------------------
# The viewer
# ------------------------------------------------------------------------------------------------
def _as_robot(robot):
    if isinstance(robot, str | os.PathLike):
        from arc_pin.robot import load_robot

        return load_robot(robot)
    if not hasattr(robot, "model"):
        raise ViewerError(f"Viewer expects a Robot (or a robot spec string/path), got {type(robot).__name__}")
    return robot


def frame_samples(
    t: np.ndarray, speed: float, fps: float, max_frames: int
) -> tuple[np.ndarray, float, float]:
    r"""Which sample each animation frame shows, so that a result plays at its real time base.

    Frame i shows the sample nearest to :math:`t_0 + i\,\text{speed}/\text{fps}`; the frame rate is
    lowered when more than ``max_frames`` frames would be needed.

    Returns:
        ``(indices into t, fps used [1/s], duration of one run [s] of wall-clock time)``.
    """
    duration = float(t[-1] - t[0]) / speed
    n_frames = int(math.floor(duration * fps)) + 1
    if n_frames > max_frames:
        fps = (max_frames - 1) / max(duration, 1e-9)
        n_frames = max_frames
    t_show = t[0] + np.arange(n_frames) * speed / fps
    idx = np.clip(np.searchsorted(t, t_show), 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    return np.where(np.abs(t[prev] - t_show) < np.abs(t[idx] - t_show), prev, idx), fps, duration


class Viewer:
    """A Meshcat scene with one robot, served on ``http://127.0.0.1:<port>/static/``.

    The viewer owns its server process unless ``zmq_url`` names a running Meshcat server. It is a
    context manager; :meth:`close` ends the server (also at interpreter exit and when the viewer is
    garbage-collected, and the server exits by itself if this process dies).

    Args:
        robot: a :class:`~arc_pin.robot.Robot` (or any object with ``model``, ``visual_model``,
            ``collision_model``, e.g. an example-robot-data ``RobotWrapper``), or a spec passed to
            :func:`~arc_pin.robot.load_robot` (``"ucb_nsk_scara"``, ``"panda"``, a URDF path).
        open: open the page in the system's web browser.
        zmq_url: connect to this running Meshcat server (``meshcat-server``) instead of starting one.
        port: HTTP port of the started server; None picks the first free port from 7000. A taken
            port raises :class:`~arc_pin.errors.ViewerError`.
        ghost: allow a translucent copy of the robot (loaded on first use), used by :meth:`play` to
            show the desired trajectory.

    Raises:
        ViewerError: the server cannot be started or does not answer.
    """

    def __init__(
        self,
        robot,
        *,
        open: bool = False,
        zmq_url: str | None = None,
        port: int | None = None,
        ghost: bool = True,
    ):
        with warnings.catch_warnings():  # meshcat 0.3 imports the deprecated zmq.eventloop.ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            try:
                import meshcat
                import meshcat.visualizer
            except ModuleNotFoundError as e:
                raise ViewerError(
                    "the browser viewer needs the 'meshcat' package; expected it installed "
                    "with: pip install 'arc_pin[viz]'"
                ) from e
        import pinocchio as pin
        import zmq
        from pinocchio.visualize import MeshcatVisualizer

        self.robot = _as_robot(robot)
        self.model = self.robot.model
        self.name = str(getattr(self.robot, "name", None) or self.model.name or "robot")
        self._proc = None
        self._window = None
        self._browser = None
        self._closed = False
        if zmq_url is None:
            self._proc, zmq_url, web_url = _start_server(port)
        else:
            web_url = self._probe(zmq_url)
        try:
            window = meshcat.visualizer.ViewerWindow.__new__(meshcat.visualizer.ViewerWindow)
            window.server_proc, window.zmq_url, window.web_url = None, zmq_url, web_url
            window.connect_zmq()
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(ZMQ_TIMEOUT_S * 1000))
            self._window = window
            self._finalizer = weakref.finalize(self, _shutdown, self._proc, window)
            self._vis = meshcat.Visualizer(window=window)
            self._zmq_url = zmq_url

            visuals = _drawable_visuals(self.robot, self.model, self.name)
            payload = _payload_geometry(self.robot, self.model)
            if payload is not None:
                visuals.addGeometryObject(payload)
            self.visual_model = visuals
            self._tip = self._tip_frame()
            self._size = _link_size(self.model)
            self._center_z = max(0.5 * _height(self.model), 0.2 * self._size)
            with self._talk():
                self._vis[_ROOT].delete()
                self._viz = MeshcatVisualizer(self.model, visuals, visuals)
                self._viz.initViewer(viewer=self._vis)
                self._viz.loadViewerModel(rootNodeName=f"{_ROOT}/robot")
                self._draw_ground()
                self._ghost = None
                self._want_ghost = bool(ghost)
                self._arrows: dict[str, tuple[int, np.ndarray, float, int]] = {}
                self.q = pin.neutral(self.model)
                self._viz.display(self.q)
                self.frame_camera()
            if open:
                self._vis.open()
        except BaseException:  # never leave a server behind a failed constructor
            self._closed = True
            _shutdown(self._proc, self._window)
            raise

    # -- plumbing --------------------------------------------------------------------------------
    @staticmethod
    def _probe(zmq_url: str) -> str:
        """Ask a running server for its web URL, with a timeout (meshcat-python would block forever)."""
        import zmq

        ctx = zmq.Context.instance()
        s = ctx.socket(zmq.REQ)
        s.setsockopt(zmq.RCVTIMEO, 3000)
        s.setsockopt(zmq.LINGER, 0)
        try:
            s.connect(zmq_url)
            s.send(b"url")
            return s.recv().decode("utf-8")
        except zmq.ZMQError as exc:
            raise ViewerError(
                f"no Meshcat server answers at zmq_url={zmq_url!r} ({exc}); start one with "
                f"`meshcat-server` or pass zmq_url=None"
            ) from None
        finally:
            s.close()

    @contextlib.contextmanager
    def _talk(self):
        """Run Meshcat commands; a closed viewer or a silent server raises ViewerError."""
        import zmq

        self._check_open()
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                yield
        except zmq.ZMQError as exc:
            # a REQ socket that missed a reply is unusable: reconnect it
            with contextlib.suppress(Exception):
                self._window.zmq_socket.close(linger=0)
                self._window.connect_zmq()
                self._window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(ZMQ_TIMEOUT_S * 1000))
            alive = "running" if self._proc is None or self._proc.poll() is None else "exited"
            raise ViewerError(
                f"the Meshcat server at {self._zmq_url} did not answer ({exc}; server process {alive})"
            ) from None

    def _ensure_ghost(self) -> bool:
        """Load the translucent ghost robot on first use (it doubles the meshes sent)."""
        from pinocchio.visualize import MeshcatVisualizer

        if self._ghost is None and self._want_ghost:
            self._ghost = MeshcatVisualizer(self.model, self.visual_model, self.visual_model)
            self._ghost.initViewer(viewer=self._vis)
            self._ghost.loadViewerModel(rootNodeName=f"{_ROOT}/ghost", visual_color=list(GHOST_RGBA))
        return self._ghost is not None

    def _check_open(self) -> None:
        if self._closed:
            raise ViewerError("this Viewer was closed (its Meshcat server has ended); create a new Viewer")

    def _tip_frame(self) -> int:
        name = getattr(self.robot, "tip_frame", None)
        if name and self.model.existFrame(name):
            return self.model.getFrameId(name)
        return len(self.model.frames) - 1

    def _check_q(self, q, what: str = "q") -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise ShapeError(
                f"{what} must have shape ({self.model.nq},) for robot {self.name!r}, got {q.shape}"
            )
        if not np.all(np.isfinite(q)):
            raise NonFiniteError(f"{what} must be finite, got {q}")
        return q

    # -- public API ------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The page to open in a browser (``http://127.0.0.1:<port>/static/``)."""
        self._check_open()
        return self._window.web_url

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    @property
    def server_pid(self) -> int | None:
        """Process id of the Meshcat server this viewer started (None if it connected to one)."""
        return None if self._proc is None else self._proc.pid

    def display(self, q) -> None:
        """Show the robot at configuration ``q`` (nq,) [rad]; force arrows follow their frames."""
        q = self._check_q(q)
        with self._talk():
            self._vis[f"{_ROOT}/robot"].set_property("visible", True)
            self._viz.display(q)
            self.q = q
            for name, (fid, force, scale, color) in self._arrows.items():
                self._draw_arrow(name, fid, force, scale, color)

    def display_ghost(self, q=None) -> None:
        """Show (``q`` given) or hide (``q=None``) the translucent ghost robot, e.g. at q_d."""
        if not self._want_ghost:
            raise ViewerError("this Viewer was created with ghost=False")
        with self._talk():
            if q is not None:
                self._ensure_ghost()
            self._vis[f"{_ROOT}/ghost"].set_property("visible", q is not None)
            if q is not None:
                self._ghost.display(self._check_q(q, "ghost q"))

    def frame_camera(self, direction=(1.0, -1.1, 0.8), distance: float | None = None, target=None) -> None:
        """Point the camera at ``target`` (world, z up) [m] from ``direction`` at ``distance`` [m].

        Meshcat's orbit camera turns about the scene origin, so the scene (robot, overlays, grid,
        axes) is shifted by ``-target``; the default target is the middle of the robot's height at
        q = neutral and the default distance, 1.8 robot sizes, keeps the arm in view at the camera's
        75° field of view.
        """
        d = np.asarray(direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise ShapeError(f"direction must be a finite non-zero (3,) vector, got {direction!r}")
        d = d / np.linalg.norm(d)
        c = np.array([0.0, 0.0, self._center_z]) if target is None else np.asarray(target, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ShapeError(f"target must be a finite (3,) point [m], got {target!r}")
        p = d * (distance if distance is not None else 1.8 * self._size)
        with self._talk():
            for node in (_ROOT, "/Axes"):
                self._vis[node].set_transform(_translation(*(-c)))
            # three.js is y-up: the camera node sits in a frame rotated by +90° about x
            self._vis["/Cameras/default/rotated/<object>"].set_property("position", [p[0], p[2], -p[1]])

    def _draw_ground(self) -> None:
        """A ground grid at z = 0 sized to the robot, in place of Meshcat's default 20 m grid.

        The default grid is drawn only as a band near the horizon by headless Chromium's software
        renderer, and at 0.5 m spacing it says little about a 0.6 m arm; this one spans 2.5 robot
        sizes around the base with 10 cells per side and moves with the scene in :meth:`frame_camera`.
        """
        import meshcat.geometry as mg

        half = 2.5 * self._size
        ticks = np.linspace(-half, half, 11)
        segs = []
        for v in ticks:
            segs += [(-half, v, 0.0), (half, v, 0.0), (v, -half, 0.0), (v, half, 0.0)]
        pts = np.asarray(segs, dtype=np.float32).T
        self._vis["/Grid"].set_property("visible", False)
        self._vis[f"{_ROOT}/ground"].set_object(
            mg.LineSegments(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=0x8A8A8A, linewidth=1.0))
        )

    def ee_positions(self, q_traj, frame: str | None = None) -> np.ndarray:
        """World positions (N, 3) [m] of ``frame`` (default: the tip frame) along ``q_traj`` (N, nq)."""
        import pinocchio as pin

        q_traj = np.asarray(q_traj, dtype=float)
        if q_traj.ndim != 2 or q_traj.shape[1] != self.model.nq:
            raise ShapeError(f"q_traj must have shape (N, {self.model.nq}), got {q_traj.shape}")
        fid = self._frame_id(frame) if frame is not None else self._tip
        data = self.model.createData()
        out = np.empty((len(q_traj), 3))
        for k, q in enumerate(q_traj):
            pin.forwardKinematics(self.model, data, q)
            out[k] = pin.updateFramePlacement(self.model, data, fid).translation
        return out

    def show_path(
        self, points, *, name: str = "path", color: int = ACTUAL_PATH_COLOR, linewidth: float = 2.0
    ) -> None:
        """Draw a polyline through ``points`` (N, 3) [m] (world frame), e.g. an end-effector path."""
        import meshcat.geometry as mg

        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise ShapeError(f"points must have shape (N >= 2, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise NonFiniteError("path points must be finite")
        with self._talk():
            self._vis[f"{_ROOT}/paths/{name}"].set_object(
                mg.Line(
                    mg.PointsGeometry(pts.T.astype(np.float32)),
                    mg.LineBasicMaterial(color=int(color), linewidth=linewidth),
                )
            )

    def add_force_arrow(
        self,
        frame: str,
        force,
        *,
        name: str | None = None,
        scale: float | None = None,
        color: int = FORCE_COLOR,
    ) -> str:
        """Draw a force ``force`` (3,) [N] (world axes) as an arrow at the origin of ``frame``.

        The arrow's length is ``scale * ||force||`` [m] (default scale: 0.3 robot sizes per
        largest force shown); it follows the frame on every :meth:`display`.

        Returns:
            The arrow's name (pass it again to update the arrow, or to :meth:`remove_force_arrow`).
        """
        fid = self._frame_id(frame)
        f = np.asarray(force, dtype=float)
        if f.shape != (3,):
            raise ShapeError(f"force must have shape (3,) [N], got {f.shape}")
        if not np.all(np.isfinite(f)):
            raise NonFiniteError(f"force must be finite, got {f}")
        name = name or frame
        if scale is None:
            scale = 0.3 * self._size / max(float(np.linalg.norm(f)), 1e-9)
        self._arrows[name] = (fid, f, float(scale), int(color))
        with self._talk():
            self._draw_arrow(name, fid, f, float(scale), int(color))
        return name

    def remove_force_arrow(self, name: str) -> None:
        """Delete the force arrow ``name``."""
        with self._talk():
            self._arrows.pop(name, None)
            self._vis[f"{_ROOT}/forces/{name}"].delete()

    def _frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            from arc_pin.errors import FrameError

            raise FrameError(f"frame {frame!r} does not exist in robot {self.name!r}")
        return self.model.getFrameId(frame)

    def _draw_arrow(self, name, fid, force, scale, color) -> None:
        import meshcat.geometry as mg
        import pinocchio as pin

        data = self._viz.data
        pin.forwardKinematics(self.model, data, self.q)
        origin = pin.updateFramePlacement(self.model, data, fid).translation
        n = float(np.linalg.norm(force))
        node = self._vis[f"{_ROOT}/forces/{name}"]
        if n * scale < 1e-6:
            node.delete()
            return
        length = n * scale
        r = 0.012 * self._size
        head = min(0.3 * length, 6 * r)
        # three.js cylinders are along their local y axis, centred at the origin
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), force / n).toRotationMatrix()
        mat = mg.MeshLambertMaterial(color=color)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, origin
        node.set_transform(T)
        shaft = mg.Cylinder(length - head, radius=r)
        node["shaft"].set_object(shaft, mat)
        node["shaft"].set_transform(_translation(0.0, (length - head) / 2, 0.0))
        node["head"].set_object(mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * r), mat)
        node["head"].set_transform(_translation(0.0, length - head / 2, 0.0))

    def play(
        self,
        result,
        speed: float = 1.0,
        *,
        fps: float = 30.0,
        ghost: bool = True,
        paths: bool = True,
        repetitions: int | float = 1,
        max_frames: int = 6000,
        payload_mass=None,
    ) -> float:
        r"""Animate ``result`` (q, and q_d as a ghost) at its real time base divided by ``speed``.

        Frame i of the Meshcat animation (at ``fps`` frames per second) shows the sample nearest to
        :math:`t_0 + i\\,\\text{speed}/\\text{fps}`; the browser plays it (this call does not block).

        Args:
            result: a :class:`~arc_pin.simulation.result.Result` (needs ``t`` (N,), ``q`` (N, nq),
                optional ``qd`` (N, nq)) of this viewer's robot.
            speed: playback speed (1.0 = real time, 0.5 = slow motion), > 0.
            fps: frames per second of the animation [1/s].
            ghost: show the desired trajectory ``result.qd`` as a translucent robot.
            paths: draw the actual (red) and desired (blue) end-effector paths.
            repetitions: times the animation runs (``math.inf`` loops).
            max_frames: upper bound of the frame count (fps is lowered for long results).
            payload_mass: optional (N,) estimated payload mass [kg] (e.g. ``result.theta_hat[:, 0]``):
                the payload sphere's radius then follows :math:`(\hat m_p / m_p)^{1/3}` of the
                robot's payload :math:`m_p`, so the estimate converging is seen in 3D.

        Returns:
            The duration of one run of the animation [s] (wall-clock).

        Raises:
            ShapeError: the result's q does not have the robot's nq columns (a result from another
                robot), or t and q disagree.
            NonFiniteError: non-finite t or q.
            TimingError: t is not strictly increasing.
            ViewerError: the viewer is closed.
        """
        from meshcat.animation import Animation

        self._check_open()
        t = np.asarray(getattr(result, "t", None), dtype=float)
        q = np.asarray(getattr(result, "q", None), dtype=float)
        if t.ndim != 1 or q.ndim != 2 or len(t) != len(q) or len(t) < 1:
            raise ShapeError(f"result must have t (N,) and q (N, nq), got t {t.shape}, q {q.shape}")
        if q.shape[1] != self.model.nq:
            other = (getattr(result, "meta", None) or {}).get("robot")
            raise ShapeError(
                f"result has q with {q.shape[1]} columns but this viewer's robot {self.name!r} "
                f"has nq = {self.model.nq}"
                + (f" (the result is of robot {other!r})" if other else "")
                + "; view it with its own robot"
            )
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(t))):
            raise NonFiniteError("result.t and result.q must be finite to be played")
        if np.any(np.diff(t) <= 0):
            from arc_pin.errors import TimingError

            raise TimingError("result.t must be strictly increasing [s] to be played at its time base")
        if not (math.isfinite(speed) and speed > 0) or not (math.isfinite(fps) and fps > 0):
            raise ViewerError(f"speed and fps must be positive and finite, got speed={speed}, fps={fps}")
        qd = getattr(result, "qd", None)
        qd = None if qd is None else np.asarray(qd, dtype=float)
        if qd is not None and (qd.shape != q.shape or not np.all(np.isfinite(qd))):
            qd = None
        show_ghost = ghost and qd is not None and self._want_ghost
        scale = None
        if payload_mass is not None:
            pm = np.asarray(payload_mass, dtype=float).reshape(-1)
            pl = getattr(self.robot, "payload", None)
            if pm.shape != t.shape:
                raise ShapeError(
                    f"payload_mass must have shape {t.shape} (one value per sample), got {pm.shape}"
                )
            if pl is None or not self.visual_model.existGeometryName("payload"):
                raise ViewerError(
                    f"robot {self.name!r} has no payload body to scale; load it with a payload "
                    f"(load_robot(..., payload_mass=...))"
                )
            scale = np.clip(np.nan_to_num(pm / pl.mass, nan=0.0), 1e-3, None) ** (1.0 / 3.0)
        idx, fps, duration = frame_samples(t, speed, fps, max_frames)

        anim = Animation(default_framerate=fps)
        with self._talk():
            if show_ghost:
                self._ensure_ghost()
            self._vis[f"{_ROOT}/ghost"].set_property("visible", bool(show_ghost))
            if paths:
                sel = np.unique(np.linspace(0, len(t) - 1, min(len(t), 2000)).astype(int))
                if len(sel) > 1:
                    self.show_path(self.ee_positions(q[sel]), name="actual", color=ACTUAL_PATH_COLOR)
                    if qd is not None:
                        self.show_path(self.ee_positions(qd[sel]), name="desired", color=DESIRED_PATH_COLOR)
            try:
                for i, k in enumerate(idx):
                    with anim.at_frame(self._vis, i) as frame:
                        self._viz.viewer = frame
                        self._viz.display(q[k])
                        if scale is not None:
                            s = float(scale[k])
                            frame[f"{_ROOT}/robot/visuals/payload/<object>"].set_property(
                                "scale", "vector3", [s, s, s]
                            )
                        if show_ghost:
                            self._ghost.viewer = frame
                            self._ghost.display(qd[k])
            finally:
                self._viz.viewer = self._vis
                if self._ghost is not None:
                    self._ghost.viewer = self._vis
            self.q = q[-1].copy()
            self._vis.set_animation(anim, play=True, repetitions=repetitions)
        return duration

    def static_html(self) -> str:
        """A self-contained HTML page of the current scene (works without the server)."""
        with self._talk():
            return self._vis.static_html()

    def save_html(self, path) -> Path:
        """Write :meth:`static_html` to ``path`` and return it."""
        p = Path(path)
        with atomic_path(p) as tmp:
            tmp.write_text(self.static_html(), encoding="utf-8")
        return p

    def jupyter_cell(self, height: int = 420, *, static: bool = False):
        """An IPython HTML object embedding the viewer (live iframe, or a static snapshot)."""
        from IPython.display import HTML

        self._check_open()
        if static:
            src = self.static_html().replace("&", "&amp;").replace('"', "&quot;")
            frame = f'<iframe srcdoc="{src}" style="width:100%;height:100%;border:none"></iframe>'
        else:
            frame = f'<iframe src="{self.url}" style="width:100%;height:100%;border:none"></iframe>'
        style = f"height:{int(height)}px;width:100%;resize:both;overflow:hidden"
        return HTML(f'<div style="{style}">{frame}</div>')

    def _repr_html_(self) -> str:
        if self._closed:
            return "<p>arc_pin Viewer (closed)</p>"
        return self.jupyter_cell().data

    def __repr__(self) -> str:
        state = "closed" if self._closed else self._window.web_url
        return f"<arc_pin.viz.Viewer {self.name!r} nq={self.model.nq} {state}>"

    @contextlib.contextmanager
    def browser(self, *, width: int = 800, height: int = 600, chromium: str | None = None):
        """Keep one headless Chromium connected while the block runs (fast repeated screenshots).

        Args:
            width: window width [px].
            height: window height [px] (the canvas is the window's inner area).
            chromium: browser executable (default :func:`find_chromium`).

        Raises:
            ViewerError: no browser is found.
        """
        self._check_open()
        if self._browser is not None:
            yield self
            return
        exe = chromium or find_chromium()
        if exe is None:
            raise ViewerError("no Chromium found (install Debian's `chromium` or set $ARC_PIN_CHROMIUM)")
        with tempfile.TemporaryDirectory(prefix="arc_pin_chromium_") as profile:
            cmd = [
                exe,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={width},{height}",
                "--remote-debugging-port=0",
                self.url,
            ]
            proc = subprocess.Popen(
                cmd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
            self._browser = proc
            try:
                yield self
            finally:
                self._browser = None
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(proc.pid, signal.SIGKILL)  # its own session: the browser and its helpers
                proc.wait()

    def screenshot(
        self,
        path=None,
        *,
        width: int = 800,
        height: int = 600,
        chromium: str | None = None,
        timeout: float = 120.0,
    ) -> np.ndarray:
        """Render the scene in headless Chromium and return the WebGL canvas as RGBA (H, W, 4) uint8.

        Chromium opens :attr:`url`, receives the scene over the websocket, and answers Meshcat's
        ``capture_image`` request with the canvas, drawn after every command sent before this
        call. Inside :meth:`browser` the open browser is reused; otherwise one is started and ended.

        Args:
            path: also write the PNG there.
            width: window width [px] (when a browser is started here).
            height: window height [px] (the canvas is the window's inner area).
            chromium: browser executable (default :func:`find_chromium`).
            timeout: seconds to wait for the browser's image.

        Raises:
            ViewerError: no browser is found or it sends no image in time.
        """
        import zmq
        from PIL import Image

        self._check_open()
        if self._browser is None:
            with self.browser(width=width, height=height, chromium=chromium):
                return self.screenshot(path, timeout=timeout)
        try:
            self._window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
            with self._talk():
                img = self._vis.get_image()
        finally:
            with contextlib.suppress(Exception):
                self._window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(ZMQ_TIMEOUT_S * 1000))
        arr = np.asarray(img.convert("RGBA"))
        if path is not None:
            Image.fromarray(arr).save(path)
        return arr

    def close(self) -> None:
        """End the viewer's Meshcat server and release its socket (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._finalizer()

    def __enter__(self) -> Viewer:
        self._check_open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


# ------------------------------------------------------------------------------------------------
# Serving results from the command line
# ------------------------------------------------------------------------------------------------
def _robot_of(result, robot=None):
    """The robot to draw a result with: ``robot``, else the name/path stored in ``result.meta``."""
    if robot is not None:
        return _as_robot(robot)
    meta = getattr(result, "meta", None) or {}
    spec = None
    path = meta.get("urdf_path")
    if isinstance(path, str) and path and Path(path).is_file():
        spec = path
    for key in ("robot", "plant_robot", "robot_name"):
        v = meta.get(key)
        if isinstance(v, dict):
            v = v.get("urdf_path") or v.get("name") or v.get("spec")
        if spec is None and isinstance(v, str) and v:
            spec = v
    if spec is None:
        raise ViewerError(
            f"cannot tell which robot a result belongs to: its meta has none of the keys "
            f"'urdf_path', 'robot', 'plant_robot', 'robot_name' (keys: {sorted(meta)})"
        )
    try:
        return _as_robot(spec)
    except FileNotFoundError as exc:
        raise ViewerError(
            f"cannot load the robot {spec!r} named in the result's meta ({exc}); pass robot= to serve_results"
        ) from None


def serve_results(
    results: dict,
    *,
    robot=None,
    speed: float = 1.0,
    port: int | None = None,
    max_cycles: int | None = None,
    pause_s: float = 1.0,
) -> None:
    """Serve a Meshcat playback of ``results`` on 127.0.0.1, one after the other, until Ctrl-C.

    Used by ``arc-pin reproduce ... --view`` and ``arc-pin run ... --view``. The robot is the one
    named in the first result's meta (``urdf_path`` if it is a file, else ``robot``); the URL is
    printed, then every result is played in turn, in a loop (results of another size are skipped
    with a note).

    Args:
        results: name -> Result (entries without ``t``/``q`` are skipped).
        robot: draw every result with this robot (default: the one named in each result's meta).
        speed: playback speed (1.0 = real time).
        port: HTTP port (None: first free from 7000).
        max_cycles: stop after this many passes over the results (None: until KeyboardInterrupt).
        pause_s: pause between two results [s].
    """
    playable = {k: r for k, r in dict(results).items() if hasattr(r, "q") and hasattr(r, "t")}
    if not playable:
        raise ViewerError(
            f"no playable results (robot motions with t and q) among {list(results)[:6]}; "
            f"--view shows arm simulations (table-7.1, run), not the Part I examples"
        )
    first = next(iter(playable.values()))
    viewer = Viewer(_robot_of(first, robot), port=port)
    try:
        print(f"arc-pin: Meshcat viewer at {viewer.url}  (Ctrl-C to stop)", flush=True)
        cycle = 0
        while max_cycles is None or cycle < max_cycles:
            for name, res in playable.items():
                if np.asarray(res.q).shape[1:] != (viewer.model.nq,):
                    print(
                        f"arc-pin: skipping {name}: q has shape {np.asarray(res.q).shape[1:]}, "
                        f"the robot has nq = {viewer.model.nq}",
                        flush=True,
                    )
                    continue
                print(f"arc-pin: playing {name}", flush=True)
                time.sleep(viewer.play(res, speed=speed) + pause_s)
            cycle += 1
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()


def _main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--serve" in argv:
        return _serve_main(argv)
    print("usage: python -m arc_pin.viz --serve [--port N] [--parent-pid PID]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(_main())
