"""The chapter-8 boundary checks: several vectors at once, scalar and diagonal gains."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.checks import as_gain_matrix, as_vector, as_vectors, gain_diagonal, gain_scalar
from arc_pin.errors import GainError, NonFiniteError, ShapeError


def test_vectors():
    q, lam = as_vectors(([1, 2], 2, "q"), (-3.0, 1, "lambda"))
    assert q.tolist() == [1.0, 2.0] and lam.tolist() == [-3.0]
    with pytest.raises(ShapeError, match="q"):
        as_vectors(([1, 2, 3], 2, "q"))
    with pytest.raises(NonFiniteError, match="lambda"):
        as_vector([np.nan], 1, "lambda")


def test_scalar_gain():
    assert gain_scalar("D1", 20) == 20.0
    assert gain_scalar("delta", 0.0, strict=False) == 0.0
    for bad in (0.0, -1.0, np.inf, [1.0, 2.0]):
        with pytest.raises(GainError, match="D1"):
            gain_scalar("D1", bad)


def test_diagonal_gain():
    np.testing.assert_array_equal(gain_diagonal("K_f", 2.0, 3), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(gain_diagonal("K_f", [1.0, 2.0], 2), [1.0, 2.0])
    assert gain_diagonal("K_f", 1.0, 0).shape == (0,)
    assert gain_diagonal("G_f", [0.0, 1.0], 2, strict=False).tolist() == [0.0, 1.0]
    for bad in ([1.0, 2.0, 3.0], [1.0, 0.0], [1.0, np.nan]):
        with pytest.raises(GainError, match="K_f"):
            gain_diagonal("K_f", bad, 2)


def test_gain_matrix_is_the_package_check():
    np.testing.assert_array_equal(as_gain_matrix("K", 2.0, 2), 2.0 * np.eye(2))
    with pytest.raises(GainError):
        as_gain_matrix("K", [[1.0, 2.0], [0.0, 1.0]], 2)  # not symmetric
