r"""The true plant: Pinocchio's ABA of the *true* robot, joint friction, disturbances, saturation.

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

Integrators (one step of length ``dt`` with the torque held constant, zero-order hold):

* ``"rk4"`` — classical Runge–Kutta on (q, v), stages taken in the tangent space at q with
  ``pin.integrate`` (exact RK4 when the configuration space is a vector space);
* ``"semi_implicit"`` — symplectic Euler: :math:`v^+ = v + dt\,\ddot q(q, v)`,
  :math:`q^+ = q \oplus dt\, v^+`;
* ``"euler"`` — explicit Euler: :math:`q^+ = q \oplus dt\, v`, :math:`v^+ = v + dt\,\ddot q(q, v)`.

For arms whose joints are all one-DoF revolute (bounded) or prismatic, ``q ⊕ δ`` is ``q + δ``
(what ``pin.integrate`` computes for them); the plant then skips the ``pin.integrate`` call,
which keeps one RK4 step at a few µs per ABA call.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from arc_pin.errors import NonFiniteError, ShapeError, SimulationError

__all__ = ["Plant", "INTEGRATORS"]

INTEGRATORS = ("rk4", "semi_implicit", "euler")


def rk4_step(
    acceleration: Callable, add: Callable, t: float, q: np.ndarray, v: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""One classical RK4 step of :math:`\dot q = v`, :math:`\dot v = a(t, q, v)` on the manifold.

    The stages are taken in the tangent space at q with ``add(q, dv)`` (``pin.integrate``, or q + dv
    for a vector space). Because :math:`\dot q = v`, the position update
    :math:`\tfrac{\Delta t}{6}(v_1 + 2v_2 + 2v_3 + v_4)` is exactly
    :math:`\Delta t\,v + \tfrac{\Delta t^2}{6}(a_1 + a_2 + a_3)`. Every arc_pin plant (free arm,
    rigid contact of §8.1, compliant wall of §8.3) integrates with this one function.

    Args:
        acceleration: ``(t, q, v) -> a`` [rad/s²] with the input held.
        add: ``(q, dv) -> q ⊕ dv``.
        t: time [s].
        q: configuration (nq,).
        v: velocity (nv,).
        dt: step [s].

    Returns:
        ``(q_next, v_next)``.
    """
    h = 0.5 * dt
    a1 = acceleration(t, q, v)
    v2 = v + h * a1
    a2 = acceleration(t + h, add(q, h * v), v2)
    v3 = v + h * a2
    a3 = acceleration(t + h, add(q, h * v2), v3)
    v4 = v + dt * a3
    a4 = acceleration(t + dt, add(q, dt * v3), v4)
    a23 = a2 + a3
    return add(q, dt * v + (dt * dt / 6.0) * (a1 + a23)), v + (dt / 6.0) * (a1 + a4 + 2.0 * a23)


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


def _is_vector_space(model: pin.Model) -> bool:
    if model.nq != model.nv:
        return False
    return all(model.joints[i].shortname() in _EUCLIDEAN_JOINTS for i in range(1, model.njoints))


