r"""The ten controllers of Table 7.1 as presets of the one law :class:`ARCController`.

Each name switches the parts of :mod:`arc_pin.control.controller` on or off:

=========  ================  ===================  ===========  ===========  ===================
name       model comp.       param. adaptation    sliding      robust term  gains
=========  ================  ===================  ===========  ===========  ===================
ASMC       actual (7.17)     Proj (7.28), (7.24)  integrator   (7.22)       Kσ
SLAC       actual            gradient (Rem. 22)   plain Dz e   none         Kσ
DCARC      desired (7.34)    Proj (7.28), (7.36)  integrator   (7.22)       Kσ, Kx, γ5
DCAL       desired           gradient (Rem. 25)   plain Dz e   none         Kσ, Kx, γ5
DCRC(I)    desired           off                  integrator   (7.22)       Kσ, Kx, γ5
DCRC(NI)   desired           off                  plain Dz e   (7.22)       Kσ, Kx, γ5
NPID(I)    none, fc (7.48)   off                  integrator   none         Kσ, Kx, γ5
NPID(NI)   none, fc          off                  plain Dz e   none         Kσ, Kx, γ5
PIDAC      none, f̂c (7.53)   off                  integrator   none         K̂σ, γ̂5, f̂c (7.55)
ARCAG      desired (7.65)    Proj (7.28), (7.36)  integrator   (7.22)       K̂σ, γ̂5 (7.66), Kx
=========  ================  ===================  ===========  ===========  ===================

"integrator" is Remark 21's :math:`G_\sigma^{-1}(s) = s/(s^2 + k_p s + k_i)` with
:math:`k_p = 2\omega_\sigma`, :math:`k_i = \omega_\sigma^2` (critically damped, corner
:math:`\omega_\sigma = 20` rad/s as in §7.4.2); "plain" is :math:`\sigma = \dot e + D_z e` with
:math:`D_z = \omega_\sigma I` (the same corner), :math:`x_\sigma = e`.

**Default gains on any arm** (every one can be overridden, per joint or as a matrix, through
``options=ControllerOptions(...)`` or the keyword form). The §7.4.2 gains were tuned on the
SCARA's joint 1, whose inertia is :math:`M_{11}(0) = 3.508` kg·m². The defaults keep the same
closed-loop *rates* on any arm by shaping every torque-valued gain matrix with the **gain
inertia** :math:`M_g` of :func:`arc_pin.control.defaults.gain_inertia` (written :math:`\bar M`
below): the mean inertia along the trajectory, plus the diagonal that the model mismatch at the
parameter bound asks on light joints, within the sampling / velocity-filter rate limit and the
effort headroom of the feasibility report (docs/robots.md, "Default gains"). Scalar gains use
its extreme eigenvalues :math:`\underline m = \lambda_{min}(\bar M)`,
:math:`\overline m = \lambda_{max}(\bar M)`:

* :math:`K_\sigma = k_\sigma\bar M` with :math:`k_\sigma` [1/s] = 40/3.508 (ASMC), 180/3.508 (SLAC),
  100/3.508 (DCARC, DCRC), 170/3.508 (DCAL), 160/3.508 (NPID);
* the robust term (7.22) with :math:`K_s = (60/3.508)\bar M`, :math:`\varepsilon_1 = 1`,
  :math:`\varepsilon_2 = 0.5`, and :math:`\Delta = \bar\sigma\,(h_f + \max_t h_\theta(t) + \varepsilon_1)`
  with :math:`\bar\sigma` = 7.5 rad/s (ASMC) or 5 rad/s (others) and :math:`h_\theta` of (7.32) sampled
  along the first 2 s of the trajectory: the term is the linear :math:`-K_s\sigma` while
  :math:`\lVert\sigma\rVert \le \bar\sigma` (on the SCARA this gives :math:`\Delta \approx` 350 and 530,
  the order of §7.4.2's 200 and 300);
* :math:`K_x = B_\sigma^T P_\sigma` from (7.11) with :math:`Q_\sigma = (10^5/3.508)\,
  \mathrm{blockdiag}(\bar M, \bar M)` on :math:`(z, e)` (with :math:`Q_\sigma = \mathrm{diag}(10^5, 10^4)`
  per joint this is the printed SCARA gain [120, 1250; 12, 125] to 4 %);
  :math:`\gamma_5 = (1000/3.508)\,\underline m` (the scalar :math:`\gamma_5\lVert x_\sigma\rVert^2` acts on
  every direction, so it is limited by the lightest one);
* :math:`h_f = (9/3.508)\,\overline m` [N·m] (about 9 N·m on the SCARA);
* adaptation rate :math:`\Gamma_j = \lambda_\theta\,\bar k / R_{jj}` with
  :math:`R_{jj} = \frac1N\sum_k\lVert Y_{:,j}(q_d,\dot q_d,\dot q_d,\ddot q_d)(t_k)\rVert^2` the mean
  regressor energy along the first 2 s (floored at :math:`10^{-3}\max_j R_{jj}`), :math:`\bar k` the
  mean diagonal of :math:`K_\sigma` (+ :math:`K_s`) and :math:`\lambda_\theta = 2` 1/s: in the
  quasi-static regime :math:`\sigma \approx \bar K^{-1}Y\tilde\theta`, so each :math:`\tilde\theta_j`
  decays at about :math:`\lambda_\theta`; on the SCARA payload this gives :math:`\Gamma \approx 9`
  (§7.4.2: 10);
* PIDAC/ARCAG: shaped gains :math:`\hat K_\sigma = \bar M^{1/2}\mathrm{diag}(\hat\theta_K)\bar M^{1/2}`
  (:class:`~arc_pin.control.gains.GainAdaptation` ``shape``), :math:`\theta_{K0}` = 80/3.508 and
  50/3.508 1/s (§7.4.2 starts from 10 and 20 on the horizontal SCARA; an arm holding its own weight
  needs larger initial gains), :math:`\Gamma'_{\theta K} = 1000/3.508^2`,
  :math:`\Gamma''_{\theta K}` = (0.0002 or 0.00003)·3.508², :math:`\gamma_{50}` = (1000 or 500)/3.508
  :math:`\underline m`, :math:`\Gamma'_\gamma = 10^4/3.508\,\underline m`,
  :math:`\Gamma''_\gamma` = (2e-5 or 1e-4)·3.508/:math:`\underline m`; PIDAC's
  :math:`\Gamma'_f = (10/3.508)\,\mathrm{diag}(\bar M)`, :math:`\Gamma''_f = 0.1`, :math:`f_{c0} = 0`.
  ``shape=None`` gives the dissertation's diagonal :math:`\hat K_\sigma` (then scaled with
  :math:`\mathrm{diag}(\bar M)`).

* **DCRC(I)** (desired compensation, no adaptation, integrator) must hold the whole mismatch
  :math:`Y\tilde\theta` of the box with its fixed :math:`\hat\theta`: its quasi-static error is
  :math:`K_I^{-1}\dot Y\tilde\theta`. :func:`arc_pin.control.defaults.hold_design` scales
  :math:`\bar M` by c ≥ 1 (within the sampling limit ω_s/20 and the effort headroom), raises the
  integrator corners :math:`\omega_\sigma` per joint (:math:`k_p = 2\omega_\sigma`,
  :math:`k_i = \omega_\sigma^2`), then single joints' stiffness, as long as the sampled loop
  linearized at both payload vertices stays as damped as min(0.4, the default gains' damping).
  Any of ``omega_sigma``, ``kp``, ``ki``,
  ``compensator``, ``K_sigma``, ``Ks``, ``K_x``, ``Q_sigma``, ``robust`` turns this off.

Why matrices: gains proportional to the *diagonal* of :math:`M` are not enough on arms with nearly
aligned joint axes (Panda joints 1 and 3 at :math:`q_2 \approx 0`): there
:math:`\lambda_{max}(M^{-1}\mathrm{diag}(M)) \approx 70` and a diagonal :math:`K_\sigma` puts a
closed-loop pole far beyond what a 1 kHz loop holds (it chatters at the torque limits).

The controller's nominal model is ``robot`` itself (its :class:`~arc_pin.parameters.ParameterSpace`
from ``uncertain``); friction and armature columns enter only if ``uncertain`` includes them.
Use a friction-free nominal robot (``load_robot(..., viscous=0, coulomb=0)``) when the friction
belongs to the lumped uncertainty :math:`\tilde f` (the chapter-7 assumption).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from arc_pin._checks import as_gain_matrix, effort_limits
from arc_pin.control.controller import ARCController
from arc_pin.control.defaults import SCARA_M11, HoldDesign, mean_inertia
from arc_pin.control.gains import GainAdaptation
from arc_pin.control.options import FIELD_NAMES, ControllerOptions, from_keywords
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import BoundsError, GainError, TrajectoryError, UnknownControllerError
from arc_pin.robots.feasibility import FeasibilityReport, check_feasible, feasibility_report
from arc_pin.trajectories import as_trajectory

#: The ten controllers of Table 7.1, in the table's order.
PRESET_NAMES = (
    "ASMC",
    "SLAC",
    "DCARC",
    "DCAL",
    "DCRC(I)",
    "DCRC(NI)",
    "NPID(I)",
    "NPID(NI)",
    "PIDAC",
    "ARCAG",
)

#: Parts per preset (see the module docstring).
PARTS = {
    "ASMC": dict(compensation="actual", adaptation="projection", integrator=True, robust=True, kx=False),
    "SLAC": dict(compensation="actual", adaptation="gradient", integrator=False, robust=False, kx=False),
    "DCARC": dict(compensation="desired", adaptation="projection", integrator=True, robust=True, kx=True),
    "DCAL": dict(compensation="desired", adaptation="gradient", integrator=False, robust=False, kx=True),
    "DCRC(I)": dict(compensation="desired", adaptation="off", integrator=True, robust=True, kx=True),
    "DCRC(NI)": dict(compensation="desired", adaptation="off", integrator=False, robust=True, kx=True),
    "NPID(I)": dict(compensation="none", adaptation="off", integrator=True, robust=False, kx=True),
    "NPID(NI)": dict(compensation="none", adaptation="off", integrator=False, robust=False, kx=True),
    "PIDAC": dict(
        compensation="none", adaptation="off", integrator=True, robust=False, kx=True, gain_law="7.55"
    ),
    "ARCAG": dict(
        compensation="desired",
        adaptation="projection",
        integrator=True,
        robust=True,
        kx=True,
        gain_law="7.66",
    ),
}

#: §7.4.2 values on the SCARA joint 1 (divided by SCARA_M11 to give per-unit-inertia defaults).
_K_SIGMA = {
    "ASMC": 40.0,
    "SLAC": 180.0,
    "DCARC": 100.0,
    "DCAL": 170.0,
    "DCRC(I)": 100.0,
    "DCRC(NI)": 100.0,
    "NPID(I)": 160.0,
    "NPID(NI)": 160.0,
}
#: sigma-bar [rad/s]: the default Delta of (7.22) keeps ||sigma|| <= sigma-bar in the linear part
_SIGMA_BAR = {"ASMC": 7.5}  # others 5.0 (section 7.4.2: Delta = 300 and 200 on the SCARA)

#: keyword overrides accepted by :func:`make_controller` (the fields of ControllerOptions)
GAIN_KEYS = FIELD_NAMES


def _check_name(name: str) -> str:
    if name not in PARTS:
        raise UnknownControllerError(
            f"unknown controller {name!r}; expected one of: {', '.join(PRESET_NAMES)}"
        )
    return name


def inertia_scale(robot, trajectory, *, t_span: float = 10.0, n_samples: int = 41) -> np.ndarray:
    """The mean inertia along the trajectory (:func:`arc_pin.control.defaults.mean_inertia`)."""
    return mean_inertia(robot, trajectory, t_span=t_span, n_samples=n_samples)


def pin_neutral(model) -> np.ndarray:
    """Pinocchio's neutral configuration of ``model``."""
    import pinocchio as pin

    return pin.neutral(model)


