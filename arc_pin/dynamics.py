r"""Regressors of the robot dynamics: Slotine–Li form from Pinocchio's standard regressor.

Pinocchio's dynamic parameters are 10 per moving body, in Pinocchio's order
``(m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)`` with the rotational inertia about
the joint frame's origin (``pin.Inertia.toDynamicParameters``). Stacking them gives
:math:`\pi \in \mathbb{R}^{10 n_b}`, and ``pin.computeJointTorqueRegressor`` returns
:math:`Y(q, v, a)` with

.. math::

    Y(q, v, a)\,\pi = M(q) a + C(q, v) v + G(q)

(armature not included, unlike ``pin.rnea``). Adaptive robust control (Yao 1996, (7.1)-(7.2),
(7.23)) needs the regressor of :math:`M(q)\ddot q_r + C(q, \dot q)\dot q_r + G(q)` for a reference
:math:`(\dot q_r, \ddot q_r)` different from :math:`(\dot q, \ddot q)`; :func:`slotine_li_regressor`
builds it from two standard regressor calls.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from arc_pin.errors import NonFiniteError, ShapeError

__all__ = [
    "check_state",
    "clear_cache",
    "coriolis_matrix",
    "dynamic_parameters",
    "full_regressor",
    "gravity",
    "mass_matrix",
    "n_phi",
    "slotine_li_regressor",
]


def n_phi(model: pin.Model) -> int:
    """Length of the full parameter vector φ: ``10 * nb + 3 * nv`` (links, armature, viscous, Coulomb)."""
    return 10 * (model.njoints - 1) + 3 * model.nv


def dynamic_parameters(model: pin.Model) -> np.ndarray:
    r"""The full parameter vector φ of ``model`` (see ``docs/CONTRACTS.md``).

    .. math::

        \phi = [\pi_1, \dots, \pi_{n_b}, J_a, F_v, F_c]

    with :math:`\pi_i` Pinocchio's 10 dynamic parameters of body ``i`` [kg, kg·m, kg·m²],
    armature :math:`J_a` [kg·m²], viscous :math:`F_v` [N·m·s/rad] and Coulomb :math:`F_c` [N·m].
    """
    nb = model.njoints - 1
    parts = [np.asarray(model.inertias[i].toDynamicParameters()).ravel() for i in range(1, nb + 1)]
    parts += [
        np.asarray(model.armature, float),
        np.asarray(model.damping, float),
        np.asarray(model.friction, float),
    ]
    return np.concatenate(parts)


_NAMES = ("q", "dq", "dqr", "ddqr")


def _as_vector(x, n: int, name: str) -> np.ndarray:
    a = x if type(x) is np.ndarray and x.dtype == np.float64 else np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ShapeError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def check_state(model: pin.Model, q, dq, dqr, ddqr) -> tuple[np.ndarray, ...]:
    """Validate shapes and finiteness of a state/reference tuple; return float arrays.

    Raises:
        ShapeError: a vector does not have shape (nq,) or (nv,).
        NonFiniteError: a vector contains NaN or infinity.
    """
    nv = model.nv
    out = (
        _as_vector(q, model.nq, "q"),
        _as_vector(dq, nv, "dq"),
        _as_vector(dqr, nv, "dqr"),
        _as_vector(ddqr, nv, "ddqr"),
    )
    # one cheap test (a NaN or inf makes the sum of squares non-finite); the exact per-vector test
    # only when it fails (non-finite input, or finite but huge values that overflow the squares)
    if not math.isfinite(out[0].dot(out[0]) + out[1].dot(out[1]) + out[2].dot(out[2]) + out[3].dot(out[3])):
        for name, a in zip(_NAMES, out, strict=True):
            if not np.isfinite(a).all():
                raise NonFiniteError(f"{name} must be finite, got {a}")
    return out


_CACHE_ATTR = "_arc_pin_gravity_free"
_torque_regressor = pin.computeJointTorqueRegressor


def _gravity_free(model: pin.Model) -> tuple:
    """A gravity-free copy of ``model`` and its helpers, cached on the model.

    The entry is (model copy, its Data, zeros (nv,), halves (nv,), the optional compiled
    polarization or None, and its two (nv,) buffers).

    A torque regressor depends on the kinematics only (not on the inertias), so the copy stays valid
    while the joint placements and joint types of ``model`` are not edited in place.
    """
    try:
        return getattr(model, _CACHE_ATTR)
    except AttributeError:
        pass
    m0 = model.copy()
    m0.gravity = pin.Motion.Zero()
    zeros = np.zeros(model.nv)
    zeros.setflags(write=False)
    halves = np.full(model.nv, 0.5)  # array * array is cheaper than array * Python float in numpy
    halves.setflags(write=False)
    entry = (m0, m0.createData(), zeros, halves, _polarizer(), np.zeros(model.nv), np.zeros(model.nv))
    setattr(model, _CACHE_ATTR, entry)
    return entry


def _polarizer():
    """The compiled polarization (u, w) of the optional numba kernels, or None (NumPy expressions).

    None when numba is not installed or ``ARC_PIN_NO_NUMBA`` is set (read when a model's cache entry
    is made). Saves two of the three small NumPy operations per call (≈ 0.4 µs).
    """
    import os

    if os.environ.get("ARC_PIN_NO_NUMBA", "").strip() not in ("", "0"):
        return None
    try:
        from arc_pin.control._kernels import polarize
    except ImportError:
        return None
    return polarize


def clear_cache(model: pin.Model) -> None:
    """Forget the cached gravity-free copy of ``model`` (call after editing its kinematics in place)."""
    if hasattr(model, _CACHE_ATTR):
        delattr(model, _CACHE_ATTR)


def slotine_li_regressor(
    model: pin.Model, data: pin.Data, q, dq, dqr, ddqr, *, check: bool = True
) -> np.ndarray:
    r"""Slotine–Li regressor :math:`Y(q, \dot q, \dot q_r, \ddot q_r)`, shape ``(nv, 10 nb)``.

    .. math::

        Y(q, \dot q, \dot q_r, \ddot q_r)\,\pi
            = M(q)\ddot q_r + C(q, \dot q)\dot q_r + G(q)

    with :math:`C` the matrix of ``pin.computeCoriolisMatrix`` (:math:`\dot M - 2C` skew-symmetric),
    the form used by the ARC laws of Yao (1996), (7.23) and (7.80), armature excluded (see
    :func:`full_regressor`).

    Derivation (two standard regressor calls). Write Pinocchio's regressor as
    :math:`Y(q, v, a) = Y_a(q)\,a + Y_c(q, v) + Y_g(q)` where :math:`Y_c(q, v)\pi = C(q, v) v` is a
    quadratic form in :math:`v`. Pinocchio's :math:`C` is the Christoffel-consistent one: its
    bilinear map is symmetric, :math:`C(q, v) w = C(q, w) v` (checked in ``tests/test_dynamics.py``;
    it holds for chains of 1-DoF joints, the arms arc_pin targets; for free-flyer or spherical joints
    Pinocchio's C is *not* symmetric and this function then returns the regressor of the symmetric
    Christoffel C, not of ``computeCoriolisMatrix``). A symmetric bilinear form is recovered from its
    quadratic form by polarization:

    .. math::

        C(q, \dot q)\dot q_r = \tfrac14\big[c(\dot q + \dot q_r) - c(\dot q - \dot q_r)\big]
            = c(u) - c(w),\quad u = \tfrac12(\dot q + \dot q_r),\; w = \tfrac12(\dot q - \dot q_r),

    using :math:`c(2u) = 4 c(u)`. Hence, with :math:`Y^0` the regressor of the same model with
    gravity switched off,

    .. math::

        Y(q, \dot q, \dot q_r, \ddot q_r) = Y(q, u, \ddot q_r) - Y^0(q, w, 0).

    For :math:`\dot q_r = \dot q` this is :math:`Y(q, \dot q, \ddot q_r)` exactly (w = 0).
    The gravity-free model :math:`Y^0` uses is a copy of ``model`` cached on the model object (a
    regressor depends on the kinematics only); after editing a model's joint placements in place
    call :func:`clear_cache`. Not thread-safe for one model shared between threads.

    Args:
        model: the Pinocchio model (only its kinematics and gravity are used).
        data: a ``pin.Data`` of ``model`` (overwritten).
        q: configuration (nq,) [rad].
        dq: joint velocity (nv,) [rad/s] (the argument of :math:`C`).
        dqr: reference velocity (nv,) [rad/s].
        ddqr: reference acceleration (nv,) [rad/s²].
        check: validate shapes and finiteness (``False`` skips it in hot loops).

    Returns:
        ``(nv, 10 * nb)`` array in Pinocchio's column order.
    """
    if check:
        q, dq, dqr, ddqr = check_state(model, q, dq, dqr, ddqr)
    try:
        m0, d0, zeros, halves, pol, u, w = getattr(model, _CACHE_ATTR)
    except AttributeError:
        m0, d0, zeros, halves, pol, u, w = _gravity_free(model)
    if pol is not None:
        try:
            pol(dq, dqr, u, w)  # u = (dq + dqr) / 2, w = u - dqr, into the cached buffers
        except TypeError:  # not float64 C-contiguous vectors: the NumPy expressions
            pol = None
        else:
            Y = _torque_regressor(model, data, q, u, ddqr)
            Y -= _torque_regressor(m0, d0, q, w, zeros)
            return Y
    u = dq + dqr
    u *= halves
    Y = _torque_regressor(model, data, q, u, ddqr)
    u -= dqr  # now w = (dq - dqr) / 2
    Y -= _torque_regressor(m0, d0, q, u, zeros)
    return Y


def full_regressor(
    model: pin.Model, data: pin.Data, q, dq, dqr, ddqr, out: np.ndarray | None = None, *, check: bool = True
) -> np.ndarray:
    r"""Full regressor :math:`W`, shape ``(nv, 10 nb + 3 nv)``, with armature and friction columns.

    .. math::

        W\,\phi = M(q)\ddot q_r + C(q, \dot q)\dot q_r + G(q)
            + J_a \odot \ddot q_r + F_v \odot \dot q + F_c \odot \operatorname{sign}(\dot q),
        \quad W = [Y_{SL},\ \operatorname{diag}(\ddot q_r),\ \operatorname{diag}(\dot q),\
                   \operatorname{diag}(\operatorname{sign}\dot q)]

    for :math:`\phi` of :func:`dynamic_parameters`. ``pin.rnea`` adds the armature term
    :math:`J_a \odot \ddot q` (and ``pin.crba`` adds :math:`J_a` to the diagonal of :math:`M`), so
    :math:`W(q, \dot q, \dot q, \ddot q)\phi` equals ``rnea(q, dq, ddq)`` plus friction. Friction
    is evaluated at the *actual* velocity argument ``dq`` with the exact sign (sign(0) = 0).

    Args:
        model: the Pinocchio model.
        data: a ``pin.Data`` of ``model`` (overwritten).
        q: configuration (nq,) [rad].
        dq: joint velocity (nv,) [rad/s] (argument of C and of the friction).
        dqr: reference velocity (nv,) [rad/s].
        ddqr: reference acceleration (nv,) [rad/s²].
        out: optional ``(nv, 10 nb + 3 nv)`` buffer, filled in place and returned (its friction
            and armature blocks must be zero off the diagonal, as a buffer returned before is).
        check: validate shapes and finiteness.
    """
    if check:
        q, dq, dqr, ddqr = check_state(model, q, dq, dqr, ddqr)
    nv = model.nv
    k = 10 * (model.njoints - 1)
    ncols = k + 3 * nv
    if out is None:
        out = np.zeros((nv, ncols))
    elif out.shape != (nv, ncols) or not out.flags.c_contiguous:
        raise ShapeError(f"out must be a C-contiguous array of shape ({nv}, {ncols}), got {out.shape}")
    out[:, :k] = slotine_li_regressor(model, data, q, dq, dqr, ddqr, check=False)
    flat = out.reshape(-1)  # a view (C-contiguous): the diagonals of the three blocks are strided views
    step = ncols + 1
    flat[k : k + nv * step : step] = ddqr
    flat[k + nv : k + nv + nv * step : step] = dq
    flat[k + 2 * nv : k + 2 * nv + nv * step : step] = np.sign(dq)
    return out


def mass_matrix(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """Joint-space inertia matrix :math:`M(q)` (nv, nv) [kg·m²], armature included, symmetric."""
    M = pin.crba(model, data, np.asarray(q, float))
    return np.triu(M) + np.triu(M, 1).T


def coriolis_matrix(model: pin.Model, data: pin.Data, q, dq) -> np.ndarray:
    r"""Coriolis matrix :math:`C(q, \dot q)` (nv, nv) of ``pin.computeCoriolisMatrix`` (Ṁ − 2C skew)."""
    return np.array(pin.computeCoriolisMatrix(model, data, np.asarray(q, float), np.asarray(dq, float)))


def gravity(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """Generalized gravity :math:`G(q)` (nv,) [N·m]."""
    return np.array(pin.computeGeneralizedGravity(model, data, np.asarray(q, float)))
