"""The Viewer: one robot in a Meshcat scene; display, playback at the real time base, camera, Jupyter.

:class:`Viewer` draws a robot from its Pinocchio visual GeometryModel (see
:mod:`arc_pin.viz.geometry`) with Pinocchio's ``MeshcatVisualizer``, in a scene served on
127.0.0.1 by a server it owns (:mod:`arc_pin.viz.server`). A simulation
:class:`~arc_pin.simulation.result.Result` is played as a Meshcat animation at its real time base
(the browser runs it; Python does not block), with the desired trajectory as a translucent ghost
robot, the desired and actual end-effector paths, the payload body and force arrows as overlays.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import FrameError, NonFiniteError, ShapeError, ViewerError
from arc_pin.io import atomic_path
from arc_pin.viz import geometry as geo
from arc_pin.viz.browser import headless_chromium
from arc_pin.viz.playback import add_trail, animation, checked_motion, frame_samples, scale_keys
from arc_pin.viz.server import Connection, import_meshcat

__all__ = ["Viewer"]

_ROOT = "arc_pin"
#: Scene parts :meth:`Viewer.set_visible` switches.
PARTS = ("robot", "ghost", "paths", "forces", "ground")


def _as_robot(robot: Any) -> Any:
    """A Robot from a Robot-like object (``model``, ``visual_model``, ...) or a load_robot spec."""
    if isinstance(robot, str | os.PathLike):
        from arc_pin.robots import load_robot

        return load_robot(robot)
    if not hasattr(robot, "model"):
        raise ViewerError(f"Viewer expects a Robot (or a robot spec string/path), got {type(robot).__name__}")
    return robot


class Viewer:
    """A Meshcat scene with one robot, served on ``http://127.0.0.1:<port>/static/``.

    The viewer owns its server process unless ``zmq_url`` names a running Meshcat server. It is a
    context manager; :meth:`close` ends the server (also at interpreter exit and when the viewer is
    garbage-collected, and the server exits by itself if this process dies).

    Args:
        robot: the :class:`~arc_pin.robots.Robot` to draw, the very object that was simulated (or any
            object with ``model``, ``visual_model``, ``collision_model``, e.g. an example-robot-data
            ``RobotWrapper``), or a spec passed to :func:`~arc_pin.robots.load_robot`.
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
        robot: Any,
        *,
        open: bool = False,
        zmq_url: str | None = None,
        port: int | None = None,
        ghost: bool = True,
    ):
        meshcat = import_meshcat()
        self.robot = _as_robot(robot)
        self.model = self.robot.model
        self.name = str(getattr(self.robot, "name", None) or self.model.name or "robot")
        self._closed = False
        self._browser: Any = None
        self._ghost: Any = None
        self._want_ghost = bool(ghost)
        self._arrows: dict[str, tuple[int, np.ndarray, float, int]] = {}
        self._conn = Connection.start(port) if zmq_url is None else Connection.attach(zmq_url)
        try:
            self._vis = meshcat.Visualizer(window=self._conn.window)
            self._build_scene()
            if open:
                self._vis.open()
        except BaseException:  # never leave a server behind a failed constructor
            self._closed = True
            self._conn.close()
            raise

    def _build_scene(self) -> None:
        import pinocchio as pin
        from pinocchio.visualize import MeshcatVisualizer

        visuals = geo.drawable_visuals(self.robot, self.model, self.name)
        payload = geo.payload_geometry(self.robot, self.model)
        if payload is not None:
            visuals.addGeometryObject(payload)
        self.visual_model = visuals
        self._tip = self._tip_frame()
        self._size, height = geo.neutral_extent(self.model)
        self._center_z = max(0.5 * height, 0.2 * self._size)
        with self._talk():
            self._vis[_ROOT].delete()
            self._viz = MeshcatVisualizer(self.model, pin.GeometryModel(), visuals)
            self._viz.initViewer(viewer=self._vis)
            self._viz.loadViewerModel(rootNodeName=f"{_ROOT}/robot")
            self._vis["/Grid"].set_property("visible", False)
            self._vis[f"{_ROOT}/ground"].set_object(geo.ground_grid(self._size))
            self.q = pin.neutral(self.model)
            self._viz.display(self.q)
            self.frame_camera()

    # -- plumbing --------------------------------------------------------------------------------
    @contextlib.contextmanager
    def _talk(self) -> Iterator[None]:
        """Run Meshcat commands; a closed viewer or a silent server raises ViewerError."""
        self._check_open()
        with self._conn.talk():
            yield

    def _ensure_ghost(self) -> None:
        """Load the translucent ghost robot on first use (it doubles the meshes sent)."""
        import pinocchio as pin
        from pinocchio.visualize import MeshcatVisualizer

        if self._ghost is None and self._want_ghost:
            self._ghost = MeshcatVisualizer(
                self.model, pin.GeometryModel(), geo.tinted(self.visual_model, geo.GHOST_RGBA)
            )
            self._ghost.initViewer(viewer=self._vis)
            self._ghost.loadViewerModel(rootNodeName=f"{_ROOT}/ghost")

    def _check_open(self) -> None:
        if self._closed:
            raise ViewerError("this Viewer was closed (its Meshcat server has ended); create a new Viewer")

    def _tip_frame(self) -> int:
        name = getattr(self.robot, "tip_frame", None)
        if name and self.model.existFrame(name):
            return self.model.getFrameId(name)
        return len(self.model.frames) - 1

    def _frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            raise FrameError(f"frame {frame!r} does not exist in robot {self.name!r}")
        return self.model.getFrameId(frame)

    def _check_q(self, q: Any, what: str = "q") -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise ShapeError(
                f"{what} must have shape ({self.model.nq},) for robot {self.name!r}, got {q.shape}"
            )
        if not np.all(np.isfinite(q)):
            raise NonFiniteError(f"{what} must be finite, got {q}")
        return q

    # -- state -----------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The page to open in a browser (``http://127.0.0.1:<port>/static/``)."""
        self._check_open()
        return self._conn.web_url

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    @property
    def server_pid(self) -> int | None:
        """Process id of the Meshcat server this viewer started (None if it connected to one)."""
        return self._conn.pid

    def close(self) -> None:
        """End the viewer's Meshcat server and release its socket (idempotent)."""
        if not self._closed:
            self._closed = True
            self._conn.close()

    def __enter__(self) -> Viewer:
        self._check_open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else self._conn.web_url
        return f"<arc_pin.viz.Viewer {self.name!r} nq={self.model.nq} {state}>"

    # -- drawing ---------------------------------------------------------------------------------
    def display(self, q: Any) -> None:
        """Show the robot at configuration ``q`` (nq,) [rad]; force arrows follow their frames."""
        q = self._check_q(q)
        with self._talk():
            self._vis[f"{_ROOT}/robot"].set_property("visible", True)
            self._viz.display(q)
            self.q = q
            for name, (fid, force, scale, color) in self._arrows.items():
                self._draw_arrow(name, fid, force, scale, color)

    def display_ghost(self, q: Any = None) -> None:
        """Show (``q`` given) or hide (``q=None``) the translucent ghost robot, e.g. at q_d."""
        if not self._want_ghost:
            raise ViewerError("this Viewer was created with ghost=False")
        with self._talk():
            if q is not None:
                self._ensure_ghost()
            self._vis[f"{_ROOT}/ghost"].set_property("visible", q is not None)
            if q is not None:
                self._ghost.display(self._check_q(q, "ghost q"))

    def set_visible(self, part: str, visible: bool) -> None:
        """Show or hide a part of the scene: one of :data:`PARTS` (``"robot"``, ``"ghost"``, ...)."""
        if part not in PARTS:
            raise ViewerError(f"part must be one of {PARTS}, got {part!r}")
        with self._talk():
            self._vis[f"{_ROOT}/{part}"].set_property("visible", bool(visible))

    def frame_camera(
        self, direction: Any = (1.0, -1.1, 0.8), distance: float | None = None, target: Any = None
    ) -> None:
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
                self._vis[node].set_transform(geo.translation(*(-c)))
            # three.js is y-up: the camera node sits in a frame rotated by +90° about x
            self._vis["/Cameras/default/rotated/<object>"].set_property("position", [p[0], p[2], -p[1]])

    def ee_positions(self, q_traj: Any, frame: str | None = None) -> np.ndarray:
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
        self, points: Any, *, name: str = "path", color: int = geo.ACTUAL_PATH_COLOR, linewidth: float = 2.0
    ) -> None:
        """Draw a polyline through ``points`` (N, 3) [m] (world frame), e.g. an end-effector path."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise ShapeError(f"points must have shape (N >= 2, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise NonFiniteError("path points must be finite")
        with self._talk():
            self._vis[f"{_ROOT}/paths/{name}"].set_object(geo.polyline(pts, color, linewidth))

    def add_force_arrow(
        self,
        frame: str,
        force: Any,
        *,
        name: str | None = None,
        scale: float | None = None,
        color: int = geo.FORCE_COLOR,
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

    def _draw_arrow(self, name: str, fid: int, force: np.ndarray, scale: float, color: int) -> None:
        import pinocchio as pin

        data = self._viz.data
        pin.forwardKinematics(self.model, data, self.q)
        origin = pin.updateFramePlacement(self.model, data, fid).translation
        node = self._vis[f"{_ROOT}/forces/{name}"]
        length = float(np.linalg.norm(force)) * scale
        if length < 1e-6:
            node.delete()
            return
        T, parts = geo.arrow_parts(origin, force, length, 0.012 * self._size, color)
        node.set_transform(T)
        for part, obj, T_part in parts:
            node[part].set_object(obj)
            node[part].set_transform(T_part)

    # -- playback --------------------------------------------------------------------------------
    def play(
        self,
        result: Any,
        speed: float = 1.0,
        *,
        fps: float = 30.0,
        ghost: bool = True,
        paths: bool = True,
        trail: bool = True,
        repetitions: int | float = 1,
        max_frames: int = 6000,
        payload_mass: Any = None,
    ) -> float:
        r"""Animate ``result`` (q, and q_d as a ghost) at its real time base divided by ``speed``.

        Frame i of the Meshcat animation (at ``fps`` frames per second) shows the sample nearest to
        :math:`t_0 + i\,\text{speed}/\text{fps}` (:func:`~arc_pin.viz.playback.frame_samples`);
        the browser plays it (this call does not block).

        Args:
            result: a :class:`~arc_pin.simulation.result.Result` (``t`` (N,), ``q`` (N, nq),
                optional ``qd`` (N, nq)) of this viewer's robot.
            speed: playback speed (1.0 = real time, 0.5 = slow motion), > 0.
            fps: frames per second of the animation [1/s].
            ghost: show the desired trajectory ``result.qd`` as a translucent robot.
            paths: draw the actual (red) and desired (blue) end-effector paths.
            trail: draw the actual path as a trail that grows with the animation (the tip leaves
                it behind, see :func:`~arc_pin.viz.playback.trail_chunks`) instead of in full.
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
            ViewerError: the viewer is closed, or speed/fps are not positive.
        """
        self._check_open()
        t, q, qd = checked_motion(result, self.model.nq, self.name)
        if not (math.isfinite(speed) and speed > 0) or not (math.isfinite(fps) and fps > 0):
            raise ViewerError(f"speed and fps must be positive and finite, got speed={speed}, fps={fps}")
        scale = None if payload_mass is None else self._payload_scale(payload_mass, t.shape)
        idx, fps, duration = frame_samples(t, speed, fps, max_frames)
        show_ghost = ghost and qd is not None and self._want_ghost
        with self._talk():
            if show_ghost:
                self._ensure_ghost()
            self._vis[f"{_ROOT}/ghost"].set_property("visible", bool(show_ghost))
            if paths:
                self._draw_paths(q, qd, actual=not trail)
            anim = animation(self._vis, idx, fps, (self._viz, q), (self._ghost, qd) if show_ghost else None)
            if scale is not None:
                scale_keys(anim, self._vis, f"{_ROOT}/robot/visuals/payload/<object>", scale[idx])
            if paths and trail:
                add_trail(anim, self._vis, f"{_ROOT}/paths/trail", self.ee_positions(q[idx]))
            self.q = q[-1].copy()
            self._vis.set_animation(anim, play=True, repetitions=repetitions)
        return duration

    def _payload_scale(self, payload_mass: Any, shape: tuple[int, ...]) -> np.ndarray:
        r"""Radius factor :math:`(\hat m_p / m_p)^{1/3}` of the payload sphere per sample."""
        pm = np.asarray(payload_mass, dtype=float).reshape(-1)
        pl = getattr(self.robot, "payload", None)
        if pm.shape != shape:
            raise ShapeError(f"payload_mass must have shape {shape} (one value per sample), got {pm.shape}")
        if pl is None or not self.visual_model.existGeometryName("payload"):
            raise ViewerError(
                f"robot {self.name!r} has no payload body to scale; load it with a payload "
                f"(load_robot(..., payload_mass=...))"
            )
        return np.clip(np.nan_to_num(pm / pl.mass, nan=0.0), 1e-3, None) ** (1.0 / 3.0)

    def _draw_paths(self, q: np.ndarray, qd: np.ndarray | None, actual: bool = True) -> None:
        """The actual (red, if ``actual``) and desired (blue) tip paths through at most 2000 samples."""
        sel = np.unique(np.linspace(0, len(q) - 1, min(len(q), 2000)).astype(int))
        self._vis[f"{_ROOT}/paths/actual"].delete()
        self._vis[f"{_ROOT}/paths/trail"].delete()
        if len(sel) > 1:
            if actual:
                self.show_path(self.ee_positions(q[sel]), name="actual", color=geo.ACTUAL_PATH_COLOR)
            if qd is not None:
                self.show_path(self.ee_positions(qd[sel]), name="desired", color=geo.DESIRED_PATH_COLOR)

    # -- export, Jupyter, browser ------------------------------------------------------------------
    def static_html(self) -> str:
        """A self-contained HTML page of the current scene (works without the server)."""
        with self._talk():
            return str(self._vis.static_html())

    def save_html(self, path: str | os.PathLike) -> Path:
        """Write :meth:`static_html` to ``path`` (atomically) and return it."""
        p = Path(path)
        with atomic_path(p) as tmp:
            tmp.write_text(self.static_html(), encoding="utf-8")
        return p

    def jupyter_cell(self, height: int = 420, *, static: bool = False) -> Any:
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
        return str(self.jupyter_cell().data)

    @contextlib.contextmanager
    def browser(
        self, *, width: int = 800, height: int = 600, chromium: str | None = None
    ) -> Iterator[Viewer]:
        """Keep one headless Chromium on this viewer's page while the block runs (fast screenshots).

        Raises:
            ViewerError: no browser is found (see :func:`~arc_pin.viz.browser.headless_chromium`).
        """
        self._check_open()
        if self._browser is not None:
            yield self
            return
        with headless_chromium(self.url, width=width, height=height, chromium=chromium) as proc:
            self._browser = proc
            try:
                yield self
            finally:
                self._browser = None

    def screenshot(
        self,
        path: str | os.PathLike | None = None,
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
            chromium: browser executable (default :func:`~arc_pin.viz.browser.find_chromium`).
            timeout: seconds to wait for the browser's image.

        Raises:
            ViewerError: no browser is found or it sends no image in time.
        """
        from PIL import Image

        self._check_open()
        if self._browser is None:
            with self.browser(width=width, height=height, chromium=chromium):
                return self.screenshot(path, timeout=timeout)
        with self._conn.timeout(timeout), self._talk():
            img = self._vis.get_image()
        arr = np.asarray(img.convert("RGBA"))
        if path is not None:
            p = Path(path)
            with atomic_path(p) as tmp:
                Image.fromarray(arr).save(tmp, format="PNG")
        return arr