def make_regressor(space, model):
    """The (f0, Y) callable of ``space`` on ``model`` (7.2), owning its pin.Data: ``space.bind(model)``."""
    z = np.zeros(model.nv)
    space.regressor(model, model.createData(), pin_neutral(model), z, z, z, check=True)  # validate once
    return space.bind(model)


def regressor_statistics(
    regressor, trajectory, theta_M, *, t_span: float = 2.0, n_samples: int = 41
) -> tuple[np.ndarray, float]:
    r"""Regressor statistics along the first ``t_span`` [s] of the desired trajectory.

    Returns the mean regressor energy
    :math:`R_{jj} = \frac1N\sum_k \lVert Y_{:,j}(q_d,\dot q_d,\dot q_d,\ddot q_d)(t_k)\rVert^2` (p,)
    and :math:`\max_k h_\theta(t_k)` [N·m] with :math:`h_\theta = \lVert |Y|\theta_M\rVert` (7.32).
    """
    R = np.zeros(0)
    hmax = 0.0
    for t in np.linspace(0.0, t_span, n_samples):
        qd, dqd, ddqd = trajectory(float(t))
        _, Y = regressor(
            np.asarray(qd, float), np.asarray(dqd, float), np.asarray(dqd, float), np.asarray(ddqd, float)
        )
        Y = np.asarray(Y, dtype=float)
        r = np.einsum("ij,ij->j", Y, Y)
        R = r if R.size == 0 else R + r
        hmax = max(hmax, float(np.linalg.norm(np.abs(Y) @ theta_M)))
    return R / n_samples, hmax


