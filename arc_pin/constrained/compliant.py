r"""The compliant-environment plant of §8.3: a robot pushing on a wall of unknown stiffness.

The environment is a hypersurface :math:`\Phi(x) = r_{fe}(t)` (8.88) (a :class:`Plane` or
:class:`Circle` of :mod:`arc_pin.constrained.surface`, signed distance, outer normal
:math:`D = \nabla\Phi` pointing toward the robot) that deforms linearly (8.95):

.. math::
    f_n = \begin{cases} K_e\,(r_f - r_{fe}(t)) & r_f < r_{fe} \ \text{(in contact)}\\
                        0 & r_f \ge r_{fe}\ \text{(contact lost)}\end{cases},
    \qquad r_f = \Phi(x(q)),

so :math:`f_n \le 0` when the robot pushes (the sign convention of (8.57) and (8.95)). The force the
robot exerts on the environment is (8.96)

.. math::
    F = D\,f_n - \mu f_n\,\hat d, \qquad
    \hat d = \frac{v_t}{\lVert v_t\rVert}\tanh\!\Big(\frac{\lVert v_t\rVert}{v_s}\Big),

with :math:`v_t` the tangential tip velocity: for :math:`f_n < 0` the friction :math:`\mu|f_n|` the
wall exerts on the robot opposes the sliding. The sign is smoothed over :math:`v_s`
(``friction_smoothing`` [m/s]; :func:`~arc_pin.constrained.model.friction_direction`), so RK4 sees a
continuous right-hand side through reversals. The robot obeys

.. math::
    M(q)\ddot q + C(q,\dot q)\dot q + G(q) = u - J^T(q)F + \tau_d(t, q, \dot q),

solved by Pinocchio's ``aba`` with the contact force mapped by the frame Jacobian (``J`` of the tip
frame in ``LOCAL_WORLD_ALIGNED``, rows of the surface's world axes). :func:`simulate_compliant` holds
the torque (ZOH) over each control period ``control_dt`` and integrates RK4 at ``physics_dt``; the
controller is given :math:`q, \dot q` and the measured :math:`f_n` (optionally with seeded Gaussian
noise) — :math:`\dot f_n` is not measured. Contact loss is allowed; it is counted and reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from arc_pin.constrained.checks import as_vectors
from arc_pin.constrained.loop import make_result, run_sampled, sample_grid, torque_limits
from arc_pin.constrained.model import TaskSpace, friction_direction
from arc_pin.constrained.surface import Surface
from arc_pin.errors import DivergenceError, NonFiniteError, ParameterError
from arc_pin.simulation.plant import rk4_step
from arc_pin.simulation.result import Result

__all__ = ["CompliantPlant", "simulate_compliant"]


def _finite_pos(name: str, v, *, strict: bool = True) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number; got {v!r}") from None
    if not math.isfinite(x) or (x <= 0 if strict else x < 0):
        raise ParameterError(f"{name} must be finite and {'>' if strict else '>='} 0; got {v}")
    return x


class CompliantPlant:
    r"""The true robot in contact with a linearly compliant environment (8.95).

    Args:
        robot: the *true* robot (:class:`arc_pin.robot.Robot`).
        surface: the undeformed environment surface (signed distance, e.g. ``Plane``).
        stiffness: true :math:`K_e > 0` [N/m].
        r_fe: equilibrium :math:`r_{fe}` [m]: a float, or a callable ``t -> r_fe`` (time-varying
            environment, (8.88)–(8.89)).
        mu: true contact friction coefficient :math:`\mu \ge 0`.
        friction_smoothing: :math:`v_s > 0` [m/s] of the smoothed sign.
        frame, axes: tip frame and world axes of the surface (see ``TaskSpace``).
        force_noise_std: standard deviation [N] of Gaussian noise added to the measured :math:`f_n`.
        seed: seed of the force-noise generator.
        disturbance: ``None`` or ``(t, q, dq) -> (nv,)`` joint torque disturbance [N·m] added to u.
        joint_friction: include the model's joint friction (``model.damping``, ``model.friction``).
    """

    def __init__(
        self,
        robot,
        surface: Surface,
        *,
        stiffness: float,
        r_fe: float | Callable[[float], float] = 0.0,
        mu: float = 0.0,
        friction_smoothing: float = 1e-3,
        frame: str | None = None,
        axes=(0, 1),
        force_noise_std: float = 0.0,
        seed: int | None = 0,
        disturbance=None,
        joint_friction: bool = False,
    ):
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.kin = TaskSpace(robot, surface, frame=frame, axes=axes)
        self.surface = surface
        self.nv = self.model.nv
        self.stiffness = _finite_pos("stiffness K_e [N/m]", stiffness)
        if callable(r_fe):
            self._r_fe = r_fe
            self.r_fe_constant = None
        else:
            c = float(r_fe)
            if not math.isfinite(c):
                raise ParameterError(f"r_fe must be finite [m]; got {r_fe}")
            self._r_fe = None
            self.r_fe_constant = c
        self.mu = _finite_pos("friction coefficient mu", mu, strict=False)
        self.friction_smoothing = _finite_pos("friction_smoothing [m/s]", friction_smoothing)
        self.force_noise_std = _finite_pos("force_noise_std [N]", force_noise_std, strict=False)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.disturbance = disturbance
        self.joint_friction = bool(joint_friction)
        self._ax = list(self.kin.axes)
        self._fid = self.kin.fid

    def r_fe(self, t: float) -> float:
        r"""Equilibrium :math:`r_{fe}(t)` [m] of the undeformed environment."""
        if self._r_fe is None:
            return self.r_fe_constant
        v = float(self._r_fe(t))
        if not math.isfinite(v):
            raise NonFiniteError(f"r_fe(t) must be finite; got {v} at t = {t}")
        return v

    def _check(self, q, dq, u=None):
        items = [(q, self.model.nq, "q"), (dq, self.nv, "dq")] + ([] if u is None else [(u, self.nv, "u")])
        return as_vectors(*items)

    def contact(self, t: float, q, dq) -> dict:
        r"""Contact quantities at :math:`(q, \dot q)`.

        Returns:
            dict with ``f_n`` [N] (<= 0), ``F`` (n0,) force on the environment [N], ``in_contact``
            (bool), ``r_f`` [m], ``r_fe`` [m], ``x`` (n0,) [m], ``v_t`` (n0,) [m/s], ``J`` (n0, nv),
            ``friction`` (n0,) friction force the wall exerts on the robot [N].
        """
        m, d = self.model, self.data
        pin.framesForwardKinematics(m, d, q)
        J = pin.computeFrameJacobian(m, d, q, self._fid, pin.LOCAL_WORLD_ALIGNED)[self._ax]
        x = d.oMf[self._fid].translation[self._ax].copy()
        r_f, D, _ = self.surface.phi_terms(x)
        r_fe = self.r_fe(t)
        dx = J @ dq
        v_t = dx - D * (D @ dx) / (D @ D)
        in_contact = r_f < r_fe
        f_n = self.stiffness * (r_f - r_fe) if in_contact else 0.0
        dhat = friction_direction(v_t, self.friction_smoothing)
        fric = self.mu * f_n * dhat  # on the robot: -mu |f_n| dhat for f_n < 0
        F = D * f_n - fric
        return {
            "f_n": float(f_n),
            "F": F,
            "in_contact": bool(in_contact),
            "r_f": float(r_f),
            "r_fe": r_fe,
            "x": x,
            "v_t": v_t,
            "J": J,
            "friction": fric,
        }

    def measure_force(self, t: float, q, dq) -> float:
        r"""Measured :math:`f_n` [N]: the true force plus seeded noise (``force_noise_std``)."""
        return self.contact(t, q, dq)["f_n"] + self._noise()

    def _noise(self) -> float:
        if self.force_noise_std > 0:
            return float(self.rng.normal(0.0, self.force_noise_std))
        return 0.0

    def acceleration(self, t: float, q, dq, u) -> np.ndarray:
        r""":math:`\ddot q` [rad/s²] from ``pin.aba`` with :math:`\tau = u - J^T F + \tau_d`."""
        c = self.contact(t, q, dq)
        tau = u - c["J"].T @ c["F"]
        if self.joint_friction:
            tau = tau - self.model.damping * dq - self.model.friction * np.sign(dq)
        if self.disturbance is not None:
            w = np.asarray(self.disturbance(t, q, dq), dtype=float).reshape(-1)
            if w.shape != (self.nv,) or not np.all(np.isfinite(w)):
                raise NonFiniteError(f"disturbance must return a finite ({self.nv},) torque; got {w}")
            tau = tau + w
        return pin.aba(self.model, self.data, q, dq, tau).copy()

    def step(self, t: float, q, dq, u, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of length ``dt`` [s] with ``u`` held; positions advanced by ``pin.integrate``."""
        q, dq, u = self._check(q, dq, u)
        m, f = self.model, self.acceleration
        return rk4_step(
            lambda tt, qq, vv: f(tt, qq, vv, u), lambda qq, dv: pin.integrate(m, qq, dv), t, q, dq, dt
        )

    def static_configuration(self, r_p, f_n: float, q_guess) -> np.ndarray:
        r"""Joint positions with the tip at :math:`r_p` pressed so that the static force is ``f_n`` [N].

        The tip sits at :math:`r_f = r_{fe}(0) + f_n/K_e` along the outer normal of the surface point
        (inverse kinematics by ``TaskSpace.configuration`` followed by a Newton step on :math:`x`).
        """
        if not (math.isfinite(f_n) and f_n <= 0):
            raise ParameterError(f"static contact force must be finite and <= 0 [N] (pushing); got {f_n}")
        q = self.kin.configuration(r_p, q_guess)
        x0 = self.surface.point(r_p)
        D = self.surface.gradient(x0)
        target = x0 + D * (self.r_fe(0.0) + f_n / self.stiffness)
        m, d = self.model, self.data
        for _ in range(50):
            pin.framesForwardKinematics(m, d, q)
            err = d.oMf[self._fid].translation[self._ax] - target
            if np.linalg.norm(err) < 1e-13:
                return q
            J = pin.computeFrameJacobian(m, d, q, self._fid, pin.LOCAL_WORLD_ALIGNED)[self._ax]
            q = q - np.linalg.solve(J, err)
        raise ParameterError(
            f"could not place the tip at {target.tolist()} (residual {np.linalg.norm(err):.3g} m)"
        )


