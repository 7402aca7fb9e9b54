"""Boundary checks shared by the chapter-8 modules: vectors and scalar/diagonal gains.

Symmetric positive-definite gain matrices use :func:`arc_pin.control.controller.as_gain_matrix`
(re-exported here); this module adds what chapter 8 needs besides: state/measurement vectors of a
given length, scalar gains of the single contact direction (:math:`m = 1`) and diagonal gains of
the :math:`m` force channels.
"""

from __future__ import annotations

import math

import numpy as np

from arc_pin.control.controller import as_gain_matrix
from arc_pin.errors import GainError, NonFiniteError, ShapeError

__all__ = ["as_vector", "as_vectors", "gain_scalar", "gain_diagonal", "as_gain_matrix"]


def as_vector(x, n: int, what: str) -> np.ndarray:
    """``x`` as a finite float vector of shape ``(n,)`` (a scalar is accepted for ``n = 1``).

    Raises:
        ShapeError: if ``x`` is not of shape ``(n,)``.
        NonFiniteError: if an entry is NaN or infinite.
    """
    a = np.asarray(x, dtype=float).reshape(-1) if np.ndim(x) <= 1 else np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ShapeError(f"{what} must have shape ({n},); got {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} must be finite; got {a}")
    return a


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
