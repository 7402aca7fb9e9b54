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
frame in ``LOCAL_WORLD_ALIGNED``, rows of the surface's world axes). :class:`CompliantPlant` is a
:class:`~arc_pin.protocols.Plant` for :func:`arc_pin.simulate`, which holds the torque (ZOH) over each
control period ``control_dt`` while the plant integrates RK4 at ``physics_dt``; the controller is given
:math:`q, \dot q` and the measured :math:`f_n` (``Measurement.force`` = :math:`[f_n]`, optionally
with the force sensor's seeded Gaussian noise) — :math:`\dot f_n` is not measured. Contact loss is
allowed; it is counted and reported (``meta["contact_lost_samples"]``, ``first_contact_loss_t``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pinocchio as pin

from arc_pin._checks import effort_limits
from arc_pin.constrained.checks import as_vectors
from arc_pin.constrained.model import TaskSpace, friction_direction
from arc_pin.constrained.surface import Surface
from arc_pin.errors import NonFiniteError, ParameterError, ShapeError
from arc_pin.protocols import Measurement
from arc_pin.simulation.integrators import arm_state_add, rk4

__all__ = ["CompliantPlant"]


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
        robot: the *true* robot (:class:`arc_pin.robots.Robot`).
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
        saturate: clip the applied torque to the robot's ``effort_limit``.

    ``reset(t0, (q, dq))`` sets the state (``dq = None``: at rest). ``record(t, y, trajectory)``
    adds, against a :class:`~arc_pin.constrained.stiffness.CompliantTrajectory`, ``qd``, ``dqd``
    (inverse kinematics of the desired point; NaN velocity where it fails), ``f_n`` (measured),
    ``f_n_true``, ``f_nd`` [N], ``e_f`` [N], ``e_p`` [m], ``r_f``, ``r_fe`` [m], ``r``, ``dr`` and
    ``in_contact`` (0/1).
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
        saturate: bool = True,
    ):
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.kin = TaskSpace(robot, surface, frame=frame, axes=axes)
        self.surface = surface
        self.nv = self.model.nv
        self.stiffness = _finite_pos("stiffness K_e [N/m]", stiffness)
        self._r_fe: Callable[[float], float] | None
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
        self.nu = self.nv
        self.saturate_enabled = bool(saturate)
        self.effort_limit = effort_limits(robot.effort_limit)
        self._add = arm_state_add(self.model)
        self.reset(0.0, (pin.neutral(self.model), None))

    def r_fe(self, t: float) -> float:
        r"""Equilibrium :math:`r_{fe}(t)` [m] of the undeformed environment."""
        if self._r_fe is None:
            assert self.r_fe_constant is not None  # one of the two is set in __init__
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

    def advance(self, t: float, q, dq, u, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q, dq)`` after one RK4 step of length ``dt`` [s] with ``u`` held (pure; ``pin.integrate``)."""
        q, dq, u = self._check(q, dq, u)
        nq, acc = self.model.nq, self.acceleration

        def f(tt: float, x: np.ndarray) -> np.ndarray:
            return np.concatenate((x[nq:], acc(tt, x[:nq], x[nq:], u)))

        x = rk4(f, t, np.concatenate((q, dq)), dt, self._add)
        return x[:nq], x[nq:]

    # -- the Plant protocol -------------------------------------------------------------------------
    def reset(self, t0: float, state0: object = None) -> None:
        """Time ``t0`` [s] and the state ``state0 = (q, dq)`` [rad, rad/s] (``dq = None``: at rest)."""
        try:
            q, dq = cast("tuple[Any, Any]", state0)
        except (TypeError, ValueError):
            raise ShapeError("CompliantPlant.reset needs state0 = (q, dq)") from None
        self._q, self._dq = (
            np.array(v, dtype=float) for v in self._check(q, np.zeros(self.nv) if dq is None else dq)
        )
        self._t = float(t0)
        self._qd = self._q.copy()  # warm start of the inverse kinematics of the records
        self._c: dict | None = None
        self._f_meas = math.nan
        self.contact_lost_samples = 0
        self.first_contact_loss_t: float | None = None

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """``clip(u, -effort_limit, effort_limit)`` [N·m] (``u`` itself with ``saturate=False``)."""
        return np.clip(u, -self.effort_limit, self.effort_limit) if self.saturate_enabled else u

    def step(self, t: float, u: np.ndarray, dt: float) -> None:
        """Integrate over ``[t, t + dt]`` with the applied torque ``u`` [N·m] held."""
        self._q, self._dq = self.advance(t, self._q, self._dq, u, dt)
        self._t, self._c = t + dt, None

    def measure(self) -> Measurement:
        """``(q, dq, [f_n])``: the joint state and the force sensor's :math:`f_n` [N] (with its noise)."""
        self._c = self.contact(self._t, self._q, self._dq)
        self._f_meas = self._c["f_n"] + self._noise()
        return Measurement(self._q.copy(), self._dq.copy(), np.array([self._f_meas]))

    @property
    def state(self) -> np.ndarray:
        """The true state ``[q, dq]`` (nq + nv,) as a flat copy."""
        return np.concatenate((self._q, self._dq))

    def record(self, t: float, y: Measurement, trajectory) -> dict:
        """What a run records at ``t`` against ``trajectory`` (``motion(t)``, ``force(t)``), see the class."""
        c = self._c if self._c is not None else self.contact(t, self._q, self._dq)
        if not c["in_contact"]:
            self.contact_lost_samples += 1
            if self.first_contact_loss_t is None:
                self.first_contact_loss_t = float(t)
        n = self.nv
        r_pd, dr_pd, _ = (np.atleast_1d(np.asarray(v, dtype=float)) for v in trajectory.motion(t))
        f_nd = float(trajectory.force(t)[0])
        s = self.kin.evaluate(self._q, self._dq, check=False)
        try:
            self._qd = self.kin.configuration(r_pd, self._qd)
            sd = self.kin.evaluate(self._qd, np.zeros(n), check=False)
            dqd = sd.Jq_inv @ np.concatenate(([0.0], dr_pd))
        except ParameterError:
            dqd = np.full(n, np.nan)
        return {
            "qd": self._qd,
            "dqd": dqd,
            "f_n": [self._f_meas],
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

    def describe(self) -> dict:
        """JSON-able settings and the contact-loss counts of the last run (for the result's ``meta``)."""
        return {
            "experiment": "compliant",
            "robot": getattr(self.robot, "name", ""),
            "stiffness": self.stiffness,
            "mu": self.mu,
            "friction_smoothing": self.friction_smoothing,
            "force_noise_std": self.force_noise_std,
            "saturate": self.saturate_enabled,
            "contact_lost_samples": int(self.contact_lost_samples),
            "first_contact_loss_t": self.first_contact_loss_t,
        }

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