class Plant:
    r"""Forward dynamics of the true robot with friction, disturbance and torque saturation.

    Args:
        robot: a :class:`~arc_pin.robot.Robot` (its ``.model``) or a ``pin.Model``. The plant keeps
            its own copy of the model and its own ``pin.Data``.
        friction: apply viscous (``model.damping``) and Coulomb (``model.friction``) friction.
        coulomb_smoothing: None for the exact sign, or the velocity scale :math:`v_s` [rad/s] of
            :math:`\tanh(\dot q / v_s)`.
        disturbance: None or a callable ``(t [s], q, dq) -> (nv,)`` [N·m] added to the joint torque.
        saturate: clip the commanded torque to ``±model.effortLimit`` (entries that are not finite
            and positive are not clipped).
        integrator: ``"rk4"``, ``"semi_implicit"`` or ``"euler"``.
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
            raise SimulationError(f"Plant expects a Robot or a pinocchio.Model, got {type(robot).__name__}")
        self.model: pin.Model = model.copy()
        self.data: pin.Data = self.model.createData()
        self.nq, self.nv = self.model.nq, self.model.nv
        if integrator not in INTEGRATORS:
            raise SimulationError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
        self.integrator = integrator
        if coulomb_smoothing is not None and not (math.isfinite(coulomb_smoothing) and coulomb_smoothing > 0):
            raise SimulationError(
                f"coulomb_smoothing must be None or a positive velocity scale [rad/s], "
                f"got {coulomb_smoothing!r}"
            )
        self.coulomb_smoothing = None if coulomb_smoothing is None else float(coulomb_smoothing)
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
        self._disturbance_checked = False
        lim = np.array(self.model.effortLimit, dtype=float)
        self.saturate_enabled = bool(saturate)
        ok = np.isfinite(lim) & (lim > 0)
        self.effort_limit = np.where(ok, lim, np.inf)
        self._neg_limit = -self.effort_limit
        self._clip = self.saturate_enabled and bool(np.any(ok))
        self.vector_space = _is_vector_space(self.model)
        steps = {"rk4": self._rk4, "semi_implicit": self._semi_implicit, "euler": self._euler}
        self._step = steps[integrator]

    # -- torques --------------------------------------------------------------------------------
    def saturate(self, u: np.ndarray) -> np.ndarray:
        """Torque actually applied: ``clip(u, -effort_limit, effort_limit)`` [N·m] (or ``u`` if disabled)."""
        if not self._clip:
            return u
        return np.minimum(np.maximum(u, self._neg_limit), self.effort_limit)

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
        d = np.asarray(self.disturbance(t, q, dq), dtype=float)
        if not self._disturbance_checked:
            if d.shape != (self.nv,):
                raise ShapeError(f"disturbance(t, q, dq) must return shape ({self.nv},) [N·m], got {d.shape}")
            self._disturbance_checked = True
        if not np.all(np.isfinite(d)):
            raise NonFiniteError(f"disturbance(t={t}, q, dq) returned non-finite torque {d}")
        return d

    def acceleration(self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint acceleration [rad/s²] under the applied (already saturated) torque ``tau`` [N·m].

        Friction and the disturbance are added here; the armature is inside ``pin.aba``.
        """
        if self._has_coulomb:
            if self.coulomb_smoothing is None:
                tau = tau - self.viscous * dq - self.coulomb * np.sign(dq)
            else:
                tau = tau - self.viscous * dq - self.coulomb * np.tanh(dq / self.coulomb_smoothing)
        elif self._has_viscous:
            tau = tau - self.viscous * dq
        if self.disturbance is not None:
            tau = tau + self._disturb(t, q, dq)
        return pin.aba(self.model, self.data, q, dq, tau)

    # -- integration ----------------------------------------------------------------------------
    def _add(self, q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        return q + dv if self.vector_space else pin.integrate(self.model, q, dv)

    def _euler(self, t, q, v, tau, dt):
        a = self.acceleration(t, q, v, tau)
        return self._add(q, dt * v), v + dt * a

    def _semi_implicit(self, t, q, v, tau, dt):
        v1 = v + dt * self.acceleration(t, q, v, tau)
        return self._add(q, dt * v1), v1

    def _rk4(self, t, q, v, tau, dt):
        acc = self.acceleration
        return rk4_step(lambda tt, qq, vv: acc(tt, qq, vv, tau), self._add, t, q, v, dt)

    def step(
        self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance the state by ``dt`` [s] from time ``t`` [s] with the torque ``tau`` held (ZOH).

        ``tau`` is the torque *applied* (call :meth:`saturate` on the commanded torque first).

        Returns:
            ``(q_next (nq,), dq_next (nv,))``.
        """
        return self._step(t, q, dq, tau, dt)

    # -- diagnostics ------------------------------------------------------------------------------
    def energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        r"""Total mechanical energy [J]: :math:`\tfrac12 \dot q^T (M(q) + J_a) \dot q + U(q)`.

        ``pin.crba`` includes the armature on the diagonal; U is Pinocchio's potential energy.
        """
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return float(0.5 * dq @ M @ dq + pin.computePotentialEnergy(self.model, self.data, q))

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Torque [N·m] that produces ``ddq`` in this plant (rnea with armature, + friction), t = 0."""
        tau = pin.rnea(self.model, self.data, q, dq, ddq).copy()
        if self._has_viscous or self._has_coulomb:
            tau = tau + self.friction_torque(dq)
        return tau
