r"""The one place for boundary checks: vectors, gains, finiteness, the mass matrix, effort limits.

Every module that takes a user's array validates it here, so the same mistake gives the same named
error everywhere (:mod:`arc_pin.errors`):

- a wrong shape is a :class:`~arc_pin.errors.ShapeError` (or the ``error`` class the caller passes,
  e.g. :class:`~arc_pin.errors.GainError` for a gain);
- a NaN or an infinity is **always** a :class:`~arc_pin.errors.NonFiniteError` (a ``ValueError``),
  whatever the shape error class is;
- a gain that is not symmetric positive (semi-)definite is a :class:`~arc_pin.errors.GainError`.

The helpers return float64 arrays and do not copy an input that already is one (callers that keep
the array copy it themselves).
"""

from __future__ import annotations

import numpy as np

from arc_pin.errors import GainError, NonFiniteError, ShapeError

__all__ = ["as_vector", "as_gain_matrix", "finite", "symmetric", "effort_limits"]


def as_vector(x, n: int, name: str, *, error: type[Exception] = ShapeError) -> np.ndarray:
    """``x`` as a finite float vector of shape ``(n,)``; a scalar is accepted when ``n == 1``.

    Args:
        x: array-like.
        n: the expected length.
        name: what ``x`` is, for the message (e.g. ``"q"``).
        error: the exception class of a wrong shape (default :class:`ShapeError`).

    Raises:
        error: ``x`` does not have shape ``(n,)`` (nor is a scalar with ``n == 1``).
        NonFiniteError: an entry is NaN or infinite.
    """
    a = x if type(x) is np.ndarray and x.dtype == np.float64 else np.asarray(x, dtype=float)
    if a.shape != (n,):
        if a.ndim == 0 and n == 1:
            a = a.reshape(1)
        else:
            raise error(f"{name} must have shape ({n},); got {a.shape}")
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name} must be finite; got {a}")
    return a


def finite(name: str, x) -> np.ndarray:
    """``x`` as a float array (any shape) whose entries are all finite.

    Raises:
        NonFiniteError: an entry is NaN or infinite.
    """
    a = x if type(x) is np.ndarray and x.dtype == np.float64 else np.asarray(x, dtype=float)
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name} must be finite; got {a}")
    return a


def as_gain_matrix(name: str, value, n: int, *, allow_zero: bool = False) -> np.ndarray:
    """A symmetric positive (semi-)definite (n, n) gain from a scalar, a diagonal (n,) or a matrix.

    Raises:
        GainError: wrong shape, non-finite, not symmetric, or not positive definite (semi-definite
            when ``allow_zero``).
    """
    a = np.asarray(value, dtype=float)
    shape_msg = f"{name} must be a scalar, a diagonal of length {n} or an ({n},{n}) matrix"
    if a.ndim == 0:
        a = float(a) * np.eye(n)
    elif a.ndim == 1:
        if a.shape != (n,):
            raise GainError(f"{shape_msg}; got shape {a.shape}")
        a = np.diag(a)
    if a.shape != (n, n):
        raise GainError(f"{shape_msg}; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise GainError(f"{name} must be finite; got {a}")
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12):
        raise GainError(f"{name} must be symmetric; got {a}")
    lam = np.linalg.eigvalsh(0.5 * (a + a.T)).min() if n else 1.0
    if (lam < 0) if allow_zero else (lam <= 0):
        kind = "positive semi-definite" if allow_zero else "positive definite"
        raise GainError(f"{name} must be {kind}; smallest eigenvalue is {lam}")
    return a


def symmetric(M: np.ndarray) -> np.ndarray:
    r"""The symmetric joint-space inertia matrix from the upper triangle of ``M``.

    ``pin.crba`` fills only the upper triangle of :math:`M(q)`; this returns the full symmetric
    matrix :math:`\operatorname{triu}(M) + \operatorname{triu}(M, 1)^T` (a new array). The lower
    triangle of the input is ignored (it may hold stale values).
    """
    return np.triu(M) + np.triu(M, 1).T


def effort_limits(raw) -> np.ndarray:
    r"""Effort limits [N·m or N]: a limit :math:`\le 0` or non-finite means :math:`\infty` (URDF).

    A URDF ``<limit effort="0">`` (or a missing one) means "no limit", not "no torque".
    Returns a new float array of the shape of ``raw``.
    """
    lim = np.array(raw, dtype=float)
    return np.where(np.isfinite(lim) & (lim > 0), lim, np.inf)
