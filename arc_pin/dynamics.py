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

import numpy as np
import pinocchio as pin

from arc_pin._checks import as_vector, symmetric
from arc_pin._jit import jit
from arc_pin.errors import ShapeError

__all__ = [
    "check_state",
    "clear_cache",
    "coriolis_matrix",
    "dynamic_parameters",
    "full_regressor",
    "gravity",
    "gravity_free_model",
    "SlotineLiRegressor",
    "mass_matrix",
    "n_phi",
    "polarize",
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


def check_data(model: pin.Model, data) -> None:
    """Refuse a ``data`` that is not a ``pin.Data`` of ``model`` (Pinocchio would fail in C++).

    Raises:
        ShapeError: ``data`` is not a ``pin.Data``, or ``model.check(data)`` fails (another model's Data).
    """
    if not isinstance(data, pin.Data) or not model.check(data):
        got = f"a {type(data).__name__}" if not isinstance(data, pin.Data) else "another model's Data"
        raise ShapeError(f"data must be a pin.Data of this model (model.createData()); got {got}")


def check_state(model: pin.Model, q, dq, dqr, ddqr) -> tuple[np.ndarray, ...]:
    """Validate shapes and finiteness of a state/reference tuple; return float arrays.

    Raises:
        ShapeError: a vector does not have shape (nq,) or (nv,).
        NonFiniteError: a vector contains NaN or infinity.
    """
    nq, nv = model.nq, model.nv
    sizes = (nq, nv, nv, nv)
    return tuple(as_vector(x, m, k) for x, m, k in zip((q, dq, dqr, ddqr), sizes, _NAMES, strict=True))


# --- the gravity-free copy: immutable, shared; its Data and buffers: per caller's Data ----------
_MODEL0_ATTR = "_arc_pin_gravity_free"  # on a pin.Model: its gravity-free copy (never mutated)
_DATA0_ATTR = "_arc_pin_gravity_free_data"  # on a pin.Data: (model0, data0 of model0, u, w)
_torque_regressor = pin.computeJointTorqueRegressor


@jit
def polarize(dq, dqr, u, w):
    r"""The polarization of :func:`slotine_li_regressor`, written into ``u`` and ``w`` (nv,).

    :math:`u = \tfrac12(\dot q + \dot q_r)`, :math:`w = u - \dot q_r = \tfrac12(\dot q - \dot q_r)`.
    One compiled call when numba is installed (three NumPy operations otherwise); the chapter-7
    step (:func:`arc_pin.control.law.reference`) calls the same function.
    """
    np.add(dq, dqr, u)
    np.multiply(u, 0.5, u)
    np.subtract(u, dqr, w)


def gravity_free_model(model: pin.Model) -> pin.Model:
    """A copy of ``model`` with gravity switched off, made once and cached on ``model``.

    The copy is never modified after it is made, so threads may share it (Pinocchio's functions take
    the model by const reference); every user pairs it with its own ``pin.Data``. A torque regressor
    depends on the kinematics only, so the copy stays valid while the joint placements and joint
    types of ``model`` are not edited in place (then call :func:`clear_cache`).
    """
    try:
        return getattr(model, _MODEL0_ATTR)
    except AttributeError:
        pass
    m0 = model.copy()
    m0.gravity = pin.Motion.Zero()
    setattr(model, _MODEL0_ATTR, m0)
    return m0


def _companion(model: pin.Model, data: pin.Data) -> tuple:
    """(model0, data0, u, w, zeros) for ``data``: the gravity-free Data and buffers live on the caller's Data.

    Pinocchio's contract is one ``pin.Data`` per thread; keeping the mutable companions on it (not on
    the shared model) makes :func:`slotine_li_regressor` safe under that same contract.
    """
    m0 = gravity_free_model(model)
    entry = getattr(data, _DATA0_ATTR, None)
    if entry is None or entry[0] is not m0:
        zeros = np.zeros(model.nv)
        zeros.setflags(write=False)
        entry = (m0, m0.createData(), np.zeros(model.nv), np.zeros(model.nv), zeros)
        setattr(data, _DATA0_ATTR, entry)
    return entry


def clear_cache(model: pin.Model) -> None:
    """Forget the cached gravity-free copy of ``model`` (call after editing its kinematics in place)."""
    if hasattr(model, _MODEL0_ATTR):
        delattr(model, _MODEL0_ATTR)


class SlotineLiRegressor:
    r"""The Slotine–Li regressor of one model with its own ``pin.Data`` objects and buffers.

    ``SlotineLiRegressor(model)(q, dq, dqr, ddqr)`` is :func:`slotine_li_regressor` with Data owned by
    the object: build one per thread (nothing mutable is shared with other regressors of the same
    model). The attributes ``model``, ``data`` (of ``model``), ``model0`` (its gravity-free copy) and
    ``data0`` are the two Pinocchio calls :math:`Y = Y(q, u, \ddot q_r) - Y^0(q, w, 0)` for callers
    that make them themselves (the compiled controller step).
    """

    def __init__(self, model: pin.Model):
        self.model = model
        self.data = model.createData()
        self.model0 = gravity_free_model(model)
        self.data0 = self.model0.createData()
        self.zeros = np.zeros(model.nv)
        self.zeros.setflags(write=False)
        self._u, self._w = np.zeros(model.nv), np.zeros(model.nv)

    def __call__(self, q, dq, dqr, ddqr, *, check: bool = True) -> np.ndarray:
        r""":math:`Y(q, \dot q, \dot q_r, \ddot q_r)` (nv, 10 nb), see :func:`slotine_li_regressor`."""
        if dqr is dq:  # Y(q, q̇, q̇, q̈r) = Y(q, q̇, q̈r): one call (w = 0), equal bit for bit
            if check:
                q, dq, _, ddqr = check_state(self.model, q, dq, dq, ddqr)
            return _torque_regressor(self.model, self.data, q, dq, ddqr)
        if check:
            q, dq, dqr, ddqr = check_state(self.model, q, dq, dqr, ddqr)
        u, w = self._u, self._w
        polarize(dq, dqr, u, w)
        Y = _torque_regressor(self.model, self.data, q, u, ddqr)
        Y -= _torque_regressor(self.model0, self.data0, q, w, self.zeros)
        return Y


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

    For :math:`\dot q_r = \dot q` this is :math:`Y(q, \dot q, \ddot q_r)` exactly (w = 0); when
    ``dqr`` *is* ``dq`` (the same object, as for the desired-state regressor of (7.32)) that one
    call is all that is made.
    The gravity-free model :math:`Y^0` uses is a copy of ``model`` cached on the model object (a
    regressor depends on the kinematics only; see :func:`gravity_free_model`); after editing a
    model's joint placements in place call :func:`clear_cache`. Its ``pin.Data`` and buffers are
    kept on ``data``, so the function is thread-safe when each thread passes its own ``data``
    (Pinocchio's own rule); :class:`SlotineLiRegressor` owns its Data.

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
    same = dqr is dq  # the reference is the velocity itself: one call (w = 0), equal bit for bit
    if check:
        check_data(model, data)
        q, dq, dqr, ddqr = check_state(model, q, dq, dqr, ddqr)
    if same:
        return _torque_regressor(model, data, q, dq, ddqr)
    entry = getattr(data, _DATA0_ATTR, None)
    if entry is None or entry[0] is not getattr(model, _MODEL0_ATTR, None):
        entry = _companion(model, data)
    m0, d0, u, w, zeros = entry
    polarize(dq, dqr, u, w)
    Y = _torque_regressor(model, data, q, u, ddqr)
    Y -= _torque_regressor(m0, d0, q, w, zeros)
    return Y


def full_regressor(
    model: pin.Model, data: pin.Data, q, dq, dqr, ddqr, out: np.ndarray | None = None, *, check: bool = True
) -> np.ndarray:
    r"""Full regressor :math:`W`, shape ``(nv, 10 nb + 3 nv)``, with armature and friction columns.

    .. math::

        W\,\phi = M(q)\ddot q_r + C(q, \dot q)\dot q_r + G(q)
            + J_a \odot \ddot q_r + F_v \odot \dot q_r + F_c \odot \operatorname{sign}(\dot q_r),
        \quad W = [Y_{SL},\ \operatorname{diag}(\ddot q_r),\ \operatorname{diag}(\dot q_r),\
                   \operatorname{diag}(\operatorname{sign}\dot q_r)]

    for :math:`\phi` of :func:`dynamic_parameters`. ``pin.rnea`` adds the armature term
    :math:`J_a \odot \ddot q` (and ``pin.crba`` adds :math:`J_a` to the diagonal of :math:`M`), so
    :math:`W(q, \dot q, \dot q, \ddot q)\phi` equals ``rnea(q, dq, ddq)`` plus friction. Friction
    is evaluated at the *reference* velocity ``dqr``, with the exact sign (sign(0) = 0), as the
    law's model takes it (:func:`arc_pin.parameters.map_columns` says why).

    Args:
        model: the Pinocchio model.
        data: a ``pin.Data`` of ``model`` (overwritten).
        q: configuration (nq,) [rad].
        dq: joint velocity (nv,) [rad/s] (argument of C).
        dqr: reference velocity (nv,) [rad/s] (and of the friction).
        ddqr: reference acceleration (nv,) [rad/s²].
        out: optional ``(nv, 10 nb + 3 nv)`` buffer, filled in place and returned (its friction
            and armature blocks must be zero off the diagonal, as a buffer returned before is).
        check: validate shapes and finiteness.
    """
    if check:
        check_data(model, data)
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
    flat[k + nv : k + nv + nv * step : step] = dqr
    flat[k + 2 * nv : k + 2 * nv + nv * step : step] = np.sign(dqr)
    return out


def mass_matrix(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """Joint-space inertia matrix :math:`M(q)` (nv, nv) [kg·m²], armature included, symmetric."""
    return symmetric(pin.crba(model, data, np.asarray(q, float)))


def coriolis_matrix(model: pin.Model, data: pin.Data, q, dq) -> np.ndarray:
    r"""Coriolis matrix :math:`C(q, \dot q)` (nv, nv) of ``pin.computeCoriolisMatrix`` (Ṁ − 2C skew)."""
    return np.array(pin.computeCoriolisMatrix(model, data, np.asarray(q, float), np.asarray(dq, float)))


def gravity(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """Generalized gravity :math:`G(q)` (nv,) [N·m]."""
    return np.array(pin.computeGeneralizedGravity(model, data, np.asarray(q, float)))
