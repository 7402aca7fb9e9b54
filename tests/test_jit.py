"""arc_pin/_jit.py: the compiled primitives equal their NumPy definitions (run inside compiled code)."""

import gc

import numpy as np
import pytest

from arc_pin._jit import NUMBA, absmatvec, clip, dot, jit, matvec, rmatvec, view2d

needs_numba = pytest.mark.skipif(not NUMBA, reason="numba not installed or ARC_PIN_NO_NUMBA set")


@jit
def _cut(a, o, rows, cols):
    return view2d(a[o : o + rows * cols], rows, cols)


@jit
def _products(A, x, y, lo, hi):
    return (
        matvec(A, x, np.empty(A.shape[0])),
        rmatvec(A, y, np.empty(A.shape[1])),
        absmatvec(A, x, np.empty(A.shape[0])),
        dot(x, x),
        clip(x, lo, hi, np.empty(x.shape[0])),
    )


@needs_numba
def test_view2d_is_the_reshape_view_of_the_same_memory():
    a = np.arange(40.0)
    M = _cut(a, 4, 5, 6)
    np.testing.assert_array_equal(M, a[4:34].reshape(5, 6))
    assert M.flags.c_contiguous and np.shares_memory(M, a)
    a[4 + 6 * 2 + 3] = -1.0  # a write to the flat array shows in the view
    assert M[2, 3] == -1.0
    del a
    gc.collect()
    assert M[4, 5] == 33.0  # the view keeps the memory alive
    ro = np.arange(12.0)
    ro.setflags(write=False)
    assert not _cut(ro, 0, 3, 4).flags.writeable  # read-only stays read-only
    assert _cut(np.arange(6.0), 0, 0, 6).shape == (0, 6)


@needs_numba
def test_products_and_clip_equal_numpy():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((7, 70))
    x, y = rng.standard_normal(70), rng.standard_normal(7)
    lo, hi = -0.5 * np.ones(70), 0.5 * np.ones(70)
    got = _products(A, x, y, lo, hi)
    want = (A @ x, A.T @ y, np.abs(A) @ x, float(x @ x), np.clip(x, lo, hi))
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=1e-13, atol=1e-13)
