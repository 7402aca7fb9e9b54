r"""ARC motion and force tracking on an environment of unknown stiffness: §8.3, (8.103)–(8.143).

The environment (8.95) is :math:`f_n = K_e(r_f - r_{fe})`, i.e. :math:`r_f = K_f f_n + r_{fe}` with
the unknown compliance :math:`K_f = K_e^{-1}`. With the states :math:`x_1 = [f_n; r_p]`,
:math:`x_2 = \dot r` (8.103)–(8.105) the system has relative degree two from :math:`u_r` to
:math:`f_n` and is designed by the two-step backstepping of chapter 6. Only :math:`q, \dot q` and
:math:`f_n` are measured. This module implements the scalar case :math:`m = 1` (one contact
direction, e.g. a wall :class:`~arc_pin.constrained.surface.Plane` for the planar SCARA).

**Force layer** (8.108)–(8.119), with :math:`\theta_f = K_f` [m/N]:

.. math::
    \dot I_f = e_f,\quad \sigma_f = e_f + D_1 I_f,\quad I_f(0) = -D_1^{-1}e_f(0)\ \text{(U15)},\quad
    \eta = \dot f_{nd} - D_1 e_f,

    u_f = \hat\theta_{f\pi}\,\eta - D_2\sigma_f + u_{fs},\qquad
    u_{fs} = -\frac{h_f^2}{4\varepsilon_f}\sigma_f,\quad h_f^2 = \theta_{fM}^2\eta^2 + \delta_f^2,

where :math:`\hat\theta_{f\pi} = \pi(\hat\theta_f)` is the smooth projection (3.54). The robust term
is the quadratic one: it satisfies (7.18) with accuracy :math:`\varepsilon_f`
(:math:`h_f|\sigma_f| - h_f^2\sigma_f^2/(4\varepsilon_f) \le \varepsilon_f`) and is a polynomial in
:math:`(\eta, \sigma_f)`, so its derivatives are exact;
:math:`h_f \ge |\tilde\Delta_1 - \eta\tilde\theta_{f\pi}|` (8.115) with :math:`\theta_{fM}` the width
of the projected range and :math:`\delta_f \ge |\dot r_{fe}|`.
Adaptation function (8.119) :math:`\tau_f = w_f\eta\sigma_f`, law
:math:`\dot{\hat\theta}_f = -\Gamma_f\tau_f`.

**Motion layer** (8.120)–(8.124): the chapter-7 dynamic sliding mode
(:class:`~arc_pin.control.sliding.DynamicCompensator`) on :math:`e_p = r_p - r_{pd}`,
:math:`\sigma_p = \dot e_p + y_p`, target :math:`u_p = \dot r_{pd} - y_p`, :math:`V_p = \tfrac12
x_{\sigma p}^TP_{\sigma p}x_{\sigma p}`, :math:`x_{\sigma p} = [z_p; e_p]`.

**Second layer** (8.125)–(8.142): :math:`z_2 = \dot r - u_{1d}`, :math:`u_{1d} = [u_f; u_p]`. Since
:math:`\dot\eta = \ddot f_{nd} + D_1\dot f_{nd} - D_1\dot f_n` and :math:`\dot\sigma_f = \dot f_n - \eta`,

.. math::
    \dot u_f = Y_1 + Y_2\dot f_n,\quad
    Y_1 = \frac{\partial u_f}{\partial\eta}(\ddot f_{nd} + D_1\dot f_{nd})
          - \frac{\partial u_f}{\partial\sigma_f}\eta
          + \frac{\partial u_f}{\partial\hat\theta_f}\dot{\hat\theta}_f,\quad
    Y_2 = -\frac{\partial u_f}{\partial\eta}D_1 + \frac{\partial u_f}{\partial\sigma_f}
    \quad (8.127)\text{–}(8.128),

with, for the law above (:math:`u_f` has no explicit time dependence),
:math:`\partial u_f/\partial\eta = \hat\theta_{f\pi} - \theta_{fM}^2\eta\sigma_f/(2\varepsilon_f)`,
:math:`\partial u_f/\partial\sigma_f = -D_2 - h_f^2/(4\varepsilon_f)`,
:math:`\partial u_f/\partial\hat\theta_f = \pi'(\hat\theta_f)\eta`, and
:math:`\dot{\hat\theta}_f` the **value of the adaptation law** actually applied (U14: then the term
:math:`(\partial u_f/\partial\hat\theta_f)(\dot{\hat\theta}_f - \dot{\hat\theta}_{f,law})` of (8.127)
vanishes identically). The unmeasured :math:`\dot f_n = K_e\dot r_f` (constant :math:`r_{fe}`) enters
through :math:`M_r[Y_2\dot r_f; 0]K_e = Y_\vartheta\vartheta` (8.131): :math:`M_r a` is linear in
:math:`\theta` (:math:`M_r a = f_{0a} + Y_a\theta`), so :math:`\vartheta = [K_e\theta; K_e]`
(:math:`p + 1` products of robot parameters and stiffness) and :math:`Y_\vartheta = [Y_a, f_{0a}]`.
:math:`\vartheta` is estimated **on its own** with the projection Proj (7.28) inside the box of the
products of the bounds (it is not tied to :math:`1/\hat\theta_f\cdot\hat\theta`; that is allowed by
(8.142), which adapts :math:`\vartheta` independently). The control (8.137) is

.. math::
    u_r = f_\theta + Y_\theta\hat\theta + f_\mu + Y_\mu\hat\mu + Y_\vartheta\hat\vartheta - u'_r
          - K_z z_2 + u_{rs},\qquad u'_r = [w_f\sigma_f;\ B_{\sigma p}^TP_{\sigma p}x_{\sigma p}]
          \quad (8.133),

    u = J_q^Tu_r,

with :math:`f_\theta + Y_\theta\theta = M_r z_v + C_r u_{1d} + G_r`, :math:`z_v = [Y_1; \dot u_p]`
(8.99)–(8.101) (Property 9, from the ParameterSpace regressor as in
:meth:`~arc_pin.constrained.model.ConstrainedModel.regressor`), :math:`f_\mu + Y_\mu\mu =
J_x^{-T}(D - \mu\hat d)f_n` (8.98), and :math:`u_{rs}` a robust term satisfying (7.18) with
:math:`h_z = \lVert Y_\theta\rVert\theta_M + \lVert Y_\mu\rVert\mu_M + \lVert Y_\vartheta\rVert\vartheta_M
+ \delta_z` (8.138). Adaptation (8.142): :math:`\dot{\hat\theta} = -\Gamma_\theta Y_\theta^Tz_2`,
:math:`\dot{\hat\mu} = -\Gamma_\mu Y_\mu^Tz_2`, :math:`\dot{\hat\vartheta} = -\Gamma_\vartheta
Y_\vartheta^Tz_2`, each with Proj (7.28) (:math:`l_\theta` = Proj of §4.3).

**Trajectory initialization** (8.126): at ``reset`` the desired force and motion are modified by
:math:`c(t) = \delta\,t\,e^{-t/\tau_c}` (:math:`c(0) = 0`, :math:`\dot c(0) = \delta`) so that
:math:`\dot f^*_{nd}(0) = \hat K_f^{-1}(0)\dot r_f(0) + D_1e_f(0)` and :math:`\sigma_p(0) = 0`; with
:math:`I_f(0)` of (8.110), :math:`\sigma_f(0) = 0` and :math:`z_2(0) = 0`.

Options: ``adapt=False`` freezes every estimate (DRC); ``known_stiffness=K_e`` gives the
"exact-stiffness" reference (:math:`\hat\theta_f = 1/K_e` fixed and :math:`\hat\vartheta =
K_e[\hat\theta; 1]` tied to :math:`\hat\theta`). Sampled-data implementation: the law is evaluated
at the sample with the measured :math:`q, \dot q, f_n`; :math:`z_p` advances by its ZOH
discretization, :math:`I_f` and the estimates by forward Euler with the same rates used in
:math:`Y_1`.
"""

