"""Where the bundled robots are: ``arc_pin/_urdf`` when installed, ``urdf/`` in a source checkout."""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent


def bundled_urdf_dir() -> Path:
    """The folder of the bundled URDF robots (installed copy first, then the checkout's ``urdf/``)."""
    installed = _PKG / "_urdf"
    if installed.is_dir():
        return installed
    return _PKG.parent / "urdf"
