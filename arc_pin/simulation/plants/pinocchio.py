r"""The free arm of chapter 7 as a :class:`~arc_pin.protocols.Plant` (Pinocchio's ABA, the true robot).

The plant is Pinocchio's ABA of the *true* robot with joint friction, disturbances and saturation.

The plant integrates

.. math::

    M(q)\,\ddot q + C(q, \dot q)\,\dot q + G(q) + J_a \ddot q = \mathrm{sat}(u) - F_v \dot q
    - F_c\, \mathrm{sgn}(\dot q) + d(t, q, \dot q)

(the robot model (7.1) with the rotor inertia :math:`J_a` = ``model.armature``, viscous friction
:math:`F_v` = ``model.damping`` [N·m·s/rad] and Coulomb friction :math:`F_c` = ``model.friction``
[N·m]). ``pin.aba`` already includes ``model.armature`` and ignores ``damping``/``friction``; the
friction torque is therefore applied here, explicitly.

Coulomb friction uses the exact sign (``sgn(0) = 0``) by default, as the experiment's Coulomb
friction was discontinuous (Fig. 7.10's spikes at velocity reversals). With
``coulomb_smoothing = v_s`` [rad/s] it is :math:`F_c \tanh(\dot q / v_s)` instead (smooth,
kinder to explicit integrators; within 1 % of the sign for :math:`|\dot q| > 2.65 v_s`).

Integrators (one step of length ``dt`` with the torque held constant, zero-order hold), on the flat
state :math:`x = [q; \dot q]`:

* ``"rk4"`` — :func:`~arc_pin.simulation.integrators.rk4` with
  :func:`~arc_pin.simulation.integrators.arm_state_add` (``pin.integrate``, or plain addition when
  the configuration space is a vector space, e.g. every arm of one-DoF revolute/prismatic joints);
* ``"semi_implicit"`` — symplectic Euler: :math:`v^+ = v + dt\,\ddot q(q, v)`,
  :math:`q^+ = q \oplus dt\, v^+`;
* ``"euler"`` — explicit Euler: :math:`q^+ = q \oplus dt\, v`, :math:`v^+ = v + dt\,\ddot q(q, v)`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pinocchio as pin

from arc_pin._checks import as_vector, effort_limits, symmetric
from arc_pin._jit import clip, compiled_entry, jit
from arc_pin.errors import NonFiniteError, ShapeError, SimulationError
from arc_pin.protocols import Measurement
from arc_pin.simulation.integrators import (
    arm_state_add,
    euler,
    is_vector_space,
    rk4_combine,
    rk4_second_order,
    rk4_stage,
)

__all__ = ["PinocchioPlant", "INTEGRATORS"]

INTEGRATORS = ("rk4", "semi_implicit", "euler")


@jit
def _minus_friction(tau, dq, viscous, coulomb, out):
    r"""``out`` = :math:`\tau - F_v\dot q - F_c\,\mathrm{sgn}(\dot q)` [N·m] (sgn(0) = 0)."""
    out[:] = tau - viscous * dq - coulomb * np.sign(dq)


@jit
def _minus_viscous(tau, dq, viscous, out):
    r"""``out`` = :math:`\tau - F_v\dot q` [N·m]."""
    out[:] = tau - viscous * dq


@jit
def _saturated(u, lower, upper, out):
    """``out`` = ``u`` clipped to ``[lower, upper]`` [N·m] (:func:`arc_pin._jit.clip`; NaN stays NaN)."""
    clip(u, lower, upper, out)


# The rows of the plant's RK4 work matrix ``W`` (15, nv): the step's q, v and torque, the friction
# coefficients, the net torque of the stage under way, the stages q2..v4 and the accelerations a1..a3.
_Q, _V, _TAU, _VIS, _COU, _NET = 0, 1, 2, 3, 4, 5
_Q2, _V2, _Q3, _V3, _Q4, _V4 = 6, 7, 8, 9, 10, 11
_A1 = 12  # a1, a2, a3 in rows 12, 13, 14


@jit
def _net_torque(W, v, coulomb):
    r"""``W[_NET]`` = :math:`\tau - F_v v - F_c\,\mathrm{sgn}(v)` [N·m] (:func:`_minus_friction`).

    Without Coulomb friction :math:`\tau - F_v v` (:func:`_minus_viscous`).
    """
    if coulomb:
        _minus_friction(W[_TAU], v, W[_VIS], W[_COU], W[_NET])
    else:
        _minus_viscous(W[_TAU], v, W[_VIS], W[_NET])


@jit
def _rk4_begin(W, q, v, tau, vector_space, coulomb):
    """The step's q (on a vector space), v, torque into ``W``; the net torque of the first stage (at ``v``).

    Off a vector space the stages hold increments of q and never read ``W[_Q]``.
    """
    if vector_space:
        W[_Q] = q
    W[_V] = v
    W[_TAU] = tau
    _net_torque(W, W[_V], coulomb)


@jit
def _rk4_next(W, a, i, c, vector_space, coulomb):
    r"""Stage ``i`` (1..3) done: :math:`a_i` = ``a`` into ``W``; stage i + 1 and its net torque.

    :func:`~arc_pin.simulation.integrators.rk4_stage` (:math:`q_{i+1} = q \oplus c\,v_i`,
    :math:`v_{i+1} = v + c\,a_i`), then :func:`_net_torque` at :math:`v_{i+1}`: the functions of
    :func:`~arc_pin.simulation.integrators.rk4_second_order`'s stages, composed, equal bit for bit.
    """
    W[_A1 + i - 1] = a
    w = W[_V] if i == 1 else W[_V2 + 2 * (i - 2)]
    q_out, v_out = W[_Q2 + 2 * (i - 1)], W[_V2 + 2 * (i - 1)]
    rk4_stage(W[_Q], W[_V], w, a, c, vector_space, q_out, v_out)
    _net_torque(W, v_out, coulomb)


@jit
def _rk4_end(W, a4, c, vector_space, q_out, v_out):
    """The RK4 update (:func:`~arc_pin.simulation.integrators.rk4_combine`) from ``W`` and :math:`a_4`."""
    rk4_combine(
        W[_Q],
        W[_V],
        W[_V2],
        W[_V3],
        W[_V4],
        W[_A1],
        W[_A1 + 1],
        W[_A1 + 2],
        a4,
        c,
        vector_space,
        q_out,
        v_out,
    )


def _rk4_entries(n: int) -> tuple:
    """:func:`_rk4_next` and :func:`_rk4_end` as compiled entry points (no type dispatch per call).

    Their arrays are float64 and C-contiguous by construction (the plant's work matrix, ``pin.aba``'s
    output, and the outputs of :meth:`PinocchioPlant._rk4_rows`: the plant's own state or new
    arrays), so the types are those of these scratch arguments.
    """
    W, a = np.zeros((15, n)), np.zeros(n)
    nxt = compiled_entry(_rk4_next, W, a, 1, 0.5, True, True)
    return nxt, compiled_entry(_rk4_end, W, a, 0.5, True, np.zeros(n), np.zeros(n))


class PinocchioPlant:
    r"""Forward dynamics of the true robot with friction, disturbance and torque saturation.

    Implements :class:`~arc_pin.protocols.Plant`: the true state is :math:`(q, \dot q)`;
    ``measure()`` returns it (copies), ``state`` is :math:`[q; \dot q]`.

    Args:
        robot: a :class:`~arc_pin.robots.Robot` (its ``.model``) or a ``pin.Model``. The plant keeps
            its own copy of the model and its own ``pin.Data``.
        friction: apply viscous (``model.damping``) and Coulomb (``model.friction``) friction.
        coulomb_smoothing: None for the exact sign, or the velocity scale :math:`v_s` [rad/s] of
            :math:`\tanh(\dot q / v_s)`.
        disturbance: None or a callable ``(t [s], q, dq) -> (nv,)`` [N·m] added to the joint torque.
        saturate: clip the commanded torque to ``±model.effortLimit`` (entries that are not finite
            and positive are not clipped).
        integrator: ``"rk4"``, ``"semi_implicit"`` or ``"euler"``.

    The friction coefficients ``viscous`` and ``coulomb`` [N·m·s/rad, N·m] are taken from the model
    at construction; they are rows of the plant's RK4 work matrix (changed in place, every path
    sees the change; which friction terms exist at all is fixed at construction).
    """

    def __init__(
        self,
        robot,
        *,
        friction: bool = True,
        coulomb_smoothing: float | None = None,
        disturbance: Callable | None = None,
        saturate: bool = True,
        integrator: str = "rk4",
    ):
        model = getattr(robot, "model", robot)
        if not isinstance(model, pin.Model):
            raise SimulationError(
                f"PinocchioPlant expects a Robot or a pinocchio.Model, got {type(robot).__name__}"
            )
        self.model: pin.Model = model.copy()
        self.data: pin.Data = self.model.createData()
        self.nq, self.nv = self.model.nq, self.model.nv
        self.nu = self.nv
        if integrator not in INTEGRATORS:
            raise SimulationError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
        self.integrator = integrator
        if coulomb_smoothing is not None and not (math.isfinite(coulomb_smoothing) and coulomb_smoothing > 0):
            raise SimulationError(
                f"coulomb_smoothing must be None or a positive velocity scale [rad/s], "
                f"got {coulomb_smoothing!r}"
            )
        self.coulomb_smoothing = None if coulomb_smoothing is None else float(coulomb_smoothing)
        self.friction = bool(friction)
        self.viscous = np.array(self.model.damping, dtype=float) if friction else np.zeros(self.nv)
        self.coulomb = np.array(self.model.friction, dtype=float) if friction else np.zeros(self.nv)
        for name, arr in (
            ("viscous friction (model.damping)", self.viscous),
            ("Coulomb friction (model.friction)", self.coulomb),
        ):
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise SimulationError(f"{name} must be finite and >= 0, got {arr}")
        self._has_viscous = bool(np.any(self.viscous))
        self._has_coulomb = bool(np.any(self.coulomb))
        self.disturbance = disturbance
        self.saturate_enabled = bool(saturate)
        self.effort_limit = effort_limits(self.model.effortLimit)
        self._neg_limit = -self.effort_limit
        self._clip = self.saturate_enabled and bool(np.isfinite(self.effort_limit).any())
        self.vector_space = is_vector_space(self.model)
        self._add_x = arm_state_add(self.model)
        self._q = pin.neutral(self.model)
        self._v = np.zeros(self.nv)
        self._t = 0.0
        # the fused RK4 path (_rk4_rows): the work matrix and the row views pin.aba reads; not for a
        # subclass that overrides acceleration() (it then runs through that method)
        W = self._W = np.zeros((15, self.nv))
        W[_VIS], W[_COU] = self.viscous, self.coulomb
        self.viscous, self.coulomb = W[_VIS], W[_COU]  # one copy of each: the rows the stages read
        self._rows = (W[_Q], W[_V], W[_NET], W[_Q2], W[_V2], W[_Q3], W[_V3], W[_Q4], W[_V4])
        self._next, self._end = _rk4_entries(self.nv)
        self._fusable = type(self).acceleration is PinocchioPlant.acceleration

    # -- the Plant protocol -----------------------------------------------------------------------
    def reset(self, t0: float, state0: object = None) -> None:
        """Set time ``t0`` [s] and the state ``state0 = (q, dq)`` [rad, rad/s] (None: neutral, at rest).

        Raises:
            ShapeError: ``state0`` is not a pair of shapes (nq,), (nv,).
            NonFiniteError: a non-finite entry.
        """
        if state0 is None:
            q, v = pin.neutral(self.model), np.zeros(self.nv)
        else:
            try:
                q_in, v_in = cast("tuple[Any, Any]", state0)
            except (TypeError, ValueError):
                raise ShapeError("state0 must be None or a pair (q, dq)") from None
            q, v = as_vector(q_in, self.nq, "q0").copy(), as_vector(v_in, self.nv, "dq0").copy()
            if self.nq != self.nv:  # normalize e.g. quaternions/unit complex numbers
                q = pin.normalize(self.model, q)
        self._q, self._v, self._t = q, v, float(t0)

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """Torque actually applied: ``clip(u, -effort_limit, effort_limit)`` [N·m] (or ``u`` if disabled)."""
        if not self._clip:
            return u
        if type(u) is not np.ndarray or u.dtype != np.float64:
            u = np.asarray(u, dtype=float)
        out = np.empty(self.nu)  # written by the compiled call (a new array: the loop records it)
        _saturated(u, self._neg_limit, self.effort_limit, out)
        return out

    def step(self, t: float, u: np.ndarray, dt: float) -> None:
        """Advance the state by ``dt`` [s] from time ``t`` [s] with the applied torque ``u`` [N·m] held.

        ``u`` is the torque *applied* (the loop calls :meth:`saturate` on the command first). On the
        fused RK4 path of a vector-space arm the state is updated in place (:meth:`measure` returns
        copies).
        """
        if self._fused_rk4 and self.vector_space:
            self._rk4_rows(self._q, self._v, u, dt, self._q, self._v)
        else:
            self._q, self._v = self.advance(t, self._q, self._v, u, dt)
        self._t = t + dt

    def measure(self) -> Measurement:
        """The true joint positions [rad] and velocities [rad/s] (copies)."""
        return Measurement(self._q.copy(), self._v.copy())

    @property
    def state(self) -> np.ndarray:
        """The true state ``[q, dq]`` (nq + nv,) as a flat copy."""
        return np.concatenate((self._q, self._v))

    @property
    def time(self) -> float:
        """Time [s] at the end of the last step (or of the reset)."""
        return self._t

    def describe(self) -> dict:
        """JSON-able settings of the plant (for the result's ``meta``)."""
        return {
            "integrator": self.integrator,
            "friction": self.friction,
            "coulomb_smoothing": self.coulomb_smoothing,
            "saturate": self.saturate_enabled,
            "disturbance": self.disturbance is not None,
        }

    # -- torques --------------------------------------------------------------------------------
    def friction_torque(self, dq: np.ndarray) -> np.ndarray:
        r"""Joint friction torque :math:`F_v \dot q + F_c\,\mathrm{sgn}(\dot q)` [N·m] (opposes motion)."""
        f = self.viscous * dq if self._has_viscous else np.zeros(self.nv)
        if self._has_coulomb:
            if self.coulomb_smoothing is None:
                f = f + self.coulomb * np.sign(dq)
            else:
                f = f + self.coulomb * np.tanh(dq / self.coulomb_smoothing)
        return f

    def _disturb(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        assert self.disturbance is not None
        d = np.asarray(self.disturbance(t, q, dq), dtype=float)
        if d.shape != (self.nv,):  # at every call: a disturbance may change its shape later
            raise ShapeError(f"disturbance(t={t}, q, dq) must return shape ({self.nv},) [N·m], got {d.shape}")
        if not np.all(np.isfinite(d)):
            raise NonFiniteError(f"disturbance(t={t}, q, dq) returned non-finite torque {d}")
        return d

    def acceleration(self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint acceleration [rad/s²] under the applied (already saturated) torque ``tau`` [N·m].

        Friction and the disturbance are added here; the armature is inside ``pin.aba``.
        """
        if self._has_coulomb:
            if self.coulomb_smoothing is None:
                out = np.empty(self.nv)  # written by the compiled call (returning an array costs more)
                _minus_friction(tau, dq, self.viscous, self.coulomb, out)
                tau = out
            else:
                tau = tau - self.viscous * dq - self.coulomb * np.tanh(dq / self.coulomb_smoothing)
        elif self._has_viscous:
            out = np.empty(self.nv)
            _minus_viscous(tau, dq, self.viscous, out)
            tau = out
        if self.disturbance is not None:
            tau = tau + self._disturb(t, q, dq)
        return pin.aba(self.model, self.data, q, dq, tau)

    # -- integration ----------------------------------------------------------------------------
    @property
    def _fused_rk4(self) -> bool:
        """Whether an RK4 step runs :meth:`_rk4_rows` (the class's acceleration, friction, no disturbance)."""
        return (
            self.integrator == "rk4"
            and self._fusable
            and self.disturbance is None
            and (self._has_coulomb or self._has_viscous)
            and (not self._has_coulomb or self.coulomb_smoothing is None)
        )

    def _rk4_rows(self, q, v, tau, dt: float, q_out: np.ndarray, v_out: np.ndarray) -> None:
        r""":func:`~arc_pin.simulation.integrators.rk4_second_order` of :meth:`acceleration` on ``W``'s rows.

        Each stage is one ``pin.aba`` call under the net torque of the stage (friction at the
        stage's velocity) and one compiled call (:func:`_rk4_next`) that stores the acceleration,
        forms the next stage and its net torque: the operations of ``rk4_second_order`` with
        :meth:`acceleration`, in their order (equal bit for bit; a test holds this), with four
        arguments per compiled call instead of twelve. ``q_out`` is :math:`q^+` on a vector space,
        else the increment (the caller integrates it). On a vector space ``q_out``/``v_out`` may be
        ``q``/``v`` (the step's q and v are copied into ``W`` first).
        """
        W, m, d, vs, cou = self._W, self.model, self.data, self.vector_space, self._has_coulomb
        q1, v1, net, q2, v2, q3, v3, q4, v4 = self._rows
        nxt, end = self._next, self._end  # entry points: W, pin.aba's output and scalars only
        _rk4_begin(W, q, v, tau, vs, cou)  # the dispatcher: q, v, tau are the caller's
        h, dt, c = float(dt) / 2, float(dt), float(dt) / 6
        if vs:
            nxt(W, pin.aba(m, d, q1, v1, net), 1, h, vs, cou)
            nxt(W, pin.aba(m, d, q2, v2, net), 2, h, vs, cou)
            nxt(W, pin.aba(m, d, q3, v3, net), 3, dt, vs, cou)
            end(W, pin.aba(m, d, q4, v4, net), c, vs, q_out, v_out)
            return
        integrate = pin.integrate  # q ⊕ δq: q (nq,) is read from the argument, never written
        nxt(W, pin.aba(m, d, q, v1, net), 1, h, vs, cou)
        nxt(W, pin.aba(m, d, integrate(m, q, q2), v2, net), 2, h, vs, cou)
        nxt(W, pin.aba(m, d, integrate(m, q, q3), v3, net), 3, dt, vs, cou)
        end(W, pin.aba(m, d, integrate(m, q, q4), v4, net), c, vs, q_out, v_out)

    def _add(self, q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        return q + dv if self.vector_space else pin.integrate(self.model, q, dv)

    def _integrate(self, q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        return pin.integrate(self.model, q, dv)

    def advance(
        self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The state ``(q, dq)`` after ``dt`` [s] from ``(t, q, dq)`` with ``tau`` [N·m] held (pure).

        Returns:
            ``(q_next (nq,), dq_next (nv,))``.
        """
        if self.integrator == "rk4":  # rk4 on (q, dq): no stacked state, plain + when nq = nv
            if self._fused_rk4:
                q_out = np.empty(self.nq if self.vector_space else self.nv)
                v_out = np.empty(self.nv)
                self._rk4_rows(q, dq, tau, dt, q_out, v_out)
                return (q_out if self.vector_space else pin.integrate(self.model, q, q_out)), v_out
            add = None if self.vector_space else self._integrate
            acc = self.acceleration
            return rk4_second_order(lambda tt, qq, vv: acc(tt, qq, vv, tau), t, q, dq, dt, add)
        nq, acc = self.nq, self.acceleration
        if self.integrator == "semi_implicit":
            v1 = dq + dt * acc(t, q, dq, tau)
            return self._add(q, dt * v1), v1

        def f(tt: float, x: np.ndarray) -> np.ndarray:
            v = x[nq:]
            return np.concatenate((v, acc(tt, x[:nq], v, tau)))

        x = euler(f, t, np.concatenate((q, dq)), dt, self._add_x)
        return x[:nq], x[nq:]

    # -- diagnostics ------------------------------------------------------------------------------
    def energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        r"""Total mechanical energy [J]: :math:`\tfrac12 \dot q^T (M(q) + J_a) \dot q + U(q)`.

        ``pin.crba`` includes the armature on the diagonal; U is Pinocchio's potential energy.
        """
        M = symmetric(pin.crba(self.model, self.data, q))
        return float(0.5 * dq @ M @ dq + pin.computePotentialEnergy(self.model, self.data, q))

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Torque [N·m] that produces ``ddq`` in this plant (rnea with armature, + friction), t = 0."""
        tau = pin.rnea(self.model, self.data, q, dq, ddq).copy()
        if self._has_viscous or self._has_coulomb:
            tau = tau + self.friction_torque(dq)
        return tau
