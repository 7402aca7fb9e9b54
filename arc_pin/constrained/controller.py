r"""Adaptive robust constrained motion and force control: the ARC law (8.15)–(8.44) of §8.1.2.

Motion (tangent coordinates :math:`r_p`) and force (normal multiplier :math:`\lambda`) are tracked
together. The motion sliding mode (8.15)–(8.17) is the chapter-7 dynamic sliding mode
(:class:`~arc_pin.control.sliding.DynamicCompensator`) on :math:`e_p = r_p - r_{pd}`:

.. math::
    \sigma_p = \dot e_p + y_p, \quad \dot z_p = A_p z_p + B_p e_p, \quad y_p = C_p z_p + D_p e_p,
    \quad C_p z_p(0) = -\dot e_p(0) - D_p e_p(0).

The force sliding mode (8.18)–(8.20) filters and integrates :math:`e_f = \lambda - \lambda_d`:

.. math::
    \dot z_f = -A_f z_f + A_f e_f, \quad I_f = \int_0^t e_f\,d\nu, \quad
    \sigma_f = C_f z_f + D_f I_f, \quad C_f A_f + D_f = K_f .

With :math:`\sigma = [\sigma_f; \sigma_p] = [0; \dot r_p] - z_r`, :math:`\dot\sigma = v - z_v` (8.22),

.. math::
    z_r = \begin{bmatrix} -\sigma_f \\ \dot r_{pd} - y_p \end{bmatrix}, \qquad
    z_v = \begin{bmatrix} K_f\lambda_d + C_f A_f z_f \\ \ddot r_{pd} - \dot y_p \end{bmatrix} \quad (8.23),

the control (8.27) and adaptation (8.42)–(8.44) are

.. math::
    u_r = f_c + Y_c\hat\theta_{c\pi} - \bar G_f\lambda - K_\sigma\sigma + \bar h(\sigma, h_s), \quad
    u = J_q^T u_r, \qquad \dot{\hat\theta}_c = -\Gamma Y_c^T\sigma,

with :math:`Y_c = Y_c(r_p, \dot r_p, z_r, z_v, \lambda)` of Property 6, the smoothly projected
estimate :math:`\hat\theta_{c\pi} = \pi(\hat\theta_c)` (3.54) (or the box projection (7.28)), the bound
(8.25) :math:`h_s = \lVert Y_c\rVert_2\,\theta_{cM} + \delta_p + \delta_\lambda|\lambda|` and a robust
term :math:`\bar h` satisfying (7.18) (default the modified boundary layer (7.22)). Switching the
adaptation off gives the deterministic robust controller (DRC) of §8.1.3.

Sampled-data implementation at ``control_dt``: at :math:`t_k` the law uses the measured
:math:`q, \dot q, \lambda`; then :math:`z_p` and :math:`z_f` advance by their exact ZOH
discretizations, :math:`I_f` and :math:`\hat\theta_c` by forward Euler.

Unlike the chapter-7 ``Controller`` protocol, ``reset`` and ``step`` take the measured normal force
``lam`` [N] as a fourth argument: the law needs it (force sensor, §8.1.1 assumptions).

Friction handling (Remark 28): ``friction="adaptive"`` (Case 3, §8.1.3) estimates
:math:`\mu` in :math:`\theta_c = [\theta; \mu]` from :math:`\lambda` alone; ``friction="measured"``
(Case 2, (8.48)–(8.51)) uses a measured total contact force (wrist force/torque sensor): its tangential
part :math:`F_t` enters as :math:`J_x^{-T}F_t` and only :math:`\theta` is estimated, with
:math:`\tau = Y_\theta^T\sigma`. Then ``step`` needs ``F_t=`` (the tangential force the robot exerts
on the surface, (n0,) [N], in the surface's axes).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from arc_pin.constrained.checks import as_gain_matrix, as_vector, gain_diagonal, gain_scalar
from arc_pin.constrained.model import ConstrainedModel
from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import GainError, NonFiniteError, NotResetError, ShapeError, TimingError
from arc_pin.protocols import Measurement

__all__ = ["MotionForceTrajectory", "ConstrainedARC"]


@dataclass
class MotionForceTrajectory:
    r"""Desired motion :math:`r_{pd}(t)` along the surface and desired normal force :math:`\lambda_d(t)`.

    Attributes:
        motion: ``t -> (r_pd, dr_pd, ddr_pd)``, each (n-1,) [m], [m/s], [m/s²].
        force: ``t -> lam_d`` (1,) [N] (negative = pushing, (8.57)).
    """

    motion: Callable[[float], tuple]
    force: Callable[[float], np.ndarray]


class ConstrainedARC:
    r"""The ARC law (8.27) with adaptation (8.44); ``adapt=False`` gives the DRC of §8.1.3.

    Args:
        model: the *nominal* :class:`~arc_pin.constrained.model.ConstrainedModel` (its ``space``
            defines θ; its ``K_f``, ``G_f`` are (8.11)'s).
        trajectory: a :class:`MotionForceTrajectory`.
        compensator: motion sliding mode (8.16), a ``DynamicCompensator`` with ``nv = n - 1``.
        A_f: :math:`\alpha_f > 0` [1/s] (8.18).
        C_f: :math:`c_f \ge 0` (8.19).
        D_f: :math:`d_f \ge 0` (8.19); :math:`C_f A_f + D_f = K_f` is required (relative 1e-9).
        K_sigma: :math:`K_\sigma` s.p.d. (n, n) or diagonal.
        theta_c0: initial :math:`\hat\theta_c = [\hat\theta; \hat\mu]` (p + 1,).
        lower, upper: :math:`\theta_{c,min}, \theta_{c,max}` (p + 1,).
        eps_theta: projection margin :math:`\varepsilon_\theta` (scalar or (p + 1,)).
        gamma: :math:`\Gamma` diagonal (p + 1,) or scalar, > 0.
        delta_p: :math:`\delta_p \ge 0` [N] of (8.25).
        delta_lam: :math:`\delta_\lambda \ge 0` of (8.25).
        robust: a robust term ``(sigma, h_s) -> h_bar`` (``ModifiedBoundaryLayer``, ``TanhRobust``,
            ``NoRobust``); default (7.22) with :math:`K_s = 100 I`, :math:`\Delta = 20`.
        adapt: ``False`` freezes :math:`\hat\theta_c` (DRC).
        projection: ``"smooth"`` ((3.54), §8.1.3) or ``"box"`` ((7.28)).
        control_dt: sampling period [s].
        friction: ``"adaptive"`` (θ_c = [θ; μ], Case 3) or ``"measured"`` (θ only, measured
            :math:`F_t`, Case 2 (8.48)–(8.51)); with ``"measured"`` the bounds, ``theta_c0`` and
            ``gamma`` have the length of θ.
    """

    def __init__(
        self,
        model: ConstrainedModel,
        trajectory: MotionForceTrajectory,
        *,
        compensator: DynamicCompensator,
        A_f=10.0,
        C_f=0.001,
        D_f=0.01,
        K_sigma=1000.0,
        theta_c0,
        lower,
        upper,
        eps_theta=0.01,
        gamma=1.0,
        delta_p=0.0,
        delta_lam=0.0,
        robust=None,
        adapt: bool = True,
        projection: str = "smooth",
        control_dt: float = 5e-3,
        friction: str = "adaptive",
    ):
        self.model = model
        self.trajectory = trajectory
        self.nv = n = model.nv
        if not isinstance(compensator, DynamicCompensator) or compensator.nv != n - 1:
            raise GainError(f"compensator must be a DynamicCompensator with nv = n - 1 = {n - 1}")
        self.comp = compensator
        self.A_f = gain_scalar("A_f", A_f, strict=True)
        self.C_f = gain_scalar("C_f", C_f, strict=False)
        self.D_f = gain_scalar("D_f", D_f, strict=False)
        K_f = float(model.K_f[0])
        if abs(self.C_f * self.A_f + self.D_f - K_f) > 1e-9 * K_f:
            raise GainError(
                f"force sliding mode (8.19) needs C_f A_f + D_f = K_f; got "
                f"{self.C_f} * {self.A_f} + {self.D_f} = {self.C_f * self.A_f + self.D_f} != "
                f"K_f = {K_f}"
            )
        self.K_f = K_f
        self.K_sigma = as_gain_matrix("K_sigma", K_sigma, n)
        if friction not in ("adaptive", "measured"):
            raise GainError(f"friction must be 'adaptive' (Case 3) or 'measured' (Case 2); got {friction!r}")
        self.friction = friction
        p = model.p if friction == "adaptive" else model.p - 1
        self.theta_c0 = as_vector(theta_c0, p, "theta_c0")
        self.proj: SmoothProjection | BoxProjection
        if projection == "smooth":
            smooth = SmoothProjection(lower, upper, eps_theta)
            self.proj, margin = smooth, smooth.eps
        elif projection == "box":
            box = BoxProjection(lower, upper)
            self.proj, margin = box, np.zeros(p)
            if not box.contains(self.theta_c0):
                raise GainError(
                    f"theta_c0 = {self.theta_c0.tolist()} must lie in the box for projection='box'"
                )
        else:
            raise GainError(f"projection must be 'smooth' or 'box'; got {projection!r}")
        self.projection = projection
        if self.proj.lower.shape != (p,):
            raise ShapeError(f"bounds must have shape ({p},) = [theta; mu]; got {self.proj.lower.shape}")
        self.theta_cM = float(np.linalg.norm(self.proj.upper - self.proj.lower + margin))
        self.gamma = gain_diagonal("adaptation rates gamma", gamma, p)
        self.delta_p = gain_scalar("delta_p", delta_p, strict=False)
        self.delta_lam = gain_scalar("delta_lam", delta_lam, strict=False)
        self.robust = (
            robust if robust is not None else ModifiedBoundaryLayer(np.full(n, 100.0), 20.0, 1.0, 0.5)
        )
        self.adapt = bool(adapt)
        if not (np.isfinite(control_dt) and control_dt > 0):
            raise TimingError(f"control_dt must be > 0 [s]; got {control_dt}")
        self.control_dt = float(control_dt)
        self._Ad, self._Bd = compensator.discretize(self.control_dt)
        self._af = float(np.exp(-self.A_f * self.control_dt))
        self._ready = False
        self.theta_hat = self.theta_c0.copy()
        self._last: dict[str, np.ndarray] = {}

    @property
    def theta_hat_pi(self) -> np.ndarray:
        r"""The estimate used by the law.

        :math:`\hat\theta_{c\pi} = \pi(\hat\theta_c)` (smooth), or :math:`\hat\theta_c` itself (box).
        """
        if isinstance(self.proj, SmoothProjection):
            return self.proj(self.theta_hat)
        return self.theta_hat.copy()

    def reset(self, t0: float, y: Measurement) -> None:
        r"""Set the initial states from the first measurement ``y = (q, dq, [λ, F_t])``.

        :math:`z_p(0)` from (8.17) (so :math:`\sigma_p(0) = 0`), :math:`z_f = I_f = 0` (so
        :math:`\sigma_f(0) = 0`), :math:`\hat\theta_c = \hat\theta_c(0)`. λ [N] is checked only.
        """
        n = self.nv
        q = as_vector(y.q, self.model.model.nq, "q")
        dq = as_vector(y.dq, n, "dq")
        as_vector(_force(y)[:1], 1, "lambda")
        s = self.model.kin.evaluate(q, dq)
        r_pd, dr_pd, _ = self.trajectory.motion(float(t0))
        e_p = s.r[1:] - np.atleast_1d(r_pd)
        de_p = s.dr[1:] - np.atleast_1d(dr_pd)
        self.z_p = self.comp.initial_state(e_p, de_p)
        self.z_f = 0.0
        self.I_f = 0.0
        self.theta_hat = self.theta_c0.copy()
        self._ready = True

    def step(self, t: float, y: Measurement) -> np.ndarray:
        r"""Torque :math:`u = J_q^T u_r` (8.27) [N·m] at the measured state and force; advances the states.

        ``y.force`` is :math:`[\lambda, F_t]`: the normal force [N] and, for ``friction="measured"``
        (Case 2), the measured tangential force :math:`F_t` (n0,) [N] (what
        :class:`~arc_pin.constrained.plant.ConstrainedPlant` measures).
        """
        if not self._ready:
            raise NotResetError("ConstrainedARC.step called before reset(t0, y)")
        n = self.nv
        q = as_vector(y.q, self.model.model.nq, "q")
        dq = as_vector(y.dq, n, "dq")
        force = _force(y)
        lam_v = as_vector(force[:1], 1, "lambda")
        F_t = None
        if self.friction == "measured":
            if force.size == 1:
                raise ShapeError(
                    "friction='measured' (Case 2) needs the measured tangential force: y.force = [λ, F_t]"
                )
            F_t = as_vector(force[1:], self.model.kin.surface.dim, "F_t")
        if not np.isfinite(t):
            raise NonFiniteError(f"t must be finite; got {t}")
        s = self.model.kin.evaluate(q, dq, check=False)
        r_pd, dr_pd, ddr_pd = (np.atleast_1d(np.asarray(v, dtype=float)) for v in self.trajectory.motion(t))
        lam_d = float(np.atleast_1d(self.trajectory.force(t))[0])
        e_p = s.r[1:] - r_pd
        de_p = s.dr[1:] - dr_pd
        e_f = float(lam_v[0]) - lam_d
        sigma_p, z_pr, z_vp = self.comp.reference(self.z_p, e_p, de_p, dr_pd, ddr_pd)
        sigma_f = self.C_f * self.z_f + self.D_f * self.I_f
        z_r = np.concatenate(([-sigma_f], z_pr))
        z_v = np.concatenate(([self.K_f * lam_d + self.C_f * self.A_f * self.z_f], z_vp))
        sigma = np.concatenate(([sigma_f], sigma_p))
        f_c, Y_c = self.model.regressor(q, dq, z_r, z_v, lam_v, state=s)
        if self.friction == "measured":  # (8.50): B lambda = J_x^-T F_t is measured, estimate theta only
            f_c = f_c + s.Jx_invT @ F_t
            Y_c = Y_c[:, :-1]
        th_pi = self.theta_hat_pi
        h_s = float(np.linalg.norm(Y_c, 2)) * self.theta_cM + self.delta_p + self.delta_lam * abs(lam_v[0])
        h_bar = self.robust(sigma, h_s)
        u_r = f_c + Y_c @ th_pi - self.K_sigma @ sigma + h_bar
        u_r[0] -= float(self.model.G_f[0]) * lam_v[0]
        u = s.Jq.T @ u_r
        if not np.all(np.isfinite(u)):
            raise NonFiniteError(f"non-finite torque at t = {t}: u = {u} (check gains and the workspace)")
        self._last = {
            "sigma": sigma,
            "e_p": e_p,
            "e_f": np.array([e_f]),
            "z_p": np.atleast_1d(self.z_p).copy(),
            "z_f": np.array([self.z_f]),
            "I_f": np.array([self.I_f]),
            "h_s": np.array([h_s]),
            "theta_hat_pi": th_pi,
            "u_r": u_r,
        }
        # --- advance the controller states to t + dt ---------------------------------------------
        dt = self.control_dt
        if self.comp.nc:
            self.z_p = self._Ad @ self.z_p + self._Bd @ e_p
        self.z_f = self._af * self.z_f + (1.0 - self._af) * e_f
        self.I_f += dt * e_f
        if self.adapt:
            rate = -self.gamma * (Y_c.T @ sigma)
            if isinstance(self.proj, BoxProjection):
                self.theta_hat = self.proj.step(self.theta_hat, self.proj.rate(self.theta_hat, rate), dt)
            else:
                self.theta_hat = self.theta_hat + dt * rate
        return u

    def state(self) -> dict[str, np.ndarray]:
        """Internal signals of the last step: sigma, e_p, e_f, z_p, z_f, I_f, h_s, theta_hat_pi, u_r."""
        return {k: np.array(v, copy=True) for k, v in self._last.items()}

    def signals(self) -> dict[str, np.ndarray]:
        """``theta_hat`` (after the step's update, as recorded) followed by :meth:`state`."""
        return {"theta_hat": np.array(self.theta_hat, dtype=float).reshape(-1), **self.state()}


def _force(y: Measurement) -> np.ndarray:
    """The measured force of ``y`` as a float vector (ShapeError when the plant measured none)."""
    if y.force is None:
        raise ShapeError("the constrained law needs a measured contact force (y.force); got none")
    return np.asarray(y.force, dtype=float).reshape(-1)
