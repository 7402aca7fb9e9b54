"""Meshcat browser viewer: robots, simulation playback and overlays, served on 127.0.0.1 only.

The package, by concept:

* :mod:`arc_pin.viz.server`: the loopback-only Meshcat server process and its lifetime;
* :mod:`arc_pin.viz.geometry`: what is drawn (the robot's Pinocchio visual geometry, simple-shape
  fall-backs, grid, ghost, paths, payload sphere, force arrows);
* :mod:`arc_pin.viz.viewer`: :class:`Viewer` (display, playback at the real time base, camera,
  Jupyter);
* :mod:`arc_pin.viz.playback`: the frame schedule, result checks and :func:`serve_results`
  (``--view``);
* :mod:`arc_pin.viz.browser`: headless Chromium for screenshots.

Example:
    >>> from arc_pin.viz import Viewer                          # doctest: +SKIP
    >>> with Viewer("panda") as v:                              # doctest: +SKIP
    ...     print(v.url)
    ...     v.display(v.robot.neutral())
"""

from arc_pin.viz.browser import CHROMIUM_FLAGS, find_chromium, headless_chromium, screenshot_page
from arc_pin.viz.playback import checked_motion, frame_samples, robot_of_result, serve_results
from arc_pin.viz.server import HOST
from arc_pin.viz.viewer import Viewer

__all__ = [
    "CHROMIUM_FLAGS",
    "HOST",
    "Viewer",
    "checked_motion",
    "find_chromium",
    "frame_samples",
    "headless_chromium",
    "robot_of_result",
    "screenshot_page",
    "serve_results",
]