def simulate_compliant(
    plant: CompliantPlant,
    controller,
    t_final: float,
    *,
    q0,
    dq0=None,
    control_dt: float = 1e-3,
    physics_dt: float = 2.5e-4,
    saturate: bool = True,
    progress: bool = False,
) -> Result:
    r"""Sampled-data loop: ZOH torque at ``control_dt``, RK4 plant at ``physics_dt``.

    At every :math:`t_k = k\,\Delta T` the controller receives the true :math:`q, \dot q` and the
    measured :math:`f_n` (a function of :math:`q` only, so no torque is needed before :math:`t = 0`)
    and returns :math:`u_k`, held on :math:`[t_k, t_{k+1})`.

    Args:
        plant: the :class:`CompliantPlant`.
        controller: an object with ``trajectory`` (``motion(t)``, ``force(t)``), ``reset(t0, q, dq,
            f_n)``, ``step(t, q, dq, f_n) -> u``, ``theta_hat`` and ``state()`` (e.g.
            :class:`~arc_pin.constrained.stiffness.StiffnessARC`).
        t_final: horizon [s].
        q0: initial joint positions [rad].
        dq0: initial joint velocities [rad/s] (default 0).
        control_dt: sampling period [s].
        physics_dt: RK4 step [s]; must divide ``control_dt``.
        saturate: clip the applied torque to the robot's ``effort_limit``.
        progress: print a progress indicator to stderr.

    Returns:
        a :class:`~arc_pin.simulation.result.Result`; ``internal`` holds ``f_n`` (measured) and
        ``f_n_true`` [N], ``f_nd`` [N] (the user's desired force), ``e_f`` [N], ``e_p`` [m], ``r_f``,
        ``r_fe`` [m], ``r`` (n,), ``dr`` (n,), ``in_contact`` (0/1) and the controller's ``state()``;
        ``meta["contact_lost_samples"]`` counts the samples without contact.

    Raises:
        TimingError: if ``physics_dt`` does not divide ``control_dt``.
        DivergenceError: if the state or the torque becomes non-finite.
    """
    ts, nsub = sample_grid(t_final, control_dt, physics_dt, strict_horizon=True)
    n = plant.nv
    q = np.array(q0, dtype=float)
    dq = np.zeros(n) if dq0 is None else np.array(dq0, dtype=float)
    plant._check(q, dq)
    limit = torque_limits([plant.robot])
    traj = controller.trajectory
    f_meas = plant.measure_force(0.0, q, dq)
    controller.reset(0.0, q, dq, f_meas)
    qd = q.copy()
    lost = 0
    first_loss = None

    def sample(k, t, state, u_held):
        nonlocal qd, lost, first_loss, f_meas
        q, dq = state
        c = plant.contact(t, q, dq)
        if k > 0:
            f_meas = c["f_n"] + plant._noise()
        if not c["in_contact"]:
            lost += 1
            if first_loss is None:
                first_loss = float(t)
        try:
            u_cmd = np.asarray(controller.step(t, q, dq, f_meas), dtype=float)
        except NonFiniteError as exc:
            raise DivergenceError(
                f"controller returned a non-finite torque at t = {t:.4f} s: {exc}", t=t, signal="u"
            ) from exc
        u = np.clip(u_cmd, -limit, limit) if saturate else u_cmd
        r_pd, dr_pd, _ = (np.atleast_1d(np.asarray(v, dtype=float)) for v in traj.motion(t))
        f_nd = float(traj.force(t)[0])
        s = plant.kin.evaluate(q, dq, check=False)
        try:
            qd = plant.kin.configuration(r_pd, qd)
            sd = plant.kin.evaluate(qd, np.zeros(n), check=False)
            dqd = sd.Jq_inv @ np.concatenate(([0.0], dr_pd))
        except ParameterError:
            dqd = np.full(n, np.nan)
        row = {
            "qd": qd,
            "dqd": dqd,
            "f_n": [f_meas],
            "f_n_true": [c["f_n"]],
            "f_nd": [f_nd],
            "e_f": [c["f_n"] - f_nd],
            "e_p": s.r[1:] - r_pd,
            "r_f": [c["r_f"]],
            "r_fe": [c["r_fe"]],
            "r": s.r,
            "dr": s.dr,
            "in_contact": [float(c["in_contact"])],
        }
        return u_cmd, u, row

    def advance(t, state, u):
        return plant.step(t, state[0], state[1], u, physics_dt)

    rec, internal = run_sampled(
        controller, ts, nsub, physics_dt, (q, dq), sample, advance, u_init=np.zeros(n), progress=progress
    )
    meta = {
        "experiment": "compliant",
        "robot": getattr(plant.robot, "name", ""),
        "control_dt": control_dt,
        "physics_dt": physics_dt,
        "stiffness": plant.stiffness,
        "mu": plant.mu,
        "friction_smoothing": plant.friction_smoothing,
        "force_noise_std": plant.force_noise_std,
        "saturate": bool(saturate),
        "t_final": t_final,
        "contact_lost_samples": int(lost),
        "first_contact_loss_t": first_loss,
    }
    return make_result(ts, rec, internal, meta)