def _check_feasible(name, robot, trajectory, uncertain, force: bool) -> FeasibilityReport:
    """Refuse (InfeasibleError) a trajectory the arm cannot follow for some θ of the box."""
    period = getattr(trajectory, "base_freq_hz", None)
    horizon = min(10.0, 1.0 / period) if period else 10.0
    rep = feasibility_report(robot, trajectory, uncertain, t_final=horizon)
    check_feasible(rep, force=force, what=f"{name} along this trajectory")
    return rep


#: gain keywords that take the loop's shape out of the default rule (then no hold design)
_SHAPE_KEYS = ("compensator", "omega_sigma", "kp", "ki", "K_sigma", "Ks", "K_x", "Q_sigma", "robust")


def _holds_mismatch(parts, gains) -> bool:
    """A model-based law without adaptation, with the integrator and no user-given loop shape (DCRC(I))."""
    return (
        parts["compensation"] == "desired"
        and gains.get("adaptation", parts["adaptation"]) == "off"
        and parts["integrator"]
        and not any(k in gains for k in _SHAPE_KEYS)
    )


def _default_inertia(
    name, parts, robot, trajectory, uncertain, report, control_dt, gains, cutoff
) -> tuple[np.ndarray, HoldDesign | None]:
    """The gain inertia M_g (and, for DCRC(I), its :class:`~arc_pin.control.defaults.HoldDesign`, else None).

    :func:`~arc_pin.control.defaults.gain_inertia` for every preset; a law that holds the box's
    mismatch without adapting (:func:`_holds_mismatch`) gets
    :func:`~arc_pin.control.defaults.hold_design` on top: c M_g and per-joint ω_σ.
    """
    from arc_pin.control.defaults import gain_inertia, hold_design
    from arc_pin.parameters import make_parameter_space

    k = _K_SIGMA.get(name, 80.0 if parts.get("gain_law") == "7.55" else 50.0)
    if parts["robust"]:
        k += 60.0
    w = float(gains.get("omega_sigma", 20.0))
    kp = 2.0 * w if parts["integrator"] else w
    headroom = np.maximum(np.nan_to_num(report.effort_margin, nan=np.inf), 0.0)
    space = uncertain if hasattr(uncertain, "regressor") else make_parameter_space(robot, uncertain)

    def inertia(kp):
        return gain_inertia(
            robot,
            trajectory,
            space,
            rate=k / SCARA_M11,
            kp=kp,
            control_dt=control_dt,
            velocity_cutoff_hz=cutoff,
            headroom=headroom,
        )

    if not _holds_mismatch(parts, gains):
        return inertia(kp).M, None
    lower = np.asarray(gains.get("lower", space.lower), dtype=float)
    upper = np.asarray(gains.get("upper", space.upper), dtype=float)
    theta0 = np.clip(np.asarray(gains.get("theta0", space.nominal), dtype=float), lower, upper)
    design, gi = hold_design(
        robot,
        trajectory,
        space,
        inertia,
        rate=k / SCARA_M11,
        theta_tilde=np.maximum(upper - theta0, theta0 - lower),
        headroom=headroom,
        omega0=w,
        control_dt=control_dt,
        velocity_cutoff_hz=cutoff,
    )
    return design.M, design


