"""Boundary checks of the chapter-8 modules: what chapter 8 adds to :mod:`arc_pin._checks`.

Vectors (:func:`~arc_pin._checks.as_vector`) and symmetric positive-definite gain matrices
(:func:`~arc_pin._checks.as_gain_matrix`) are the package's one checks module, re-exported here;
this module adds several vectors at once, scalar gains of the single contact direction
(:math:`m = 1`) and diagonal gains of the :math:`m` force channels.
"""

from __future__ import annotations

import math

import numpy as np

from arc_pin._checks import as_gain_matrix, as_vector
from arc_pin.errors import GainError

__all__ = ["as_vector", "as_vectors", "gain_scalar", "gain_diagonal", "as_gain_matrix"]


def as_vectors(*items) -> list[np.ndarray]:
    """:func:`as_vector` of every ``(x, n, what)`` triple, in order."""
    return [as_vector(x, n, what) for x, n, what in items]


def gain_scalar(name: str, v, *, strict: bool = True) -> float:
    """A scalar gain of the single contact direction (m = 1): finite and > 0 (>= 0 if not ``strict``).

    Raises:
        GainError: if ``v`` has more than one entry, is not finite or has the wrong sign.
    """
    a = np.asarray(v, dtype=float)
    if a.size != 1:
        raise GainError(f"{name} must be a scalar (m = 1 contact direction); got shape {a.shape}")
    x = float(a.reshape(-1)[0])
    if not math.isfinite(x) or (x <= 0 if strict else x < 0):
        raise GainError(f"{name} must be finite and {'>' if strict else '>='} 0; got {x}")
    return x


def gain_diagonal(name: str, v, m: int, *, strict: bool = True) -> np.ndarray:
    """A diagonal gain, scalar or ``(m,)``, as an ``(m,)`` array: finite and > 0 (>= 0 if not ``strict``).

    Raises:
        GainError: if ``v`` does not broadcast to ``(m,)``, is not finite or has the wrong sign.
    """
    if m == 0:
        return np.zeros(0)
    try:
        a = np.broadcast_to(np.asarray(v, dtype=float), (m,)).copy()
    except ValueError:
        raise GainError(
            f"{name} must be a scalar or a diagonal of shape ({m},); got shape {np.shape(v)}"
        ) from None
    if not np.all(np.isfinite(a)) or np.any(a <= 0 if strict else a < 0):
        sign = ">" if strict else ">="
        raise GainError(f"{name} must be finite and {sign} 0 (scalar or ({m},)); got {v}")
    return a
