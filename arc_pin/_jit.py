r"""One switch for the optional numba compilation: :func:`jit`.

The per-step arithmetic of the chapter-7 law (and the regressor's column map) is written once, as
plain NumPy functions of arrays and floats. :func:`jit` compiles such a function with
``numba.njit(cache=True)`` when numba is importable (the ``fast`` extra) and the environment
variable ``ARC_PIN_NO_NUMBA`` is unset, empty or ``0``; otherwise it returns the function
unchanged. The compiled path is therefore the *same source*, never a hand-kept twin; a compiled
function keeps its Python original as ``fn.py_func`` (the tests run both and compare).

Six primitives, :func:`view2d` (a flat array seen as a matrix), :func:`matvec` (:math:`Ax`),
:func:`rmatvec` (:math:`A^Tx`), :func:`absmatvec` (:math:`|A|x`), :func:`dot` (:math:`a^Tb`) and
:func:`clip`, are what the law's functions use for views, products and clips: in Python they are
NumPy's operations; in compiled code numba uses their registered implementations
(``numba.extending.overload``, the mechanism by which numba itself implements NumPy functions),
because for the 2–70-element arrays of an arm a plain loop is several times faster than numba's
call into BLAS and needs no temporary (and the view skips numba's general ``reshape``).
Sums are accumulated in another order than BLAS's, so the two paths agree to rounding
(``tests/control/test_law.py``).

``ARC_PIN_NO_NUMBA`` is read once, when :mod:`arc_pin` modules are first imported (set it before
``import arc_pin``; a subprocess is the way to compare both paths in one test run).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

__all__ = ["jit", "NUMBA", "compiled_entry", "matvec", "rmatvec", "absmatvec", "dot", "clip", "view2d"]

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

#: the modules whose functions are compiled; they call each other, and numba's on-disk cache of a
#: function is invalidated only by a change of its *own* file, so a change in any of them clears
#: the cached machine code of all of them (see :func:`_refresh_cache`)
_JIT_MODULES = (
    "_jit.py",
    "dynamics.py",
    "parameters/layout.py",
    "control/projection.py",
    "control/robust.py",
    "control/gains.py",
    "control/sliding.py",
    "control/law.py",
    "simulation/integrators.py",
    "simulation/plants/pinocchio.py",
    "simulation/sensors.py",
)


def _refresh_cache() -> None:
    """Delete numba's cache files of :data:`_JIT_MODULES` when any of their sources changed."""
    root = Path(__file__).parent
    try:
        digest = hashlib.sha256(b"".join((root / m).read_bytes() for m in _JIT_MODULES)).hexdigest()
        stamp = root / "__pycache__" / "arc_pin_jit.stamp"
        if stamp.exists() and stamp.read_text() == digest:
            return
        for m in _JIT_MODULES:
            path = root / m
            for f in (path.parent / "__pycache__").glob(f"{path.stem}.*.nb[ci]"):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
        tmp.write_text(digest)
        os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba then caches elsewhere (or not at all)
        pass


if _NB is not None:
    _refresh_cache()

#: True when :func:`jit` compiles (numba importable and ``ARC_PIN_NO_NUMBA`` unset).
NUMBA = _NB is not None


def jit(fn: F) -> F:
    """``numba.njit(cache=True, nogil=True)(fn)`` when :data:`NUMBA`, else ``fn`` itself."""
    if _NB is None:
        return fn
    return _NB.njit(cache=True, nogil=True)(fn)


def matvec(A, x, out):
    """``out`` :math:`= A x` (2-D ``A``, 1-D ``x`` and ``out``, not aliasing ``x``); returns ``out``."""
    return np.matmul(A, x, out=out)


def rmatvec(A, x, out):
    """``out`` :math:`= A^T x` (2-D ``A``, 1-D ``x`` and ``out``, not aliasing ``x``); returns ``out``."""
    return np.matmul(A.T, x, out=out)


def clip(x, lo, hi, out):
    r"""``out`` :math:`= \min(\max(x, lo), hi)` elementwise (1-D; ``out`` may be ``x``); returns ``out``."""
    np.maximum(x, lo, out=out)
    return np.minimum(out, hi, out=out)