def _joint_gain(name, value, n):
    return as_gain_matrix(name, value, n)


def make_controller(
    name: str,
    robot,
    trajectory,
    uncertain="payload",
    *,
    options: ControllerOptions | None = None,
    control_dt: float = 1e-3,
    force: bool = False,
    **gains,
) -> ARCController:
    r"""Build preset ``name`` (one of :data:`PRESET_NAMES`) for ``robot`` tracking ``trajectory``.

    Args:
        name: ``"ASMC"``, ``"SLAC"``, ``"DCARC"``, ``"DCAL"``, ``"DCRC(I)"``, ``"DCRC(NI)"``,
            ``"NPID(I)"``, ``"NPID(NI)"``, ``"PIDAC"`` or ``"ARCAG"``.
        robot: the controller's *nominal* :class:`~arc_pin.robots.Robot` (from ``load_robot``).
        trajectory: callable ``t -> (qd, dqd, ddqd)``.
        uncertain: what θ is: a name for :func:`~arc_pin.parameters.make_parameter_space`
            (``"payload"``, ``"links"``, ...) or a ready :class:`~arc_pin.parameters.ParameterSpace`.
        options: a :class:`~arc_pin.control.options.ControllerOptions` (typed, validated settings;
            ``None`` = every default).
        control_dt: control period [s].
        force: build the controller even if the feasibility report
            (:func:`~arc_pin.robots.feasibility.feasibility_report` over the box of ``uncertain``)
            finds a violated limit.
        **gains: overrides, any of :data:`GAIN_KEYS`. Matrices accept a scalar, a per-joint
            diagonal or a full matrix. ``K_sigma`` [N·m·s/rad], ``K_x`` (n, n_c + n) or ``Q_sigma``
            (for (7.11)), ``gamma5``, ``omega_sigma`` [rad/s] (or ``kp``, ``ki``, ``Dz`` /
            ``compensator``), ``Gamma`` or ``lambda_theta``, ``theta0``, ``lower``, ``upper``,
            ``adaptation`` (``"projection"``/``"smooth"``/...), ``robust`` (an object) or ``Ks``,
            ``delta``, ``eps1``, ``eps2``, ``h_f`` [N·m], ``f_c`` [N·m], gain-law values ``K0``,
            ``rate_K``, ``leak_K``, ``gamma5_0``, ``rate_gamma5``, ``leak_gamma5``, ``fc0``,
            ``rate_fc``, ``leak_fc``, and ``torque_limit`` [N·m] (default: the robot's effort limit).

    Returns:
        an :class:`ARCController` (call ``reset(t0, q, dq)`` then ``step(t, q, dq)``).

    Raises:
        UnknownControllerError: unknown ``name`` (the message lists the valid names).
        GainError: a gain of the wrong shape, not positive definite, or an unknown keyword.
        BoundsError: ``lower >= upper`` or ``theta0`` outside the bounds.
        TrajectoryError: the trajectory returns the wrong shape or non-finite values.
        InfeasibleError: a joint would exceed its effort, velocity or position limit for some θ of
            the box (the message says which, when, by how much and what to do); ``force=True``.
    """
    parts = PARTS[_check_name(name)]
    if options is not None and not isinstance(options, ControllerOptions):
        raise GainError(f"options must be a ControllerOptions; got {type(options).__name__}")
    opts = from_keywords(options, **gains) if gains else (options or ControllerOptions())
    n = robot.nv
    g = opts.given()
    cutoff = g.pop("velocity_cutoff_hz", None)
    traj0 = trajectory(0.0)
    try:
        q0 = np.asarray(traj0[0], dtype=float)
    except (TypeError, IndexError):
        raise TrajectoryError(f"trajectory(0) must return (qd, dqd, ddqd); got {traj0!r}") from None
    if q0.shape != (n,) or not np.all(np.isfinite(q0)):
        raise TrajectoryError(f"trajectory(0) must give a finite qd of shape ({n},); got {q0!r}")
    space_for_box = g.get("space", uncertain)
    sampled = as_trajectory(trajectory, n)  # every sample taken for the defaults is checked (time named)
    report = _check_feasible(name, robot, sampled, space_for_box, force)
    Mbar, hold = _default_inertia(name, parts, robot, sampled, space_for_box, report, control_dt, g, cutoff)
    omega_hold = None if hold is None else hold.omega
    if hold is not None and hold.notes:
        warnings.warn(f"{name} on {robot.name}: " + "; ".join(hold.notes), stacklevel=2)
    d = np.diag(Mbar).copy()
    ev = np.linalg.eigvalsh(Mbar)
    dmax, dmin = float(ev[-1]), float(ev[0])
    s = 1.0 / SCARA_M11

    # --- sliding variable ----------------------------------------------------------------------
    if "compensator" in g:
        comp = g.pop("compensator")
        if not isinstance(comp, DynamicCompensator):
            raise GainError("compensator must be a DynamicCompensator")
    else:
        w = float(g.pop("omega_sigma", 20.0))
        if not (w > 0 and math.isfinite(w)):
            raise GainError(f"omega_sigma must be > 0 [rad/s]; got {w}")
        if omega_hold is not None:  # DCRC(I): the corners of the hold design, k_p = 2ω, k_i = ω²
            comp = DynamicCompensator.integrator(n, 2.0 * omega_hold, omega_hold**2)
        elif parts["integrator"]:
            comp = DynamicCompensator.integrator(n, g.pop("kp", 2.0 * w), g.pop("ki", w * w))
        else:
            comp = DynamicCompensator.plain(n, _joint_gain("Dz", g.pop("Dz", w), n))
    for k in ("kp", "ki", "Dz"):
        g.pop(k, None)

    # --- linear feedback ---------------------------------------------------------------------
    gl = parts.get("gain_law")
    K_sigma = None
    if gl is None:
        K_sigma = _joint_gain("K_sigma", g.pop("K_sigma", _K_SIGMA[name] * s * Mbar), n)
    else:
        g.pop("K_sigma", None)
    K_x = None
    gamma5 = 0.0
    if parts["kx"]:
        if "K_x" in g:
            K_x = np.asarray(g.pop("K_x"), dtype=float)
            g.pop("Q_sigma", None)
        else:
            Qs = g.pop("Q_sigma", None)
            if Qs is None:
                if comp.nc not in (0, n):
                    raise GainError("give Q_sigma (or K_x) for a compensator with n_c not in (0, n)")
                Qs = 1e5 * s * np.kron(np.eye(1 + comp.nc // n), Mbar)
            K_x = comp.kx_from_lyapunov(Qs)
        gamma5 = float(g.pop("gamma5", 1000.0 * s * dmin))
    else:
        for k in ("K_x", "Q_sigma", "gamma5"):
            if k in g:
                raise GainError(f"{name} has no {k} term (it is not part of this preset)")
    f_c = g.pop("f_c", np.zeros(n) if name.startswith("NPID") else None)

    # --- gain adaptation ---------------------------------------------------------------------
    gain_adaptation = None
    # default: shaped gains K_hat = Mbar^(1/2) diag(theta_K) Mbar^(1/2), theta_K in [1/s]; an explicit
    # shape=None (or any per-joint K0 with shape=None) gives the dissertation's diagonal gains
    shape = g.pop("shape", Mbar) if gl is not None else g.pop("shape", None)
    if shape is not None:  # theta_K are rates [1/s]: K0 = k s, Gamma' = r s^2, Gamma'' = l / s^2
        k_sc, r_sc, l_sc = s * np.ones(n), s * s * np.ones(n), np.ones(n) / (s * s)
    else:  # diagonal gains [N·m·s/rad] scaled with the joint inertias d
        k_sc, r_sc, l_sc = s * d, s * d, 1.0 / (s * d)
    if gl == "7.55":
        gain_adaptation = GainAdaptation(
            n,
            g.pop("K0", 80.0 * k_sc),
            g.pop("rate_K", 1000.0 * r_sc),
            g.pop("leak_K", 0.0002 * l_sc),
            g.pop("gamma5_0", 1000.0 * s * dmin),
            g.pop("rate_gamma5", 1e4 * s * dmin),
            g.pop("leak_gamma5", 2e-5 / (s * dmin)),
            fc0=g.pop("fc0", np.zeros(n)),
            rate_fc=g.pop("rate_fc", 10.0 * s * d),
            leak_fc=g.pop("leak_fc", 0.1 * np.ones(n)),
            shape=shape,
        )
    elif gl == "7.66":
        gain_adaptation = GainAdaptation(
            n,
            g.pop("K0", 50.0 * k_sc),
            g.pop("rate_K", 1000.0 * r_sc),
            g.pop("leak_K", 0.00003 * l_sc),
            g.pop("gamma5_0", 500.0 * s * dmin),
            g.pop("rate_gamma5", 1e4 * s * dmin),
            g.pop("leak_gamma5", 1e-4 / (s * dmin)),
            shape=shape,
        )
    for k in (
        "K0",
        "rate_K",
        "leak_K",
        "gamma5_0",
        "rate_gamma5",
        "leak_gamma5",
        "fc0",
        "rate_fc",
        "leak_fc",
    ):
        if k in g:
            raise GainError(f"{name} has no gain adaptation; {k} is not used")

    # --- model and parameters ----------------------------------------------------------------
    regressor = None
    theta0 = lower = upper = None
    Gamma = None
    adaptation = g.pop("adaptation", parts["adaptation"])
    space = g.pop("space", None)
    eps_theta = g.pop("eps_theta", 1e-5)
    R = h_th_max = None
    if parts["compensation"] != "none":
        if space is None and hasattr(uncertain, "regressor"):
            space = uncertain
        if space is None:
            from arc_pin.parameters import make_parameter_space

            space = make_parameter_space(robot, uncertain)
        regressor = make_regressor(space, robot.model)
        lower = np.asarray(g.pop("lower", space.lower), dtype=float)
        upper = np.asarray(g.pop("upper", space.upper), dtype=float)
        if lower.shape != (space.p,) or upper.shape != (space.p,):
            raise BoundsError(f"lower/upper must have shape ({space.p},); got {lower.shape}, {upper.shape}")
        if np.any(lower >= upper):
            raise BoundsError(
                f"expected theta_min < theta_max componentwise; got lower={lower}, upper={upper}"
            )
        theta0 = np.asarray(g.pop("theta0", np.clip(space.nominal, lower, upper)), dtype=float)
        theta_M = upper - lower + np.broadcast_to(np.asarray(eps_theta, dtype=float), lower.shape)
        R, h_th_max = regressor_statistics(regressor, trajectory, theta_M)
    else:
        for k in ("Gamma", "lambda_theta", "theta0", "lower", "upper"):
            if k in g:
                raise GainError(f"{name} uses no model; {k} is not used")
        if adaptation != "off":
            raise GainError(f"{name} uses no model; it cannot adapt parameters")

    # --- robust term -------------------------------------------------------------------------
    robust = None
    h_f = 0.0
    if parts["robust"]:
        h_f = float(g.pop("h_f", 9.0 * s * dmax))
        if "robust" in g:
            robust = g.pop("robust")
        else:
            Ks = _joint_gain("Ks", g.pop("Ks", 60.0 * s * Mbar), n)
            eps1 = float(g.pop("eps1", 1.0))
            sigma_bar = _SIGMA_BAR.get(name, 5.0)
            delta = float(g.pop("delta", sigma_bar * (h_f + (h_th_max or 0.0) + eps1)))
            try:
                robust = ModifiedBoundaryLayer(Ks, delta, eps1, float(g.pop("eps2", 0.5)))
            except ValueError as exc:
                raise GainError(str(exc)) from None
    else:
        for k in ("robust", "Ks", "delta", "eps1", "eps2", "h_f"):
            if k in g:
                raise GainError(f"{name} has no robust term; {k} is not used")

    # --- adaptation rate ---------------------------------------------------------------------
    if parts["compensation"] != "none":
        if adaptation != "off":
            if "Gamma" in g:
                Gamma = g.pop("Gamma")
                g.pop("lambda_theta", None)
            else:
                assert K_sigma is not None or gain_adaptation is not None
                k_lin = np.diag(K_sigma) if K_sigma is not None else gain_adaptation.K0  # type: ignore[union-attr]
                kbar = float(np.mean(k_lin))
                if robust is not None and hasattr(robust, "Ks"):
                    kbar += float(np.mean(np.diag(robust.Ks)))
                lam = float(g.pop("lambda_theta", 2.0))
                assert R is not None
                Gamma = lam * kbar / np.maximum(R, 1e-3 * max(float(R.max()), 1e-12))
        else:
            g.pop("Gamma", None)
            g.pop("lambda_theta", None)

    lim = g.pop("torque_limit", None)
    if lim is None:
        lim = effort_limits(robot.effort_limit)
    if g:
        raise GainError(f"gain keyword(s) {sorted(g)} are not used by {name}")
    ctrl = ARCController(
        n,
        trajectory,
        comp,
        K_sigma if K_sigma is not None else 1.0,
        K_x=K_x,
        gamma5=gamma5,
        compensation=str(parts["compensation"]),
        regressor=regressor,
        theta0=theta0,
        lower=lower,
        upper=upper,
        adaptation=adaptation,
        Gamma=Gamma,
        eps_theta=eps_theta,
        robust=robust,
        h_f=h_f,
        f_c=f_c,
        gain_adaptation=gain_adaptation,
        control_dt=control_dt,
        torque_limit=lim,
        name=name,
    )
    ctrl.hold_design = hold  # DCRC(I): the design's predicted residual and notes (None otherwise)
    return ctrl
