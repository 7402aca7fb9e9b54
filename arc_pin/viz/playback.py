"""Playing simulation results: the frame schedule at the real time base, checks, and ``--view`` serving.

:func:`frame_samples` says which sample each animation frame shows; :func:`checked_motion` turns a
result into the arrays a robot of ``nq`` coordinates can play, or raises a named error once;
:func:`serve_results` is what ``arc-pin run ... --view`` and ``arc-pin reproduce ... --view`` call:
it plays the results with the very robot that was simulated (passed as ``robot=``), or with the
robot named in the result's meta when none is passed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import NonFiniteError, ShapeError, TimingError, ViewerError

__all__ = [
    "add_trail",
    "animation",
    "checked_motion",
    "frame_samples",
    "robot_of_result",
    "scale_keys",
    "serve_results",
    "trail_chunks",
]

#: Shortest time [s] one result occupies in :func:`serve_results`.
MIN_CYCLE_S = 0.1


def frame_samples(
    t: np.ndarray, speed: float, fps: float, max_frames: int
) -> tuple[np.ndarray, float, float]:
    r"""Which sample each animation frame shows, so that a result plays at its real time base.

    Frame i (at wall-clock time i/fps) shows the sample nearest to :math:`t_0 + i\,\text{speed}/\text{fps}`;
    the frame rate is lowered when more than ``max_frames`` frames would be needed.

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


def trail_chunks(n_frames: int, max_chunks: int = 100) -> list[tuple[int, int]]:
    r"""The pieces ``(start, stop)`` (frame indices, both included) of a trail that grows during play.

    The path through the frames' tip positions is cut into at most ``max_chunks`` consecutive
    polylines of :math:`K = \lceil (n-1)/\text{max\_chunks} \rceil` segments each; a piece is
    revealed at its ``stop`` frame, so at frame i the visible trail runs from frame 0 to within K
    frames of i. Consecutive pieces share their end point (no gap).
    """
    if n_frames < 2:
        return []
    k = math.ceil((n_frames - 1) / max(1, max_chunks))
    return [(s, min(s + k, n_frames - 1)) for s in range(0, n_frames - 1, k)]


def animation(vis: Any, idx: np.ndarray, fps: float, robot: tuple[Any, np.ndarray], ghost: Any = None) -> Any:
    """A Meshcat animation whose frame i shows sample ``idx[i]`` of the robot (and of the ghost).

    Args:
        vis: the ``meshcat.Visualizer`` of the scene.
        idx: sample shown by each frame (see :func:`frame_samples`).
        fps: frames per second [1/s].
        robot: ``(MeshcatVisualizer of the robot, q (N, nq))``.
        ghost: optional ``(MeshcatVisualizer of the ghost, q_d (N, nq))``.
    """
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    pairs = [robot] + ([ghost] if ghost is not None else [])
    try:
        for i, k in enumerate(idx):
            with anim.at_frame(vis, i) as frame:
                for viz, q in pairs:
                    viz.viewer = frame  # pinocchio's display() then writes keyframes, not the scene
                    viz.display(q[k])
    finally:
        for viz, _ in pairs:
            viz.viewer = vis
    return anim


def scale_keys(anim: Any, vis: Any, node: str, scale: np.ndarray) -> None:
    """Keyframes of a uniform scale ``scale[i]`` of ``node`` at frame i (e.g. the payload sphere)."""
    for i, s in enumerate(np.asarray(scale, dtype=float)):
        with anim.at_frame(vis, i) as frame:
            frame[node].set_property("scale", "vector3", [float(s)] * 3)


def add_trail(anim: Any, vis: Any, node: str, tip: np.ndarray) -> None:
    """The tip path ``tip`` (N frames, 3) [m] as pieces under ``node``, each shown from its last frame."""
    from arc_pin.viz import geometry as geo

    vis[node].delete()
    for c, (start, stop) in enumerate(trail_chunks(len(tip))):
        piece = f"{node}/{c}"
        vis[piece].set_object(geo.polyline(tip[start : stop + 1], geo.ACTUAL_PATH_COLOR, 2.0))
        with anim.at_frame(vis, 0) as frame:
            frame[piece].set_property("visible", "boolean", False)
        with anim.at_frame(vis, stop) as frame:
            frame[piece].set_property("visible", "boolean", True)


def _playable(result: Any) -> bool:
    """True for a robot motion: ``t`` and a 2-D ``q`` (the Part I examples have neither)."""
    q = getattr(result, "q", None)
    return hasattr(result, "t") and q is not None and np.ndim(q) == 2


