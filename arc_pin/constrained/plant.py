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

The plant is integrated by RK4 at ``physics_dt`` with the torque held (ZOH) over each control period;
:func:`simulate_constrained` measures :math:`\lambda` at the sampling instants (with the torque held
before the new sample, as a force sensor would).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from arc_pin.constrained.checks import as_vectors
from arc_pin.constrained.loop import make_result, run_sampled, sample_grid, torque_limits
from arc_pin.constrained.model import TaskSpace, friction_direction
from arc_pin.constrained.surface import Surface
from arc_pin.errors import DivergenceError, NonFiniteError, ParameterError
from arc_pin.simulation.plant import rk4_step
from arc_pin.simulation.result import Result

__all__ = ["ConstrainedPlant", "simulate_constrained", "static_preload"]


class ConstrainedPlant:
    r"""The true robot in frictional contact with a rigid surface.

    Args:
        robot: the *true* robot (:class:`arc_pin.robot.Robot`).
        surface: the rigid surface.
        mu: true dry-friction coefficient :math:`\mu \ge 0`.
        frame, axes: end-effector frame and world axes of the surface (see ``TaskSpace``).
        baumgarte: :math:`\omega_B > 0` [rad/s] of the constraint stabilization.
        friction_smoothing: :math:`v_s > 0` [m/s] (0 = exact sign; with RK4 keep it > 0).
        disturbance: ``None`` or a callable ``(t, q, dq) -> (n,)`` task-space force :math:`\tilde f_r`
            [N] added to the left-hand side of (8.8) (reading U13 of docs/readings.md).
        joint_friction: include the robot's joint friction (``model.damping``, ``model.friction``).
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
        M = pin.crba(m, d, q)
        M = np.triu(M) + np.triu(M, 1).T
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

    def step(self, t: float, q, dq, u, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of length ``dt`` [s] with ``u`` held; positions advanced by ``pin.integrate``."""
        m = self.model
        return rk4_step(
            lambda tt, qq, vv: self.evaluate(tt, qq, vv, u)["ddq"],
            lambda qq, dv: pin.integrate(m, qq, dv),
            t,
            q,
            dq,
            dt,
        )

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


def simulate_constrained(
    plant: ConstrainedPlant,
    controller,
    t_final: float,
    *,
    q0,
    dq0=None,
    control_dt: float = 5e-3,
    physics_dt: float = 5e-4,
    u_init=None,
    saturate: bool = True,
    progress: bool = False,
) -> Result:
    r"""Sampled-data closed loop: ZOH torque at ``control_dt``, RK4 plant at ``physics_dt``.

    At every sample :math:`t_k = k\,\Delta T` the controller receives the true :math:`q, \dot q` and
    the measured :math:`\lambda_k` (evaluated with the torque held on :math:`[t_{k-1}, t_k)`, ``u_init``
    before the first sample) and returns :math:`u_k`, held on :math:`[t_k, t_{k+1})`.

    Args:
        plant: the :class:`ConstrainedPlant`.
        controller: an object with ``reset(t0, q, dq, lam)``, ``step(t, q, dq, lam) -> u``,
            ``theta_hat`` and ``state()`` (e.g. :class:`~arc_pin.constrained.controller.ConstrainedARC`).
        t_final: horizon [s].
        q0: initial joint positions on the surface [rad].
        dq0: initial joint velocities [rad/s] (default 0).
        control_dt: sampling period [s] (§8.1.3: 0.005 s).
        physics_dt: RK4 step [s]; must divide ``control_dt``.
        u_init: torque held before :math:`t = 0` (default zeros) [N·m].
        saturate: clip the applied torque to the true robot's ``effort_limit`` (``u`` is the applied
            torque, ``u_cmd`` the commanded one).
        progress: print a one-line progress indicator to stderr.

    Returns:
        a :class:`~arc_pin.simulation.result.Result`: ``qd`` / ``dqd`` are the joint positions and
        velocities of the desired surface point :math:`r_{pd}` (inverse kinematics); ``internal``
        holds ``lam`` [N], ``lam_d`` [N], ``e_p`` [m], ``e_f`` [N], ``phi`` [m], ``r`` and ``dr``,
        ``friction`` (tangential friction force on the robot along the motion coordinate [N]) and
        the controller's ``state()``.

    Raises:
        TimingError: if ``physics_dt`` does not divide ``control_dt``.
        DivergenceError: if the state becomes non-finite or leaves the contact (|Φ| > 1 cm).
    """
    ts, nsub = sample_grid(t_final, control_dt, physics_dt)
    n = plant.nv
    q = np.array(q0, dtype=float)
    dq = np.zeros(n) if dq0 is None else np.array(dq0, dtype=float)
    u_prev = np.zeros(n) if u_init is None else np.array(u_init, dtype=float)
    limit = torque_limits([plant.robot])
    traj = controller.trajectory
    lam = plant.contact_force(0.0, q, dq, u_prev)
    controller.reset(0.0, q, dq, lam)
    qd = q.copy()
    measured_friction = getattr(controller, "friction", None) == "measured"

    def sample(k, t, state, u_held):
        nonlocal qd
        q, dq = state
        ev = plant.evaluate(t, q, dq, u_held)
        lam = ev["lam"]
        s = ev["state"]
        if not math.isfinite(lam):
            raise DivergenceError(f"non-finite state at t = {t:.4f} s", t=t, signal="state")
        if abs(s.phi) > 1e-2:
            raise DivergenceError(
                f"end-effector left the surface: |Phi| = {abs(s.phi):.3g} m at t = {t:.4f} s",
                t=t,
                signal="phi",
            )
        if measured_friction:
            u_cmd = np.asarray(controller.step(t, q, dq, lam, F_t=ev["F_t"]), dtype=float)
        else:
            u_cmd = np.asarray(controller.step(t, q, dq, lam), dtype=float)
        u = np.clip(u_cmd, -limit, limit) if saturate else u_cmd
        r_pd, dr_pd, _ = traj.motion(t)
        lam_d = traj.force(t)
        qd = plant.kin.configuration(r_pd, qd)
        sd = plant.kin.evaluate(qd, np.zeros(n), check=False)
        dqd = sd.Jq_inv @ np.concatenate(([0.0], dr_pd))
        # friction force on the robot along the motion coordinate direction (unit tangent of r_p)
        t_unit = np.linalg.solve(s.Jx, np.eye(n)[:, 1])
        t_unit = t_unit / np.linalg.norm(t_unit)
        row = {
            "qd": qd,
            "dqd": dqd,
            "lam": [lam],
            "lam_d": np.atleast_1d(lam_d),
            "e_p": s.r[1:] - r_pd,
            "e_f": [lam - float(np.atleast_1d(lam_d)[0])],
            "phi": [s.phi],
            "r": s.r,
            "dr": s.dr,
            "friction": [-float(ev["F_t"] @ t_unit)],
        }
        return u_cmd, u, row

    def advance(t, state, u):
        return plant.step(t, state[0], state[1], u, physics_dt)

    rec, internal = run_sampled(
        controller, ts, nsub, physics_dt, (q, dq), sample, advance, u_init=u_prev, progress=progress
    )
    meta = {
        "experiment": "constrained",
        "control_dt": control_dt,
        "physics_dt": physics_dt,
        "mu": plant.mu,
        "baumgarte": plant.baumgarte,
        "friction_smoothing": plant.friction_smoothing,
        "saturate": bool(saturate),
        "t_final": t_final,
    }
    return make_result(ts, rec, internal, meta)
