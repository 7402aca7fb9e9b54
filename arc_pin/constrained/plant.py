r"""The constrained plant: a robot sliding with Coulomb friction on a rigid surface (8.1)–(8.4).

The true robot obeys (8.1) with the contact force of a rigid frictional surface :math:`\Phi(x) = 0`
(signed distance, :math:`\lVert\nabla\Phi\rVert = 1`):

.. math::
    M\ddot q + C\dot q + G + J_q^T\tilde f_r + J^T F = u, \qquad
    F = D^T\lambda + F_t, \quad F_t = -\mu\lambda\,\hat d \quad (8.3),\ (8.57),

where :math:`\hat d` is the unit tangential end-effector velocity (smoothed by
:math:`\tanh(\lVert v_t\rVert/v_s)` so the friction is continuous through the reversals of §8.1.3),
:math:`\tilde f_r` a task-space disturbance (8.8) and :math:`\lambda < 0` a pushing contact. The
multiplier :math:`\lambda` is solved at every evaluation from the second derivative of the holonomic
constraint with Baumgarte stabilization (rate :math:`\omega_B`):

.. math::
    a^T\ddot q + \dot a^T\dot q = -2\omega_B\dot\Phi - \omega_B^2\Phi, \quad a = J^T D, \quad
    \dot a^T\dot q = D^T\dot J\dot q + \dot x^T\nabla^2\Phi\,\dot x,

    \lambda = \frac{a^T M^{-1}(u - h) + \dot a^T\dot q + 2\omega_B\dot\Phi + \omega_B^2\Phi}
                   {a^T M^{-1}J^T(D - \mu\hat d)},\qquad h = C\dot q + G + J_q^T\tilde f_r .

Why not Pinocchio's ``RigidConstraintModel`` / ``constraintDynamics``: those constrain a *frame*
(3-D/6-D point or frame contact) to a fixed placement; a 1-D sliding contact on a curve (one scalar
constraint :math:`\Phi(x(q)) = 0` whose tangent changes along the motion) with Coulomb friction
proportional to the multiplier (which makes the constraint "Delassus" scalar
:math:`a^T M^{-1}J^T(D - \mu\hat d)` non-symmetric) is not one of its types. Everything else
(``crba``, ``nonLinearEffects``, Jacobians and their time variation, ``integrate``) is Pinocchio.

:class:`ConstrainedPlant` is a :class:`~arc_pin.protocols.Plant` for :func:`arc_pin.simulate`: it is
integrated by :func:`~arc_pin.simulation.integrators.rk4` at ``physics_dt`` with the torque held (ZOH)
over each control period, and it measures :math:`\lambda` and the tangential friction force
:math:`F_t` at the sampling instants under the torque held before the new sample, as a force sensor
would (``Measurement.force`` = :math:`[\lambda, F_t]`).
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
import pinocchio as pin

from arc_pin._checks import effort_limits, symmetric
from arc_pin.constrained.checks import as_vectors
from arc_pin.constrained.model import TaskSpace, friction_direction
from arc_pin.constrained.surface import Surface
from arc_pin.errors import DivergenceError, NonFiniteError, ParameterError, ShapeError
from arc_pin.protocols import Measurement
from arc_pin.simulation.integrators import arm_state_add, rk4

__all__ = ["ConstrainedPlant", "static_preload"]

#: :math:`|\Phi|` [m] beyond which the end effector has left the surface (DivergenceError, signal "phi")
LEFT_SURFACE = 1e-2


class ConstrainedPlant:
    r"""The true robot in frictional contact with a rigid surface.

    Args:
        robot: the *true* robot (:class:`arc_pin.robots.Robot`).
        surface: the rigid surface.
        mu: true dry-friction coefficient :math:`\mu \ge 0`.
        frame, axes: end-effector frame and world axes of the surface (see ``TaskSpace``).
        baumgarte: :math:`\omega_B > 0` [rad/s] of the constraint stabilization.
        friction_smoothing: :math:`v_s > 0` [m/s] (0 = exact sign; with RK4 keep it > 0).
        disturbance: ``None`` or a callable ``(t, q, dq) -> (n,)`` task-space force :math:`\tilde f_r`
            [N] added to the left-hand side of (8.8) (reading U13 of docs/readings.md).
        joint_friction: include the robot's joint friction (``model.damping``, ``model.friction``).
        saturate: clip the applied torque to the robot's ``effort_limit``.

    The state is :math:`(q, \dot q)` and the torque held before the current sample (the force
    sensor reads :math:`\lambda` under it): ``reset(t0, (q, dq))`` or ``reset(t0, (q, dq, u_held))``
    (default :math:`u_{held} = 0`; :func:`static_preload` gives the torque of a resting contact).
    ``record(t, y, trajectory)`` adds, against a
    :class:`~arc_pin.constrained.controller.MotionForceTrajectory`, the joint positions and
    velocities ``qd``, ``dqd`` of the desired surface point (inverse kinematics), ``lam``, ``lam_d``,
    ``e_p``, ``e_f``, ``phi``, ``r``, ``dr`` and ``friction`` (the tangential friction force on the
    robot along the motion coordinate [N]).
    """

    def __init__(
        self,
        robot,
        surface: Surface,
        *,
        mu: float = 0.0,
        frame: str | None = None,
        axes=(0, 1),
        baumgarte: float = 100.0,
        friction_smoothing: float = 1e-3,
        disturbance=None,
        joint_friction: bool = False,
        saturate: bool = True,
    ):
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.kin = TaskSpace(robot, surface, frame=frame, axes=axes)
        self.nv = self.model.nv
        if not (np.isfinite(mu) and mu >= 0):
            raise ParameterError(f"friction coefficient mu must be finite and >= 0; got {mu}")
        if not (np.isfinite(baumgarte) and baumgarte > 0):
            raise ParameterError(f"baumgarte rate must be > 0 [rad/s]; got {baumgarte}")
        if not (np.isfinite(friction_smoothing) and friction_smoothing >= 0):
            raise ParameterError(f"friction_smoothing must be >= 0 [m/s]; got {friction_smoothing}")
        self.mu = float(mu)
        self.baumgarte = float(baumgarte)
        self.friction_smoothing = float(friction_smoothing)
        self.disturbance = disturbance
        self.joint_friction = bool(joint_friction)
        self.nu = self.nv
        self.saturate_enabled = bool(saturate)
        self.effort_limit = effort_limits(robot.effort_limit)
        self._add = arm_state_add(self.model)
        self.reset(0.0, (pin.neutral(self.model), np.zeros(self.nv)))

    def _check(self, q, dq, u):
        return as_vectors((q, self.model.nq, "q"), (dq, self.nv, "dq"), (u, self.nv, "u"))

    def evaluate(self, t: float, q, dq, u) -> dict:
        r"""Acceleration, multiplier and forces at one state.

        Returns:
            dict with ``ddq`` (nv,) [rad/s²], ``lam`` (float) [N], ``F_t`` (n0,) friction force on the
            environment [N], ``F_n`` (n0,) normal force on the environment [N], ``phi`` [m],
            ``dphi`` [m/s], ``state`` (the :class:`TaskState`).
        """
        q, dq, u = self._check(q, dq, u)
        s = self.kin.evaluate(q, dq, check=False)
        m, d = self.model, self.data
        M = symmetric(pin.crba(m, d, q))
        h = pin.nonLinearEffects(m, d, q, dq).copy()
        if self.joint_friction:
            h += m.damping * dq + m.friction * np.sign(dq)
        if self.disturbance is not None:
            f = np.asarray(self.disturbance(t, q, dq), dtype=float).reshape(-1)
            if f.shape != (self.nv,) or not np.all(np.isfinite(f)):
                raise NonFiniteError(f"disturbance must return a finite ({self.nv},) task force; got {f}")
            h += s.Jq.T @ f
        dhat = friction_direction(s.v_t, self.friction_smoothing)
        b = s.D - self.mu * dhat  # F = b * lambda
        a = s.J.T @ s.D
        Mi_a = np.linalg.solve(M, np.column_stack((u - h, s.J.T @ b)))
        dphi = float(a @ dq)
        adot_dq = float(s.D @ s.drift + s.dx @ s.D_hess @ s.dx)
        wb = self.baumgarte
        den = float(a @ Mi_a[:, 1])
        num = float(a @ Mi_a[:, 0]) + adot_dq + 2.0 * wb * dphi + wb * wb * s.phi
        if not abs(den) > 1e-12 * max(1.0, float(a @ a)):
            raise DivergenceError(
                "constraint force undetermined: a^T M^-1 J^T (D - mu d) = "
                f"{den:.3g} (friction too large for this configuration, Painleve case)",
                t=t,
                signal="lambda",
            )
        lam = num / den
        ddq = Mi_a[:, 0] - Mi_a[:, 1] * lam
        return {
            "ddq": ddq,
            "lam": lam,
            "F_t": -self.mu * lam * dhat,
            "F_n": s.D * lam,
            "phi": s.phi,
            "dphi": dphi,
            "state": s,
        }

    def contact_force(self, t: float, q, dq, u) -> float:
        r"""The measured normal force :math:`\lambda` [N] at :math:`(q, \dot q)` under torque ``u``."""
        return self.evaluate(t, q, dq, u)["lam"]

    def advance(self, t: float, q, dq, u, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q, dq)`` after one RK4 step of length ``dt`` [s] with ``u`` held (pure; ``pin.integrate``)."""
        nq = self.model.nq
        ev = self.evaluate

        def f(tt: float, x: np.ndarray) -> np.ndarray:
            return np.concatenate((x[nq:], ev(tt, x[:nq], x[nq:], u)["ddq"]))

        x = rk4(f, t, np.concatenate((q, dq)), dt, self._add)
        return x[:nq], x[nq:]

    # -- the Plant protocol -------------------------------------------------------------------------
    def reset(self, t0: float, state0: object = None) -> None:
        """Time ``t0`` [s] and ``state0 = (q, dq)`` or ``(q, dq, u_held)`` [rad, rad/s, N·m]."""
        if state0 is None:
            raise ShapeError("ConstrainedPlant.reset needs state0 = (q, dq[, u_held]) on the surface")
        try:
            q, dq, *rest = cast("tuple[Any, ...]", state0)
        except (TypeError, ValueError):
            raise ShapeError("state0 must be (q, dq) or (q, dq, u_held)") from None
        if len(rest) > 1:
            raise ShapeError("state0 must be (q, dq) or (q, dq, u_held)")
        u = np.zeros(self.nv) if not rest or rest[0] is None else rest[0]
        dq = np.zeros(self.nv) if dq is None else dq
        self._q, self._dq, self._u = (np.array(v, dtype=float) for v in self._check(q, dq, u))
        self._t = float(t0)
        self._qd = self._q.copy()  # warm start of the inverse kinematics of the records
        self._ev: dict | None = None

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """``clip(u, -effort_limit, effort_limit)`` [N·m] (``u`` itself with ``saturate=False``)."""
        return np.clip(u, -self.effort_limit, self.effort_limit) if self.saturate_enabled else u

    def step(self, t: float, u: np.ndarray, dt: float) -> None:
        """Integrate over ``[t, t + dt]`` with the applied torque ``u`` [N·m] held."""
        self._q, self._dq = self.advance(t, self._q, self._dq, u, dt)
        self._u, self._t, self._ev = u, t + dt, None

    def measure(self) -> Measurement:
        r"""``(q, dq, [λ, F_t])`` under the torque held over the last period.

        Raises:
            DivergenceError: λ is not finite (signal ``"state"``) or the end effector left the
                surface, :math:`|\Phi| > 1` cm (signal ``"phi"``).
        """
        t = self._t
        ev = self._ev = self.evaluate(t, self._q, self._dq, self._u)
        lam = ev["lam"]
        if not math.isfinite(lam):
            raise DivergenceError(f"non-finite state at t = {t:.4f} s", t=t, signal="state")
        phi = ev["state"].phi
        if abs(phi) > LEFT_SURFACE:
            raise DivergenceError(
                f"end-effector left the surface: |Phi| = {abs(phi):.3g} m at t = {t:.4f} s", t=t, signal="phi"
            )
        return Measurement(self._q.copy(), self._dq.copy(), np.concatenate(([lam], ev["F_t"])))

    @property
    def state(self) -> np.ndarray:
        """The true state ``[q, dq]`` (nq + nv,) as a flat copy."""
        return np.concatenate((self._q, self._dq))

    def record(self, t: float, y: Measurement, trajectory) -> dict:
        """What a run records at ``t`` against ``trajectory`` (``motion(t)``, ``force(t)``), see the class."""
        ev = self._ev if self._ev is not None else self.evaluate(t, self._q, self._dq, self._u)
        s, lam, n = ev["state"], ev["lam"], self.nv
        r_pd, dr_pd, _ = trajectory.motion(t)
        lam_d = np.atleast_1d(trajectory.force(t))
        self._qd = qd = self.kin.configuration(r_pd, self._qd)
        sd = self.kin.evaluate(qd, np.zeros(n), check=False)
        dqd = sd.Jq_inv @ np.concatenate(([0.0], dr_pd))
        # friction force on the robot along the motion coordinate direction (unit tangent of r_p)
        t_unit = np.linalg.solve(s.Jx, np.eye(n)[:, 1])
        t_unit = t_unit / np.linalg.norm(t_unit)
        return {
            "qd": qd,
            "dqd": dqd,
            "lam": [lam],
            "lam_d": lam_d,
            "e_p": s.r[1:] - r_pd,
            "e_f": [lam - float(lam_d[0])],
            "phi": [s.phi],
            "r": s.r,
            "dr": s.dr,
            "friction": [-float(ev["F_t"] @ t_unit)],
        }

    def describe(self) -> dict:
        """JSON-able settings (for the result's ``meta``)."""
        return {
            "experiment": "constrained",
            "robot": getattr(self.robot, "name", ""),
            "mu": self.mu,
            "baumgarte": self.baumgarte,
            "friction_smoothing": self.friction_smoothing,
            "saturate": self.saturate_enabled,
        }

    def energy(self, q, dq) -> float:
        r"""Kinetic plus potential energy [J] (``pin.computeKineticEnergy`` + ``computePotentialEnergy``)."""
        ke = pin.computeKineticEnergy(self.model, self.data, q, dq)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke + pe)


def static_preload(plant: ConstrainedPlant, q, lam: float) -> np.ndarray:
    r"""Torque :math:`u = G + J^T D\lambda` [N·m] holding the arm at rest on the surface with force ``lam``.

    Used as the torque held before the first sample (the arm is "initially in contact", U13 of
    docs/readings.md).
    """
    s = plant.kin.evaluate(q, np.zeros(plant.nv))
    G = pin.computeGeneralizedGravity(plant.model, plant.data, s.q)
    return G + s.J.T @ s.D * float(lam)