def checked_motion(result: Any, nq: int, robot_name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(t (N,), q (N, nq), q_d (N, nq) or None)`` of ``result``, checked for a robot of ``nq`` coordinates.

    A desired trajectory of another shape, or not finite, is dropped (returned as None).

    Raises:
        ShapeError: q does not have ``nq`` columns (a result of another robot), or t and q disagree.
        NonFiniteError: non-finite t or q.
        TimingError: t is not strictly increasing.
    """
    t = np.asarray(getattr(result, "t", None), dtype=float)
    q = np.asarray(getattr(result, "q", None), dtype=float)
    if t.ndim != 1 or q.ndim != 2 or len(t) != len(q) or len(t) < 1:
        raise ShapeError(f"result must have t (N,) and q (N, nq), got t {t.shape}, q {q.shape}")
    if q.shape[1] != nq:
        other = (getattr(result, "meta", None) or {}).get("robot")
        raise ShapeError(
            f"result has q with {q.shape[1]} columns but the viewer's robot {robot_name!r} has nq = {nq}"
            + (f" (the result is of robot {other!r})" if other else "")
            + "; view it with the Robot it was simulated on (Viewer(robot), serve_results(..., robot=robot))"
        )
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(t))):
        raise NonFiniteError("result.t and result.q must be finite to be played")
    if np.any(np.diff(t) <= 0):
        raise TimingError("result.t must be strictly increasing [s] to be played at its time base")
    qd = getattr(result, "qd", None)
    qd = None if qd is None else np.asarray(qd, dtype=float)
    if qd is not None and (qd.shape != q.shape or not np.all(np.isfinite(qd))):
        qd = None
    return t, q, qd


def robot_of_result(result: Any) -> Any:
    """The robot named in ``result.meta``: its ``robot`` name if known, else its ``urdf_path``.

    A bundled or example-robot-data name loads with that robot's defaults (the Panda with its
    fingers locked), which is what the experiments simulate; a robot loaded from another file
    (``urdf_path`` differs) is reloaded from that file. A ``load_options`` dict in the meta (the
    robot's ``metadata["load_options"]``: locked joints, xacro arguments, ...) is passed to
    :func:`~arc_pin.robots.load_robot`, so the same model is rebuilt.

    Raises:
        ViewerError: the meta names no robot, or the robot cannot be loaded.
    """
    from arc_pin.errors import ArcPinError
    from arc_pin.robots import available_robots, load_robot

    meta = getattr(result, "meta", None) or {}
    name, path = meta.get("robot"), meta.get("urdf_path") or None
    given = meta.get("load_options")
    options: dict[str, Any] = dict(given) if isinstance(given, dict) else {}
    if not (isinstance(name, str) and name) and not path:
        raise ViewerError(
            f"cannot tell which robot a result belongs to: its meta has neither 'robot' nor "
            f"'urdf_path' (keys: {sorted(meta)}); pass robot= to serve_results"
        )
    try:
        if isinstance(name, str) and name in available_robots():
            robot = load_robot(name, **options)
            same = path is None or Path(str(robot.urdf_path)).resolve() == Path(path).resolve()
            if same:
                return robot
        return load_robot(str(path or name), **options)
    except (ArcPinError, FileNotFoundError, TypeError) as exc:
        raise ViewerError(
            f"cannot load the robot {path or name!r} named in the result's meta ({exc}); "
            f"pass robot= to serve_results"
        ) from None


def serve_results(
    results: Mapping[str, Any],
    *,
    robot: Any = None,
    speed: float = 1.0,
    port: int | None = None,
    max_cycles: int | None = None,
    pause_s: float = 1.0,
    echo: Callable[[str], None] | None = None,
) -> None:
    """Serve a Meshcat playback of ``results`` on 127.0.0.1, one after the other, until Ctrl-C.

    Used by ``arc-pin reproduce ... --view`` and ``arc-pin run ... --view``. Every result is checked
    against the robot before the server starts: one that does not fit raises a named error once.

    Args:
        results: name -> Result (entries without ``t`` and a 2-D ``q`` are not motions: skipped).
        robot: the :class:`~arc_pin.robots.Robot` the results were simulated on (default: the
            robot named in the first result's meta, see :func:`robot_of_result`).
        speed: playback speed (1.0 = real time), > 0.
        port: HTTP port (None: first free from 7000).
        max_cycles: stop after this many passes over the results (None: until KeyboardInterrupt).
        pause_s: pause between two results [s].
        echo: where the URL and progress lines go (default: print, flushed).

    Raises:
        ViewerError: no result is a robot motion, or the robot cannot be found.
        ShapeError, NonFiniteError, TimingError: a result cannot be played with that robot.
    """
    from arc_pin.viz.viewer import Viewer

    say = echo or (lambda s: print(s, flush=True))
    playable = {k: r for k, r in dict(results).items() if _playable(r)}
    if not playable:
        raise ViewerError(
            f"no playable results (robot motions with t and q (N, nq)) among {list(results)[:6]}; "
            f"--view shows arm simulations (table-7.1, run), not the Part I examples"
        )
    if robot is None:
        robot = robot_of_result(next(iter(playable.values())))
    name = str(getattr(robot, "name", "robot"))
    for res in playable.values():
        checked_motion(res, robot.model.nq, name)
    with Viewer(robot, port=port) as viewer:
        say(f"arc-pin: Meshcat viewer at {viewer.url}  (Ctrl-C to stop)")
        cycle = 0
        try:
            while max_cycles is None or cycle < max_cycles:
                for key, res in playable.items():
                    say(f"arc-pin: playing {key}")
                    # never a busy loop, even for a one-sample result and no pause
                    time.sleep(max(viewer.play(res, speed=speed) + pause_s, MIN_CYCLE_S))
                cycle += 1
        except KeyboardInterrupt:
            pass
