r"""The one Runge–Kutta step every arc_pin plant integrates with, and the state ⊕ of an arm.

Every plant of arc_pin (the free arm, the chapter-8 contact plants, a Part I state-space plant) and
every controller with a continuous internal ODE advances with :func:`rk4`, the classical
fourth-order Runge–Kutta step for :math:`\dot x = f(t, x)` on a manifold:

.. math::
    k_1 = f(t, x),\quad k_2 = f(t + \tfrac h2, x \oplus \tfrac h2 k_1),\quad
    k_3 = f(t + \tfrac h2, x \oplus \tfrac h2 k_2),\quad k_4 = f(t + h, x \oplus h k_3),

    x^+ = x \oplus \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4),

where :math:`x \oplus \delta` is ``x + δ`` on a vector space (a state-space plant, a controller's
filter) and, for an arm whose state is :math:`x = [q; \dot q]` (flat, ``nq + nv``) with tangent
:math:`\delta = [\delta q; \delta v]` (``2 nv``), :math:`[q \oplus \delta q;\ \dot q + \delta v]` with
:math:`q \oplus \delta q` = ``pin.integrate`` (:func:`arm_state_add`). For arms whose joints are all
one-DoF revolute, prismatic or helical joints the configuration space is a vector space and ⊕ is
plain addition (what ``pin.integrate`` computes for them), which keeps one step cheap.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from arc_pin._jit import jit

__all__ = ["rk4", "rk4_second_order", "rk4_stage", "rk4_combine", "euler", "arm_state_add", "is_vector_space"]

Add = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _plus(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    return x + dx


def rk4(
    f: Callable[[float, np.ndarray], np.ndarray], t: float, x: np.ndarray, dt: float, add: Add | None = None
) -> np.ndarray:
    r"""One classical RK4 step of length ``dt`` [s] of :math:`\dot x = f(t, x)` from time ``t`` [s].

    Args:
        f: the right-hand side ``(t, x) -> ẋ`` (a tangent vector; any held input is bound in it).
        t: time [s].
        x: state.
        dt: step [s].
        add: ``(x, δ) -> x ⊕ δ``; ``None`` for ``x + δ``.

    Returns:
        The state at ``t + dt``.
    """
    add = _plus if add is None else add
    h = dt / 2
    k1 = f(t, x)
    k2 = f(t + h, add(x, h * k1))
    k3 = f(t + h, add(x, h * k2))
    k4 = f(t + dt, add(x, dt * k3))
    return add(x, dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))


def rk4_second_order(
    acc: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    dt: float,
    add: Add | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    r""":func:`rk4` for :math:`\dot q = v,\ \dot v = a(t, q, v)`, written on the pair ``(q, v)``.

    The same step as ``rk4(f, t, [q; v], dt, arm_state_add(model))`` with
    :math:`f = [v; a(t, q, v)]`, operation for operation (so equal bit for bit), without stacking
    and slicing the flat state: with :math:`v_1 = v`,

    .. math::
        a_i = a(t_i, q_i, v_i),\quad q_{i+1} = q \oplus c_i v_i,\quad v_{i+1} = v + c_i a_i
        \quad (c = \tfrac h2, \tfrac h2, h),

        q^+ = q \oplus \tfrac h6 (v_1 + 2v_2 + 2v_3 + v_4),\quad
        v^+ = v + \tfrac h6 (a_1 + 2a_2 + 2a_3 + a_4).

    Args:
        acc: the acceleration ``(t, q, v) -> (nv,)`` (any held input bound in it).
        t: time [s].
        q: configuration (nq,).
        v: velocity (nv,).
        dt: step [s].
        add: ``(q, δq) -> q ⊕ δq`` (``pin.integrate``); ``None`` for ``q + δq`` (nq = nv vector space).

    Returns:
        ``(q, v)`` at ``t + dt``.
    """
    vs = add is None  # a vector space: q ⊕ δ = q + δ, inside the compiled stage
    n = v.shape[0]
    h = dt / 2
    # the stages' rows, written by the compiled calls (q5, v5 are returned: always new)
    q2, v2, q3, v3, q4, v4 = np.empty((6, n))
    q5, v5 = np.empty(n), np.empty(n)
    a1 = acc(t, q, v)
    rk4_stage(q, v, v, a1, h, vs, q2, v2)
    a2 = acc(t + h, q2 if add is None else add(q, q2), v2)
    rk4_stage(q, v, v2, a2, h, vs, q3, v3)
    a3 = acc(t + h, q3 if add is None else add(q, q3), v3)
    rk4_stage(q, v, v3, a3, dt, vs, q4, v4)
    a4 = acc(t + dt, q4 if add is None else add(q, q4), v4)
    rk4_combine(q, v, v2, v3, v4, a1, a2, a3, a4, dt / 6, vs, q5, v5)
    return (q5 if add is None else add(q, q5)), v5


@jit
def rk4_stage(q, v, w, a, c, vector_space, q_out, v_out):
    """``q_out = q + c w`` (``c w`` alone when not ``vector_space``), ``v_out = v + c a``: the next stage.

    Written into the caller's arrays (a compiled function that returns new arrays pays for boxing
    each of them).
    """
    q_out[:] = c * w
    if vector_space:
        q_out += q
    v_out[:] = v + c * a


@jit
def rk4_combine(q, v, v2, v3, v4, a1, a2, a3, a4, c, vector_space, q_out, v_out):
    """The update ``q_out = q + c (v + 2v2 + 2v3 + v4)``, ``v_out = v + c (a1 + 2a2 + 2a3 + a4)``.

    The increment of q alone when not ``vector_space``; in the order of operations of :func:`rk4`.
    """
    q_out[:] = c * (v + 2 * v2 + 2 * v3 + v4)
    if vector_space:
        q_out += q
    v_out[:] = v + c * (a1 + 2 * a2 + 2 * a3 + a4)


def euler(
    f: Callable[[float, np.ndarray], np.ndarray], t: float, x: np.ndarray, dt: float, add: Add | None = None
) -> np.ndarray:
    r"""One explicit Euler step :math:`x^+ = x \oplus \Delta t\, f(t, x)` (``add`` as in :func:`rk4`)."""
    return (_plus if add is None else add)(x, dt * f(t, x))


# one-DoF joints whose configuration space is a vector space (pin.integrate is q + v dt)
_EUCLIDEAN_JOINTS = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
    "JointModelHX",
    "JointModelHY",
    "JointModelHZ",
    "JointModelHelicalUnaligned",
}


def is_vector_space(model: pin.Model) -> bool:
    """True when ``pin.integrate(model, q, v)`` is ``q + v`` (every joint a one-DoF R/P/H joint)."""
    if model.nq != model.nv:
        return False
    return all(model.joints[i].shortname() in _EUCLIDEAN_JOINTS for i in range(1, model.njoints))


def arm_state_add(models: pin.Model | Sequence[pin.Model], n_extra: int = 0) -> Add:
    r"""The ⊕ of a flat arm state :math:`x = [q; \dot q]` (and ``n_extra`` Euclidean coordinates).

    Args:
        models: one ``pin.Model``, or several whose configurations are stacked in ``q`` (arms
            side by side, §8.2).
        n_extra: further Euclidean position coordinates stacked after the arms' ``q`` (e.g. the
            object position of §8.2, whose velocities follow the arms' in :math:`\dot q`).

    Returns:
        ``add(x, δ)`` for :math:`x = [q; p; \dot q; \dot p]` (sizes ``nq, n_extra, nv, n_extra``) and
        :math:`\delta = [\delta q; \delta p; \delta v; \delta \dot p]` (``nv, n_extra, nv, n_extra``).
    """
    ms = [models] if isinstance(models, pin.Model) else list(models)
    nq = sum(m.nq for m in ms) + n_extra
    nv = sum(m.nv for m in ms) + n_extra
    if all(is_vector_space(m) for m in ms):
        return _plus
    iq = np.cumsum([0] + [m.nq for m in ms])
    iv = np.cumsum([0] + [m.nv for m in ms])

    def add(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        qs = [pin.integrate(m, x[iq[i] : iq[i + 1]], dx[iv[i] : iv[i + 1]]) for i, m in enumerate(ms)]
        return np.concatenate((*qs, x[iq[-1] : nq] + dx[iv[-1] : nv], x[nq:] + dx[nv:]))

    return add
