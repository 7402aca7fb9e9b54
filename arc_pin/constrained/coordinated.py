r"""Coordinated ARC of several arms holding an object: the law (8.86)–(8.87) of §8.2.

In the transformed model (8.83) of :class:`~arc_pin.constrained.multiarm.MultiArmSystem` the internal
force :math:`f = f_{int} \in \mathbb{R}^m` enters exactly like :math:`\lambda` in (8.8), so the §8.1
design applies with :math:`\lambda \to f` and vector force channels (diagonal gains):

.. math::
    \dot z_f = -A_f z_f + A_f e_f,\quad I_f = \int e_f,\quad \sigma_f = C_f z_f + D_f I_f,\quad
    C_fA_f + D_f = K_f\quad (8.18)\text{–}(8.20),

    z_r = \begin{bmatrix}-\sigma_f\\ \dot r_{pd} - y_p\end{bmatrix},\quad
    z_v = \begin{bmatrix}K_f f_d + C_fA_f z_f\\ \ddot r_{pd} - \dot y_p\end{bmatrix}\quad (8.87),

    u_r = f_c + Y_c\hat\theta_\pi - \bar G_f f - K_\sigma\sigma + \bar h,\quad u = J_q^Tu_r,\quad
    \dot{\hat\theta} = -\Gamma Y_c^T\sigma\quad (8.86),\ (8.44),

with the motion sliding mode (8.15)–(8.17) on the object position :math:`e_p = r_p - r_{pd}` (the
chapter-7 :class:`~arc_pin.control.sliding.DynamicCompensator`), :math:`\theta = [\theta_1; \dots;
\theta_k; m_0]` (arm and object parameters), the smooth projection (3.54) and
:math:`h_s = \lVert Y_c\rVert\theta_M + \delta_p` in the robust term (7.18). No environment contact
(:math:`n_c = 0`), hence no friction column. ``adapt=False`` gives the DRC.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from arc_pin.constrained.checks import as_gain_matrix, as_vector, as_vectors, gain_diagonal
from arc_pin.constrained.multiarm import MultiArmSystem
from arc_pin.control.projection import SmoothProjection
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import GainError, NonFiniteError, NotResetError, ShapeError, TimingError
from arc_pin.protocols import Measurement

__all__ = ["ObjectTrajectory", "CoordinatedARC"]


@dataclass
class ObjectTrajectory:
    r"""Desired object motion and internal force.

    Attributes:
        motion: ``t -> (x_d, dx_d, ddx_d)`` (n0,) each [m], [m/s], [m/s²].
        force: ``t -> f_intd`` (m,) [N].
    """

    motion: Callable[[float], tuple]
    force: Callable[[float], np.ndarray]


class CoordinatedARC:
    r"""The coordinated motion/internal-force ARC law (8.86)–(8.87); ``adapt=False`` gives the DRC.

    Args:
        system: the *nominal* :class:`MultiArmSystem` (with ``spaces``; its ``object_mass`` is unused).
        trajectory: an :class:`ObjectTrajectory`.
        compensator: object-motion sliding mode, ``DynamicCompensator`` with ``nv = n0``.
        K_f, A_f, C_f, D_f, G_f: force-loop gains (scalars or (m,)), :math:`C_fA_f + D_f = K_f`.
        K_sigma: :math:`K_\sigma` (scalar, (n_s,) diagonal or (n_s, n_s) s.p.d.) [N·s/m].
        theta0, lower, upper: initial estimate and bounds of θ (p,).
        eps_theta: smooth-projection margin.
        gamma: adaptation rates (scalar or (p,)).
        delta_p: :math:`\delta_p \ge 0` [N] in :math:`h_s`.
        robust: robust term ``(sigma, h_s) -> h_bar`` (default (7.22), :math:`K_s = 100I`,
            :math:`\Delta = 2`).
        adapt: adaptation on (ARC) or off (DRC).
        control_dt: sampling period [s].
    """

    def __init__(
        self,
        system: MultiArmSystem,
        trajectory: ObjectTrajectory,
        *,
        compensator: DynamicCompensator,
        K_f=0.02,
        A_f=10.0,
        C_f=0.001,
        D_f=0.01,
        G_f=0.0,
        K_sigma=1000.0,
        theta0,
        lower,
        upper,
        eps_theta=0.01,
        gamma=1.0,
        delta_p=0.0,
        robust=None,
        adapt=True,
        control_dt=1e-3,
    ):
        self.system = system
        self.trajectory = trajectory
        self.ns = ns = system.ns
        self.nv = ns
        self.m = m = system.m
        if system.spaces is None:
            raise GainError("CoordinatedARC needs a MultiArmSystem with parameter spaces (spaces=...)")
        if not isinstance(compensator, DynamicCompensator) or compensator.nv != system.n0:
            raise GainError(f"compensator must be a DynamicCompensator with nv = n0 = {system.n0}")
        self.comp = compensator
        self.K_f = gain_diagonal("K_f", K_f, m, strict=True)
        self.A_f = gain_diagonal("A_f", A_f, m, strict=True)
        self.C_f = gain_diagonal("C_f", C_f, m, strict=False)
        self.D_f = gain_diagonal("D_f", D_f, m, strict=False)
        self.G_f = gain_diagonal("G_f", G_f, m, strict=False)
        if np.any(np.abs(self.C_f * self.A_f + self.D_f - self.K_f) > 1e-9 * self.K_f):
            raise GainError(
                f"force sliding mode (8.19) needs C_f A_f + D_f = K_f; got {self.C_f * self.A_f + self.D_f}"
                f" != {self.K_f}"
            )
        self.K_sigma = as_gain_matrix("K_sigma", K_sigma, ns)
        p = system.p
        self.proj = SmoothProjection(lower, upper, eps_theta)
        if self.proj.lower.shape != (p,):
            raise ShapeError(
                f"bounds must have shape ({p},) = [theta_1..theta_k; m0]; got {self.proj.lower.shape}"
            )
        self.theta0 = as_vector(theta0, p, "theta0")
        self.theta_M = float(np.linalg.norm(self.proj.upper - self.proj.lower + self.proj.eps))
        self.gamma = gain_diagonal("gamma", gamma, p, strict=True)
        self.delta_p = float(gain_diagonal("delta_p", delta_p, 1, strict=False)[0])
        self.robust = (
            robust if robust is not None else ModifiedBoundaryLayer(np.full(ns, 100.0), 2.0, 1.0, 0.5)
        )
        self.adapt = bool(adapt)
        if not (math.isfinite(control_dt) and control_dt > 0):
            raise TimingError(f"control_dt must be > 0 [s]; got {control_dt}")
        self.control_dt = float(control_dt)
        self._Ad, self._Bd = compensator.discretize(self.control_dt)
        self._af = np.exp(-self.A_f * self.control_dt)
        self.theta_hat = self.theta0.copy()
        self._ready = False
        self._last: dict[str, np.ndarray] = {}

    def _check(self, q, dq, f):
        return as_vectors((q, self.ns, "q"), (dq, self.ns, "dq"), (f, self.m, "f_int"))

    def reset(self, t0: float, y: Measurement) -> None:
        r"""Initial states: :math:`z_p(0)` from (8.17), :math:`z_f = I_f = 0` (so :math:`\sigma_f(0) = 0`).

        ``y = (q, dq, f_int)``: the stacked joint state and the measured internal force (m,) [N].
        """
        q, dq, _ = self._check(y.q, y.dq, y.force)
        s = self.system.evaluate(q, dq)
        x_d, dx_d, _ = (np.atleast_1d(v) for v in self.trajectory.motion(float(t0)))
        m = self.m
        self.z_p = self.comp.initial_state(s.r[m:] - x_d, s.dr[m:] - dx_d)
        self.z_f = np.zeros(m)
        self.I_f = np.zeros(m)
        self.theta_hat = self.theta0.copy()
        self._ready = True

    def step(self, t: float, y: Measurement) -> np.ndarray:
        r"""Torque :math:`u = J_q^Tu_r` (8.86) [N·m] at the measured state and internal force ``y.force``."""
        if not self._ready:
            raise NotResetError("CoordinatedARC.step called before reset(t0, y)")
        q, dq, f = self._check(y.q, y.dq, y.force)
        m = self.m
        s = self.system.evaluate(q, dq, check=False)
        x_d, dx_d, ddx_d = (np.atleast_1d(np.asarray(v, dtype=float)) for v in self.trajectory.motion(t))
        f_d = np.atleast_1d(np.asarray(self.trajectory.force(t), dtype=float))
        e_p = s.r[m:] - x_d
        de_p = s.dr[m:] - dx_d
        e_f = f - f_d
        sigma_p, z_pr, z_vp = self.comp.reference(self.z_p, e_p, de_p, dx_d, ddx_d)
        sigma_f = self.C_f * self.z_f + self.D_f * self.I_f
        z_r = np.concatenate((-sigma_f, z_pr))
        z_v = np.concatenate((self.K_f * f_d + self.C_f * self.A_f * self.z_f, z_vp))
        sigma = np.concatenate((sigma_f, sigma_p))
        f_c, Y_c = self.system.regressor(s, z_r, z_v, f, self.K_f, self.G_f)
        th_pi = self.proj(self.theta_hat)
        h_s = float(np.linalg.norm(Y_c, 2)) * self.theta_M + self.delta_p
        u_r = f_c + Y_c @ th_pi - self.K_sigma @ sigma + self.robust(sigma, h_s)
        u_r[:m] -= self.G_f * f
        u = s.Jq.T @ u_r
        if not np.all(np.isfinite(u)):
            raise NonFiniteError(f"non-finite torque at t = {t}: u = {u}")
        self._last = {
            "sigma": sigma,
            "e_p": e_p,
            "e_f": e_f,
            "z_f": self.z_f.copy(),
            "I_f": self.I_f.copy(),
            "h_s": np.array([h_s]),
            "theta_hat_pi": th_pi,
            "u_r": u_r,
        }
        dt = self.control_dt
        if self.comp.nc:
            self.z_p = self._Ad @ self.z_p + self._Bd @ e_p
        self.z_f = self._af * self.z_f + (1.0 - self._af) * e_f
        self.I_f = self.I_f + dt * e_f
        if self.adapt:
            self.theta_hat = self.theta_hat - dt * self.gamma * (Y_c.T @ sigma)
        return u

    def state(self) -> dict[str, np.ndarray]:
        """Internal signals of the last step (sigma, e_p, e_f, z_f, I_f, h_s, theta_hat_pi, u_r)."""
        return {k: np.array(v, copy=True) for k, v in self._last.items()}

    def signals(self) -> dict[str, np.ndarray]:
        """``theta_hat`` (after the step's update, as recorded) followed by :meth:`state`."""
        return {"theta_hat": np.array(self.theta_hat, dtype=float).reshape(-1), **self.state()}