def absmatvec(A, x, out):
    r"""``out`` :math:`= |A| x` (elementwise absolute value of ``A``); returns ``out``."""
    return np.matmul(np.abs(A), x, out=out)


def dot(a, b):
    """:math:`a^T b` of two 1-D arrays (a float)."""
    return float(a @ b)


def view2d(a, rows, cols):
    """The 1-D array ``a`` of ``rows * cols`` elements seen as a (rows, cols) matrix (no copy).

    Python: ``a.reshape``. Compiled: the same C-contiguous view built directly (numba's ``reshape``
    calls a general helper that costs about 20-35 ns, paid for every matrix cut from a flat array in
    every control period; a strided view of unknown layout would make the loops over it slower).
    """
    return a.reshape((rows, cols))


if _NB is not None:
    from numba.extending import overload

    _FAST: Any = {"fastmath": {"reassoc"}}  # sums may be reassociated (vectorized); NaN/inf kept

    @overload(matvec, jit_options=_FAST)
    def _matvec(A, x, out):
        def impl(A, x, out):
            n, m = A.shape
            for i in range(n):
                s = 0.0
                for j in range(m):
                    s += A[i, j] * x[j]
                out[i] = s
            return out

        return impl

    @overload(rmatvec, jit_options=_FAST)
    def _rmatvec(A, x, out):
        def impl(A, x, out):
            n, m = A.shape
            out[:] = 0.0
            for i in range(n):
                xi = x[i]
                for j in range(m):
                    out[j] += A[i, j] * xi
            return out

        return impl

    @overload(absmatvec, jit_options=_FAST)
    def _absmatvec(A, x, out):
        def impl(A, x, out):
            n, m = A.shape
            for i in range(n):
                s = 0.0
                for j in range(m):
                    s += abs(A[i, j]) * x[j]
                out[i] = s
            return out

        return impl

    @overload(clip, jit_options=_FAST)
    def _clip(x, lo, hi, out):
        def impl(x, lo, hi, out):
            for i in range(x.shape[0]):
                v = x[i]
                if v < lo[i]:
                    v = lo[i]
                if v > hi[i]:
                    v = hi[i]
                out[i] = v
            return out

        return impl

    from numba.core import cgutils, types
    from numba.extending import intrinsic
    from numba.np.arrayobj import make_array, populate_array

    @intrinsic
    def _c_view2d(typingctx, a, rows, cols):
        """A C-contiguous (rows, cols) view of the 1-D C-contiguous ``a`` (same data and meminfo).

        What ``a.reshape((rows, cols))`` returns for such an ``a``, without the call into numba's
        general no-copy reshape helper; the caller guarantees ``rows * cols == a.size``.
        """
        if not isinstance(a, types.Array) or a.ndim != 1 or a.layout != "C":
            return None
        ret = types.Array(a.dtype, 2, "C", readonly=not a.mutable)

        def codegen(context, builder, sig, args):
            arr = make_array(sig.args[0])(context, builder, args[0])
            out = make_array(ret)(context, builder)
            r = context.cast(builder, args[1], sig.args[1], types.intp)
            c = context.cast(builder, args[2], sig.args[2], types.intp)
            size = arr.itemsize
            populate_array(
                out,
                data=arr.data,
                shape=cgutils.pack_array(builder, [r, c]),
                strides=cgutils.pack_array(builder, [builder.mul(c, size), size]),
                itemsize=size,
                meminfo=arr.meminfo,
                parent=arr.parent,
            )
            res = out._getvalue()
            context.nrt.incref(builder, ret, res)  # a new reference to the same memory
            return res

        return ret(a, rows, cols), codegen

    @overload(view2d)
    def _view2d(a, rows, cols):
        if isinstance(a, types.Array) and a.layout == "C":
            return lambda a, rows, cols: _c_view2d(a, rows, cols)
        return lambda a, rows, cols: a.reshape((rows, cols))

    @overload(dot, jit_options=_FAST)
    def _dot(a, b):
        def impl(a, b):
            s = 0.0
            for i in range(a.shape[0]):
                s += a[i] * b[i]
            return s

        return impl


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
