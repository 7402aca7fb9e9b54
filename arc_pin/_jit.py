r"""One switch for the optional numba compilation: :func:`jit`.

The per-step arithmetic of the chapter-7 law (and the regressor's column map) is written once, as
plain NumPy functions of arrays and floats. :func:`jit` compiles such a function with
``numba.njit(cache=True)`` when numba is importable (the ``fast`` extra) and the environment
variable ``ARC_PIN_NO_NUMBA`` is unset, empty or ``0``; otherwise it returns the function
unchanged. The compiled path is therefore the *same source*, never a hand-kept twin; a compiled
function keeps its Python original as ``fn.py_func`` (the tests run both and compare).

``ARC_PIN_NO_NUMBA`` is read once, when :mod:`arc_pin` modules are first imported (set it before
``import arc_pin``; a subprocess is the way to compare both paths in one test run).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TypeVar

__all__ = ["jit", "NUMBA", "compiled_entry"]

F = TypeVar("F", bound=Callable)


def _numba():
    if os.environ.get("ARC_PIN_NO_NUMBA", "").strip() not in ("", "0"):
        return None
    try:
        import numba
    except ImportError:  # the optional "fast" extra is not installed
        return None
    return numba


_NB = _numba()

#: True when :func:`jit` compiles (numba importable and ``ARC_PIN_NO_NUMBA`` unset).
NUMBA = _NB is not None


def jit(fn: F) -> F:
    """``numba.njit(cache=True, nogil=True)(fn)`` when :data:`NUMBA`, else ``fn`` itself."""
    if _NB is None:
        return fn
    return _NB.njit(cache=True, nogil=True)(fn)


def compiled_entry(fn: Callable, *args) -> Callable:
    """``fn`` compiled for the types of ``args`` (run once on them), as its direct entry point.

    Calling the entry point skips the dispatcher's type resolution (about 0.15 µs a call); the
    caller must then pass arguments of exactly these types. Without numba (or if numba's
    internals differ) ``fn`` itself is returned. ``args`` must be scratch copies: ``fn`` runs.
    """
    fn(*args)
    if _NB is None or not hasattr(fn, "overloads"):
        return fn
    try:
        return fn.overloads[tuple(_NB.typeof(a) for a in args)].entry_point
    except (AttributeError, KeyError, TypeError):
        return fn