from __future__ import annotations

import math

import numpy as np

from arc_pin.constrained.checks import as_gain_matrix, as_vector, gain_diagonal, gain_scalar
from arc_pin.constrained.compliant_trajectory import CompliantTrajectory
from arc_pin.constrained.force_layer import force_layer
from arc_pin.constrained.model import ConstrainedModel, TaskState
from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import BoundsError, GainError, NonFiniteError, NotResetError, ShapeError, TimingError
from arc_pin.protocols import Measurement

__all__ = ["StiffnessARC"]


class StiffnessARC:
    r"""ARC motion and force tracking on an unknown-stiffness environment (8.103)–(8.142), :math:`m = 1`.

    Args:
        model: the *nominal* :class:`~arc_pin.constrained.model.ConstrainedModel` (kinematics, the
            parameter space θ and the friction column; its ``K_f``, ``G_f`` are not used).
        trajectory: a :class:`CompliantTrajectory`.
        compensator: the motion dynamic sliding mode (8.16), ``DynamicCompensator`` with ``nv = n - 1``.
        stiffness_bounds: :math:`(K_{e,min}, K_{e,max})` [N/m], :math:`0 < K_{e,min} < K_{e,max}`.
        stiffness0: initial estimate :math:`\hat K_e(0)` [N/m].
        theta0: initial :math:`\hat\theta` (p,).
        theta_lower, theta_upper: bounds of θ (p,).
        mu0, mu_max: initial estimate and upper bound of the contact friction :math:`\mu` (lower 0).
        D1: :math:`D_1 > 0` [1/s] (8.109).
        D2: :math:`D_2 > 0` [m/(N·s)] (8.116).
        w_f: weight :math:`w_f > 0` of (8.113).
        eps_f: accuracy :math:`\varepsilon_f > 0` [N·m/s] of the force robust term.
        delta_f: :math:`\delta_f \ge 0` [m/s], bound of :math:`|\dot r_{fe}|`.
        eps_theta_f: smooth-projection margin for :math:`\theta_f` [m/N] (default 2 % of its range).
        K_z: :math:`K_z` s.p.d. (n, n), diagonal or scalar [N·s/m].
        Q_sigma_p: :math:`Q_{\sigma p}` of (8.123) (s.p.d.), default identity.
        delta_z: :math:`\delta_z \ge 0` [N] in :math:`h_z` (bound of :math:`\tilde\Delta_2`).
        robust: ``(z2, h_z) -> u_rs`` satisfying (7.18); default ``ModifiedBoundaryLayer`` (7.22),
            :math:`K_s = 100I`, :math:`\Delta = 2`.
        gamma_f: :math:`\Gamma_f \ge 0` [m²/(N³)] for :math:`\theta_f`.
        gamma_theta, gamma_mu, gamma_vartheta: diagonal rates (>= 0) for θ, μ, ϑ.
        adapt: ``False`` freezes every estimate (DRC).
        known_stiffness: ``None`` or the true :math:`K_e` [N/m] (exact-stiffness reference).
        tau_c: time constant [s] of the trajectory-initialization correction (8.126).
        control_dt: sampling period [s].
    """

    def __init__(
        self,
        model: ConstrainedModel,
        trajectory: CompliantTrajectory,
        *,
        compensator: DynamicCompensator,
        stiffness_bounds,
        stiffness0: float,
        theta0,
        theta_lower,
        theta_upper,
        mu0: float = 0.0,
        mu_max: float = 0.5,
        D1: float = 20.0,
        D2: float = 1e-3,
        w_f: float = 1.0,
        eps_f: float = 0.1,
        delta_f: float = 0.0,
        eps_theta_f: float | None = None,
        K_z=1500.0,
        Q_sigma_p=None,
        delta_z: float = 0.0,
        robust=None,
        gamma_f: float = 1e-5,
        gamma_theta=10.0,
        gamma_mu=1.0,
        gamma_vartheta=1e5,
        adapt: bool = True,
        known_stiffness: float | None = None,
        tau_c: float = 0.05,
        control_dt: float = 1e-3,
    ):
        if model.space is None:
            raise GainError("StiffnessARC needs a ConstrainedModel with a parameter space (space=...)")
        self.model = model
        self.kin = model.kin
        self.trajectory = trajectory
        self.nv = n = model.nv
        if not isinstance(compensator, DynamicCompensator) or compensator.nv != n - 1:
            raise GainError(f"compensator must be a DynamicCompensator with nv = n - 1 = {n - 1}")
        self.comp = compensator
        kb = np.asarray(stiffness_bounds, dtype=float)
        if kb.shape != (2,) or not np.all(np.isfinite(kb)) or not (0 < kb[0] < kb[1]):
            raise BoundsError(
                "stiffness_bounds must be (K_e_min, K_e_max) [N/m] with 0 < min < max; "
                f"got {stiffness_bounds}"
            )
        self.stiffness_bounds = (float(kb[0]), float(kb[1]))
        k0 = gain_scalar("stiffness0 [N/m]", stiffness0)
        if not (kb[0] <= k0 <= kb[1]):
            raise BoundsError(f"stiffness0 = {k0} N/m must lie in stiffness_bounds {kb.tolist()}")
        self.known_stiffness = (
            None if known_stiffness is None else gain_scalar("known_stiffness [N/m]", known_stiffness)
        )
        # theta_f = K_f = 1/K_e
        tf_lo, tf_hi = 1.0 / kb[1], 1.0 / kb[0]
        e_tf = 0.02 * (tf_hi - tf_lo) if eps_theta_f is None else gain_scalar("eps_theta_f", eps_theta_f)
        self.proj_f = SmoothProjection([tf_lo], [tf_hi], e_tf)
        self.theta_fM = float(tf_hi - tf_lo + 2.0 * e_tf)
        self.theta_f0 = 1.0 / (self.known_stiffness if self.known_stiffness is not None else k0)
        # robot parameters, friction, products
        p = model.space.p
        self.p = p
        self.proj_th = BoxProjection(theta_lower, theta_upper)
        if self.proj_th.lower.shape != (p,):
            raise ShapeError(f"theta bounds must have shape ({p},); got {self.proj_th.lower.shape}")
        self.theta0 = as_vector(theta0, p, "theta0")
        if not self.proj_th.contains(self.theta0):
            raise BoundsError(f"theta0 = {self.theta0.tolist()} must lie inside the theta bounds")
        mu_max = gain_scalar("mu_max", mu_max)
        self.proj_mu = BoxProjection([0.0], [mu_max])
        self.mu0 = np.array([gain_scalar("mu0", mu0, strict=False)])
        if self.mu0[0] > mu_max:
            raise BoundsError(f"mu0 = {self.mu0[0]} must lie in [0, mu_max = {mu_max}]")
        lo, hi = self.proj_th.lower, self.proj_th.upper
        corners = np.stack([kb[0] * lo, kb[0] * hi, kb[1] * lo, kb[1] * hi])
        v_lo = np.concatenate((corners.min(axis=0), [kb[0]]))
        v_hi = np.concatenate((corners.max(axis=0), [kb[1]]))
        self.proj_v = BoxProjection(v_lo, v_hi)
        self.vartheta0 = np.clip(
            (self.known_stiffness or k0) * np.concatenate((self.theta0, [1.0])), v_lo, v_hi
        )
        self.theta_M = float(np.linalg.norm(hi - lo))
        self.mu_M = mu_max
        self.vartheta_M = float(np.linalg.norm(v_hi - v_lo))
        # gains
        self.D1 = gain_scalar("D1 [1/s]", D1)
        self.D2 = gain_scalar("D2 [m/(N s)]", D2)
        self.w_f = gain_scalar("w_f", w_f)
        self.eps_f = gain_scalar("eps_f [N m/s]", eps_f)
        self.delta_f = gain_scalar("delta_f [m/s]", delta_f, strict=False)
        self.delta_z = gain_scalar("delta_z [N]", delta_z, strict=False)
        self.K_z = as_gain_matrix("K_z", K_z, n)
        Q = np.eye(compensator.nc + n - 1) if Q_sigma_p is None else Q_sigma_p
        self.P_sigma_p = compensator.lyapunov(as_gain_matrix("Q_sigma_p", Q, compensator.nc + n - 1))
        self.Kx_p = compensator.B_sigma.T @ self.P_sigma_p
        self.robust = (
            robust if robust is not None else ModifiedBoundaryLayer(np.full(n, 100.0), 2.0, 1.0, 0.5)
        )
        self.gamma_f = gain_scalar("gamma_f", gamma_f, strict=False)
        self.gamma_theta = gain_diagonal("gamma_theta", gamma_theta, p, strict=False)
        self.gamma_mu = gain_diagonal("gamma_mu", gamma_mu, 1, strict=False)
        self.gamma_vartheta = gain_diagonal("gamma_vartheta", gamma_vartheta, p + 1, strict=False)
        self.adapt = bool(adapt)
        self.tau_c = gain_scalar("tau_c [s]", tau_c)
        if not (np.isfinite(control_dt) and control_dt > 0):
            raise TimingError(f"control_dt must be > 0 [s]; got {control_dt}")
        self.control_dt = float(control_dt)
        self._Ad, self._Bd = compensator.discretize(self.control_dt)
        self._ready = False
        self._last: dict[str, np.ndarray] = {}
        self._t0, self._dp, self._df = 0.0, np.zeros(n - 1), 0.0
        self.z_p = np.zeros(compensator.nc)
        self.I_f = 0.0
        self._set_estimates()

    def _set_estimates(self):
        self.theta_f = self.theta_f0
        self.theta = self.theta0.copy()
        self.mu = self.mu0.copy()
        self.vartheta = self.vartheta0.copy()

    # --- estimates ------------------------------------------------------------------------------
    @property
    def theta_hat(self) -> np.ndarray:
        r"""All estimates :math:`[\hat\theta_f; \hat\theta; \hat\mu; \hat\vartheta]` (p_total,)."""
        return np.concatenate(([self.theta_f], self.theta, self.mu, self._vartheta_used()))

    @property
    def stiffness_hat(self) -> float:
        r""":math:`\hat K_e = 1/\pi(\hat\theta_f)` [N/m]."""
        return 1.0 / float(self.proj_f(np.array([self.theta_f]))[0])

    def _vartheta_used(self) -> np.ndarray:
        if self.known_stiffness is not None:
            return self.known_stiffness * np.concatenate((self.theta, [1.0]))
        return self.vartheta

    # --- desired trajectories with the initialization correction (8.126) -------------------------
    def desired(self, t: float):
        r"""Modified desired trajectories with the initialization correction (8.126).

        Returns :math:`(r^*_{pd}, \dot r^*_{pd}, \ddot r^*_{pd}, f^*_{nd}, \dot f^*_{nd}, \ddot f^*_{nd})`,
        the user's trajectories plus :math:`\delta\,c(t)`, :math:`c(t) = (t - t_0) e^{-(t - t_0)/\tau_c}`
        (zero corrections before :meth:`reset`).
        """
        r_pd, dr_pd, ddr_pd = (np.atleast_1d(np.asarray(v, dtype=float)) for v in self.trajectory.motion(t))
        f, df, ddf = (float(v) for v in self.trajectory.force_derivatives(t))
        tt = t - self._t0
        e = math.exp(-tt / self.tau_c)
        c, dc, ddc = tt * e, (1.0 - tt / self.tau_c) * e, (tt / self.tau_c - 2.0) / self.tau_c * e
        return (
            r_pd + self._dp * c,
            dr_pd + self._dp * dc,
            ddr_pd + self._dp * ddc,
            f + self._df * c,
            df + self._df * dc,
            ddf + self._df * ddc,
        )

    def reset(self, t0: float, y: Measurement) -> None:
        r"""Set the initial states and the trajectory initialization.

        :math:`I_f(0) = -D_1^{-1}e_f(0)` (8.110, U15), :math:`z_p(0)` of (7.12), the corrections of
        (8.126) (so that :math:`\sigma_f(0) = 0` and :math:`z_2(0) = 0`), estimates at their initial values.
        ``y = (q, dq, [f_n])``: the joint state and the measured normal force [N].
        """
        n = self.nv
        q = as_vector(y.q, self.model.model.nq, "q")
        dq = as_vector(y.dq, n, "dq")
        f_n = float(as_vector(y.force, 1, "f_n")[0])
        self._t0 = float(t0)
        self._dp = np.zeros(n - 1)
        self._df = 0.0
        self._set_estimates()
        s = self.kin.evaluate(q, dq)
        r_pd, dr_pd, _, f_nd, df_nd, _ = self.desired(self._t0)
        e_p = s.r[1:] - r_pd
        de_p = s.dr[1:] - dr_pd
        self.z_p = self.comp.initial_state(e_p, de_p)
        sigma_p = self.comp.reference(self.z_p, e_p, de_p, dr_pd, np.zeros(n - 1))[0]
        self._dp = np.asarray(sigma_p, dtype=float).copy()  # d(e_p)/dt(0) shifted by -sigma_p(0)
        e_f = f_n - f_nd
        self.I_f = -e_f / self.D1
        th_pi = float(self.proj_f(np.array([self.theta_f]))[0])
        self._df = s.dr[0] / th_pi + self.D1 * e_f - df_nd
        self._ready = True

    # --- the law ----------------------------------------------------------------------------------
    def _joint_regressor(self, s: TaskState, a, b):
        r""":math:`M_r a + C_r b + G_r = f + Y\theta` (Property 9) from the ParameterSpace regressor."""
        Ji = s.Jq_inv
        dqr = Ji @ b
        ddqr = Ji @ (a - s.dJq @ dqr)
        sp, m, d = self.model.space, self.model.model, self.model.data
        assert sp is not None  # checked in __init__
        f0, Y = sp.regressor(m, d, s.q, s.dq, dqr, ddqr, check=False)
        return Ji.T @ f0, Ji.T @ Y

    def _inertia_regressor(self, s: TaskState, a):
        r""":math:`M_r a = f_{0a} + Y_a\theta` (gravity removed by a second call at zero acceleration)."""
        Ji = s.Jq_inv
        sp, m, d = self.model.space, self.model.model, self.model.data
        assert sp is not None  # checked in __init__
        z = np.zeros(self.nv)
        f1, Y1 = sp.regressor(m, d, s.q, z, z, Ji @ a, check=False)
        f0, Y0 = sp.regressor(m, d, s.q, z, z, z, check=False)
        return Ji.T @ (f1 - f0), Ji.T @ (Y1 - Y0)

    def compute(self, t: float, q, dq, f_n, state: TaskState | None = None) -> dict:
        r"""Evaluate the law at one instant without advancing the states (all signals in a dict)."""
        s = state if state is not None else self.kin.evaluate(q, dq, check=False)
        r_pd, dr_pd, ddr_pd, f_nd, df_nd, ddf_nd = self.desired(t)
        # force layer
        e_f = f_n - f_nd
        sigma_f = e_f + self.D1 * self.I_f
        eta = df_nd - self.D1 * e_f
        tf = np.array([self.theta_f])
        if self.known_stiffness is not None:
            th_pi, dpi = self.theta_f, 0.0
        else:
            th_pi, dpi = float(self.proj_f(tf)[0]), float(self.proj_f.derivative(tf)[0])
        fl = force_layer(
            eta,
            sigma_f,
            th_pi,
            dpi,
            D2=self.D2,
            theta_fM=self.theta_fM,
            eps_f=self.eps_f,
            delta_f=self.delta_f,
        )
        adapt_f = self.adapt and self.known_stiffness is None
        dtheta_f = -self.gamma_f * self.w_f * eta * sigma_f if adapt_f else 0.0
        Y1 = fl["du_deta"] * (ddf_nd + self.D1 * df_nd) - fl["du_dsigma"] * eta + fl["du_dtheta"] * dtheta_f
        Y2 = -fl["du_deta"] * self.D1 + fl["du_dsigma"]
        # motion layer
        e_p = s.r[1:] - r_pd
        de_p = s.dr[1:] - dr_pd
        sigma_p, u_p, du_p = self.comp.reference(self.z_p, e_p, de_p, dr_pd, ddr_pd)
        x_sp = np.concatenate((np.atleast_1d(self.z_p), e_p))
        # second layer
        u1d = np.concatenate(([fl["u_f"]], u_p))
        z2 = s.dr - u1d
        z_v = np.concatenate(([Y1], du_p))
        f_th, Y_th = self._joint_regressor(s, z_v, u1d)
        f_mu = (s.Jx_invT @ s.D) * f_n
        Y_mu = self.model.friction_column(s) * f_n
        a_K = np.zeros(self.nv)
        a_K[0] = Y2 * s.dr[0]
        f0a, Ya = self._inertia_regressor(s, a_K)
        Y_v = np.column_stack((Ya, f0a))
        u_prime = np.concatenate(([self.w_f * sigma_f], self.Kx_p @ x_sp))
        h_z = (
            float(np.linalg.norm(Y_th, 2)) * self.theta_M
            + float(np.linalg.norm(Y_mu)) * self.mu_M
            + float(np.linalg.norm(Y_v, 2)) * self.vartheta_M
            + self.delta_z
        )
        u_rs = self.robust(z2, h_z)
        vth = self._vartheta_used()
        u_r = f_th + Y_th @ self.theta + f_mu + Y_mu @ self.mu + Y_v @ vth - u_prime - self.K_z @ z2 + u_rs
        u = s.Jq.T @ u_r
        return {
            "u": u,
            "u_r": u_r,
            "e_f": e_f,
            "sigma_f": sigma_f,
            "eta": eta,
            "u_f": fl["u_f"],
            "Y1": Y1,
            "Y2": Y2,
            "dtheta_f": dtheta_f,
            "e_p": e_p,
            "sigma_p": np.atleast_1d(sigma_p),
            "x_sigma_p": x_sp,
            "z2": z2,
            "Y_th": Y_th,
            "Y_mu": Y_mu,
            "Y_v": Y_v,
            "h_z": h_z,
            "u_vartheta": Y_v @ vth,
            "f_nd": f_nd,
            "r_pd": r_pd,
        }

    def step(self, t: float, y: Measurement) -> np.ndarray:
        r"""Torque :math:`u = J_q^Tu_r` (8.137) [N·m] at ``y = (q, dq, [f_n])``; advances the states."""
        if not self._ready:
            raise NotResetError("StiffnessARC.step called before reset(t0, y)")
        q = as_vector(y.q, self.model.model.nq, "q")
        dq = as_vector(y.dq, self.nv, "dq")
        f_n = float(as_vector(y.force, 1, "f_n")[0])
        if not math.isfinite(t):
            raise NonFiniteError(f"t must be finite; got {t}")
        c = self.compute(t, q, dq, f_n)
        u = c["u"]
        if not np.all(np.isfinite(u)):
            raise NonFiniteError(f"non-finite torque at t = {t}: u = {u} (check gains and the workspace)")
        self._last = {
            "e_f_star": np.array([c["e_f"]]),
            "sigma_f": np.array([c["sigma_f"]]),
            "eta": np.array([c["eta"]]),
            "u_f": np.array([c["u_f"]]),
            "Y1": np.array([c["Y1"]]),
            "Y2": np.array([c["Y2"]]),
            "sigma_p": c["sigma_p"],
            "x_sigma_p": c["x_sigma_p"],
            "z2": c["z2"],
            "h_z": np.array([c["h_z"]]),
            "I_f": np.array([self.I_f]),
            "K_e_hat": np.array([self.stiffness_hat]),
            "u_r": c["u_r"],
            "u_vartheta": c["u_vartheta"],
        }
        dt = self.control_dt
        if self.comp.nc:
            self.z_p = self._Ad @ self.z_p + self._Bd @ c["e_p"]
        self.I_f += dt * c["e_f"]
        if self.adapt:
            self.theta_f += dt * c["dtheta_f"]
            z2 = c["z2"]
            self.theta = self.proj_th.step(self.theta, -self.gamma_theta * (c["Y_th"].T @ z2), dt)
            self.mu = self.proj_mu.step(self.mu, -self.gamma_mu * (c["Y_mu"].T @ z2), dt)
            if self.known_stiffness is None:
                self.vartheta = self.proj_v.step(self.vartheta, -self.gamma_vartheta * (c["Y_v"].T @ z2), dt)
        return u

    def state(self) -> dict[str, np.ndarray]:
        """Internal signals of the last step (sigma_f, eta, u_f, Y1, Y2, sigma_p, x_sigma_p, z2, ...)."""
        return {k: np.array(v, copy=True) for k, v in self._last.items()}

    def signals(self) -> dict[str, np.ndarray]:
        """``theta_hat`` (after the step's update, as recorded) followed by :meth:`state`."""
        return {"theta_hat": np.array(self.theta_hat, dtype=float).reshape(-1), **self.state()}
