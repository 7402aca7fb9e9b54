"""Driving Debian's headless Chromium: the browser that renders the viewer's scene for screenshots.

Two ways: :func:`headless_chromium` keeps a browser on the live page while a block runs (the viewer
then asks Meshcat for the WebGL canvas over the websocket, see :meth:`Viewer.screenshot`), and
:func:`screenshot_page` renders a page (e.g. :meth:`Viewer.save_html`'s self-contained export)
with ``chromium --screenshot``. WebGL runs on the SwiftShader software rasterizer: no GPU needed.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

from arc_pin.errors import ViewerError

__all__ = ["CHROMIUM_FLAGS", "find_chromium", "headless_chromium", "screenshot_page"]

#: Flags of headless Chromium that work here (Debian chromium, no GPU): ``--disable-gpu``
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


def _executable(chromium: str | None) -> str:
    exe = chromium or find_chromium()
    if exe is None:
        raise ViewerError("no Chromium found (install Debian's `chromium` or set $ARC_PIN_CHROMIUM)")
    return exe


@contextlib.contextmanager
def headless_chromium(
    url: str, *, width: int = 800, height: int = 600, chromium: str | None = None
) -> Iterator[subprocess.Popen]:
    """A headless Chromium showing ``url`` while the block runs; then it and its helpers are killed.

    Args:
        url: the page (the viewer's ``http://127.0.0.1:<port>/static/``).
        width: window width [px].
        height: window height [px] (the canvas is the window's inner area).
        chromium: browser executable (default :func:`find_chromium`).

    Raises:
        ViewerError: no browser is found.
    """
    exe = _executable(chromium)
    with tempfile.TemporaryDirectory(prefix="arc_pin_chromium_") as profile:
        cmd = [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={int(width)},{int(height)}",
            "--remote-debugging-port=0",
            url,
        ]
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            yield proc
        finally:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)  # its own session: the browser and its helpers
            proc.wait()


def screenshot_page(
    page: str | os.PathLike,
    out: str | os.PathLike,
    *,
    width: int = 640,
    height: int = 480,
    budget_ms: int = 4000,
    chromium: str | None = None,
    timeout: float = 120.0,
) -> Path:
    """Render ``page`` (a file path or URL) with ``chromium --screenshot`` into the PNG ``out``.

    ``budget_ms`` is Chromium's virtual time budget [ms]: the page's scripts run that long (in
    virtual time) before the picture is taken.

    Raises:
        ViewerError: no browser is found, it fails, or it writes no picture within ``timeout`` [s].
    """
    exe = _executable(chromium)
    uri = Path(page).resolve().as_uri() if Path(page).exists() else str(page)
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="arc_pin_chromium_") as profile:
        cmd = [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={out}",
            f"--window-size={int(width)},{int(height)}",
            f"--virtual-time-budget={int(budget_ms)}",
            uri,
        ]
        try:
            done = subprocess.run(cmd, capture_output=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            raise ViewerError(f"chromium --screenshot of {uri} took longer than {timeout} s") from None
    if done.returncode != 0 or not out.is_file():
        tail = done.stderr.decode("utf-8", "replace")[-400:]
        raise ViewerError(f"chromium --screenshot of {uri} failed (exit {done.returncode}): {tail}")
    return out
