r"""The default-gain rule: a *gain inertia* :math:`M_g` derived from the arm, its limits and the box.

Every torque-valued default gain of :func:`~arc_pin.control.presets.make_controller` is a rate
[1/s] (or a rate squared) times one s.p.d. matrix :math:`M_g` [kg·m²]; the §7.4.2 rates are the
SCARA's divided by its :math:`M_{11}(0) = 3.508` kg·m². :func:`gain_inertia` chooses :math:`M_g`
from four things the arm itself gives (docs/robots.md, "Default gains", has the derivation):

1. **the inertia along the trajectory**: :math:`\bar M`, the mean of :math:`M(q_d(t))` (armature
   included) over the first 10 s, so that :math:`M\dot\sigma = -k M_g\sigma` has the rate
   :math:`k` in every direction near the mean;
2. **the model mismatch it must dominate**: desired-compensation laws evaluate the model at
   :math:`q_d`, so a tracking error :math:`e` leaves the torque error
   :math:`\tau(q) - \tau(q_d) \approx S e` with :math:`S = \partial\tau/\partial q` (gravity and
   inertial stiffness, from ``pin.computeRNEADerivatives`` at the worst vertex of the parameter
   box). The feedback stiffness :math:`k_p\,k\,M_{g,ii}` [N·m/rad] of joint i must beat
   :math:`\alpha s_i` with :math:`s_i = \max_t \sum_j |S_{ij}|` and :math:`\alpha` = 2: a light
   wrist that carries a payload needs more than its own inertia says. So
   :math:`M_g = \bar M + \mathrm{diag}(\delta)` with the smallest :math:`\delta \ge 0` that does it;
3. **the sampling**: the fastest closed-loop rate along the trajectory,
   :math:`k\,\max_t \lambda_{max}(M(q_d)^{-1} M_g)`, must stay below :math:`r_{max}` =
   0.2/ΔT (200 1/s at 1 ms) and a fifth of the velocity filter's cut-off when there is one
   [rad/s]; :math:`\delta` (and if needed all of :math:`M_g`) is scaled down until it does;
4. **the effort limits**: the feedback torque for a tracking error of ``error_scale`` (20 mrad)
   per joint, :math:`k_p k M_{g,ii}\,e`, must fit in the headroom left by the worst-case
   feed-forward torque of the feasibility report (:mod:`arc_pin.robots.feasibility`).

When 2 and 3 (or 4) cannot both hold the rule keeps 3 and 4 (stability and no saturation come
first) and says so in :attr:`GainInertia.notes`: the arm is then expected to track worse.

A law that does not adapt θ̂ (DCRC(I)) must also hold the box's mismatch :math:`Y\tilde\theta`:
:func:`hold_design` sizes its integral stiffness for the quasi-static residual
:math:`K_I^{-1}\dot Y\tilde\theta` (a scale on :math:`M_g`, per-joint integrator corners and per-joint
stiffness), within the sampling limit :data:`HOLD_SAMPLING` of the 1 kHz loop, the effort headroom and
a damping floor of the sampled loop linearized at both payload vertices (:func:`sampled_loop_poles`,
:func:`plant_samples`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arc_pin._checks import symmetric

__all__ = [
    "GainInertia",
    "HoldDesign",
    "gain_inertia",
    "hold_design",
    "integrator_loop",
    "mean_inertia",
    "mismatch_rate",
    "plant_samples",
    "sampled_loop_poles",
    "sigma_rate",
    "zoh_samples",
    "HOLD_SAMPLING",
    "SCARA_M11",
]

#: SCARA joint-1 inertia M11(0) [kg·m²] that the §7.4.2 gains were tuned for.
SCARA_M11 = 3.508

#: Closed-loop rates of a law that must hold the box's mismatch without adapting (DCRC(I)) stay below
#: this fraction of the sampling frequency ω_s = 2π/ΔT [-]: ω_s/20 = 314 1/s at 1 kHz, the low end
#: of the 20–40 × bandwidth rule for sampled-data control (Franklin, Powell & Workman, *Digital
#: Control of Dynamic Systems*, 3rd ed., ch. 11 on sample-rate selection). Every other default
#: keeps 0.2/ΔT (ω_s/31).
HOLD_SAMPLING = 1.0 / 20.0


@dataclass(frozen=True)
class GainInertia:
    """The outcome of :func:`gain_inertia`.

    Attributes:
        M: the gain inertia M_g (nv, nv) [kg·m²].
        Mbar: the mean inertia along the trajectory [kg·m²].
        delta: the diagonal added to Mbar [kg·m²].
        stiffness_needed: α s_i [N·m/rad] per joint; stiffness: k_p k M_g,ii [N·m/rad].
        fastest_rate: k max_t λmax(M⁻¹ M_g) [1/s]; rate_limit: r_max [1/s].
        notes: what could not be met.
    """

    M: np.ndarray
    Mbar: np.ndarray
    delta: np.ndarray
    stiffness_needed: np.ndarray
    stiffness: np.ndarray
    fastest_rate: float
    rate_limit: float
    notes: tuple[str, ...]


def mean_inertia(robot, trajectory, *, t_span: float = 10.0, n_samples: int = 41) -> np.ndarray:
    r"""The mean joint-space inertia :math:`\bar M = \frac1N\sum_k M(q_d(t_k))` [kg·m²] (s.p.d.)."""
    import pinocchio as pin

    data = robot.model.createData()
    acc = np.zeros((robot.nv, robot.nv))
    for t in np.linspace(0.0, t_span, n_samples):
        acc += symmetric(pin.crba(robot.model, data, np.asarray(trajectory(float(t))[0], dtype=float)))
    Mbar = acc / n_samples
    return 0.5 * (Mbar + Mbar.T)


def _samples(robot, trajectory, space, t_span: float, n_samples: int):
    """Per sample: M(q_d) and the mismatch stiffness row sums s (nv,) at the heavier box vertex."""
    import pinocchio as pin

    heavy = None
    if space is not None and getattr(space, "kind", "") == "payload":
        heavy = robot.with_payload_mass(max(float(space.upper[0]), 0.0))
    model = (heavy or robot).model
    data, data0 = model.createData(), robot.model.createData()
    Ms, s = [], np.zeros(robot.nv)
    for t in np.linspace(0.0, t_span, n_samples):
        qd, dqd, ddqd = (np.asarray(x, dtype=float) for x in trajectory(float(t)))
        Ms.append(symmetric(pin.crba(robot.model, data0, qd)))
        pin.computeRNEADerivatives(model, data, qd, dqd, ddqd)
        s = np.maximum(s, np.abs(np.asarray(data.dtau_dq)).sum(axis=1))
    return Ms, s


def sigma_rate(Ms, Mg, rate: float) -> float:
    r"""The fastest σ-rate :math:`k\,\max_t \lambda_{max}(M(q_d(t))^{-1} M_g)` [1/s] over ``Ms`` (N, n, n)."""
    return rate * float(np.linalg.eigvals(np.linalg.solve(Ms, Mg)).real.max())


def gain_inertia(
    robot,
    trajectory,
    space=None,
    *,
    rate: float,
    kp: float,
    control_dt: float = 1e-3,
    velocity_cutoff_hz: float | None = None,
    headroom=None,
    alpha: float = 2.0,
    error_scale: float = 0.02,
    t_span: float = 10.0,
    n_samples: int = 41,
) -> GainInertia:
    r"""The gain inertia :math:`M_g` of the module docstring.

    Args:
        robot: the nominal robot.
        trajectory: the desired trajectory.
        space: the parameter space (its upper payload bound is the worst vertex for S), or None.
        rate: the preset's linear rate k = (K_σ + K_s)/M [1/s] at the mean inertia.
        kp: the sliding variable's position gain [1/s] (σ = ė + k_p e + ...).
        control_dt: ΔT [s].
        velocity_cutoff_hz: cut-off of the velocity filter [Hz], or None (ideal velocities).
        headroom: per joint effort limit minus worst-case feed-forward torque [N·m] (inf: no limit).
        alpha: stiffness margin over the mismatch stiffness.
        error_scale: tracking error [rad] the feedback must handle without saturating.
        t_span: horizon [s] sampled from 0.
        n_samples: number of samples.
    """
    Mbar = mean_inertia(robot, trajectory, t_span=t_span, n_samples=n_samples)
    Ms, s = _samples(robot, trajectory, space, t_span, n_samples)
    r_max = 0.2 / control_dt
    if velocity_cutoff_hz:
        r_max = min(r_max, 2.0 * np.pi * velocity_cutoff_hz / 5.0)
    need = alpha * s
    delta = np.maximum(need / (kp * rate) - np.diag(Mbar), 0.0)
    notes = []
    if headroom is not None:
        hr = np.asarray(headroom, dtype=float)
        cap = np.maximum(hr / (kp * rate * error_scale) - np.diag(Mbar), 0.0)
        if np.any(delta > cap):
            notes.append(
                "effort headroom limits the stiffness of joints " + str(np.flatnonzero(delta > cap).tolist())
            )
        delta = np.minimum(delta, cap)

    Mstack = np.stack(Ms)

    def fastest(d):
        return sigma_rate(Mstack, Mbar + np.diag(d), rate)

    c, lo, hi = 1.0, 0.0, 1.0
    if fastest(delta) > r_max:
        for _ in range(30):  # bisection on the share of delta that keeps the fastest rate below r_max
            c = 0.5 * (lo + hi)
            lo, hi = (c, hi) if fastest(c * delta) <= r_max else (lo, c)
        c = lo
        notes.append(f"sampling limits the added stiffness to {c:.0%} of what the mismatch asks")
    Mg = Mbar + np.diag(c * delta)
    r_fast = fastest(c * delta)
    if r_fast > r_max:  # even the mean inertia is too fast: scale everything
        Mg = Mg * (r_max / r_fast)
        notes.append(f"sampling scales every gain by {r_max / r_fast:.2f}")
        r_fast = r_max
    stiff = kp * rate * np.diag(Mg)
    short = np.flatnonzero(stiff < need * (1 - 1e-9))
    if short.size:
        names = ", ".join(robot.joint_names[i] for i in short)
        notes.append(f"feedback stiffness below {alpha:g}× the model-mismatch stiffness on {names}")
    return GainInertia(Mg, Mbar, c * delta, need, stiff, r_fast, r_max, tuple(notes))


# --- the non-adaptive laws: hold the whole box's mismatch with the integrator -------------------------
@dataclass(frozen=True)
class HoldDesign:
    r"""The outcome of :func:`hold_design` (a non-adaptive law with the integrator, DCRC(I)).

    Attributes:
        scale: c, the factor on the gain inertia (M_g → c M_g) [-], c ≥ 1.
        omega: ω_σ per joint [rad/s] (k_p = 2ω_σ, k_i = ω_σ²).
        residual: predicted final error per joint at the worst θ̃ of the box [rad] (see
            :func:`hold_design`); residual_default: the same sum at c = 1, ω_σ = ``omega0`` [rad].
        damping: the least damping ratio of the linearized loop along the trajectory [-];
            damping_floor: the floor it was held to [-].
        fastest_pole: the largest :math:`|s|` of the linearized loop [1/s].
        notes: what could not be met.
        M: the gain inertia the law takes [kg·m²]: c M_g with the raised diagonal entries of step 3.
        rate_limit: the sampling limit the design kept [1/s].
    """

    scale: float
    omega: np.ndarray
    residual: np.ndarray
    residual_default: float
    damping: float
    damping_floor: float
    fastest_pole: float
    notes: tuple[str, ...]
    M: np.ndarray
    rate_limit: float


def integrator_loop(Mg, rate: float, omega, q_rate: float):
    r"""The linear feedback of an integrator law with gain inertia ``Mg`` as three matrices.

    With :math:`K = k M_g` (k = ``rate``, :math:`K_\sigma + K_s`), :math:`\sigma = \dot e + K_p e + K_i z`,
    :math:`z = \int e`, :math:`K_p = \mathrm{diag}(2\omega)`, :math:`K_i = \mathrm{diag}(\omega^2)` and
    :math:`K_x = B_\sigma^T P_\sigma` of (7.11) for :math:`Q_\sigma` = ``q_rate`` blockdiag(M_g, M_g),
    the feedback torque is :math:`-(K\dot e + K_P e + K_I z)` with :math:`K_P = K K_p + K_{x,e}` and
    :math:`K_I = K K_i + K_{x,z}` [N·m/rad, N·m/(rad·s)]. Returns ``(K, K_P, K_I)``.
    """
    from arc_pin.control.sliding import DynamicCompensator

    n = Mg.shape[0]
    w = np.broadcast_to(np.asarray(omega, dtype=float), (n,))
    Kx = DynamicCompensator.integrator(n, 2.0 * w, w * w).kx_from_lyapunov(q_rate * np.kron(np.eye(2), Mg))
    K = rate * Mg
    return K, K * (2.0 * w) + Kx[:, n:], K * (w * w) + Kx[:, :n]


def zoh_samples(samples, control_dt: float) -> list:
    r"""``(Φ, Γ)`` per ``(M, S, D)`` of :func:`plant_samples`: the error dynamics under a held torque.

    The linearized error :math:`x = (z, e, \dot e)`, :math:`z = \int e`, obeys
    :math:`\dot x = A x + B u` with :math:`M\ddot e + D\dot e + S e = u` (u the feedback torque);
    over one period of ZOH :math:`x_{k+1} = \Phi x_k + \Gamma u_k` with
    :math:`[\Phi\ \Gamma] = [I\ 0]\,\exp(\Delta T [A\ B; 0\ 0])` (the exact discretization;
    the gains do not enter, so it is formed once per sample).
    """
    from scipy.linalg import expm

    out = []
    for M, S, D in samples:
        n = M.shape[0]
        Z, eye, Mi = np.zeros((n, n)), np.eye(n), np.linalg.inv(M)
        A = np.block([[Z, eye, Z], [Z, Z, eye], [Z, -Mi @ S, -Mi @ D]])
        E = expm(control_dt * np.block([[A, np.vstack([Z, Z, Mi])], [np.zeros((n, 4 * n))]]))
        out.append((E[: 3 * n, : 3 * n], E[: 3 * n, 3 * n :]))
    return out


def sampled_loop_poles(zoh, K, KP, KI, control_dt: float) -> tuple[float, float]:
    r"""Least damping ratio and largest :math:`|s|` of the **sampled** loop along the trajectory.

    ``zoh`` is :func:`zoh_samples` of the plant samples. The feedback
    :math:`u_k = -(K_I z_k + K_P e_k + K\dot e_k)` is computed at each sample and held for ΔT, so
    the loop is :math:`x_{k+1} = (\Phi - \Gamma [K_I\ K_P\ K])\,x_k` (3n poles per sample). Its
    poles are mapped back by :math:`s = \ln z / \Delta T`, so damping :math:`-\mathrm{Re}\,s/|s|`
    and :math:`|s|` compare with those of the continuous loop
    :math:`M\ddot e + (K + D)\dot e + (K_P + S)e + K_I\int e = 0` (the limit ΔT → 0), and the
    sampling's phase lag (half a period of ZOH) is in them.
    """
    F = np.hstack([KI, KP, K])
    zeta, fast = np.inf, 0.0
    for Phi, Gam in zoh:
        ev = np.log(np.linalg.eigvals(Phi - Gam @ F).astype(complex)) / control_dt
        zeta = min(zeta, float((-ev.real / np.abs(ev)).min()))
        fast = max(fast, float(np.abs(ev).max()))
    return zeta, fast


def plant_samples(robot, trajectory, space, *, t_span: float = 10.0, n_samples: int = 41) -> list:
    """``(M, S, D)`` of :func:`zoh_samples` at ``n_samples`` instants, at both payload vertices of the box.

    A payload space gives the payload-free robot and the one at the upper bound (M, S, D are affine
    in the payload mass, so the two vertices bound them); any other space gives the nominal robot.
    """
    import pinocchio as pin

    robots = [robot]
    if space is not None and getattr(space, "kind", "") == "payload" and float(space.upper[0]) > 0:
        robots.append(robot.with_payload_mass(float(space.upper[0])))
    out = []
    for r in robots:
        data = r.model.createData()
        for t in np.linspace(0.0, t_span, n_samples):
            qd, dqd, ddqd = (np.asarray(x, dtype=float) for x in trajectory(float(t)))
            M = symmetric(pin.crba(r.model, data, qd))
            pin.computeRNEADerivatives(r.model, data, qd, dqd, ddqd)
            out.append((M, np.array(data.dtau_dq), np.array(data.dtau_dv)))
    return out


def mismatch_rate(robot, trajectory, space, *, t_span: float = 10.0, n_samples: int = 201, h: float = 1e-3):
    r""":math:`\dot Y(t)` (N, n, p) of :math:`Y(q_d, \dot q_d, \dot q_d, \ddot q_d)` [N·m/s per unit θ].

    By central differences of step ``h`` [s] at ``n_samples`` instants of [0, ``t_span``]. The torque the
    fixed estimate leaves, :math:`d(t) = Y(t)\tilde\theta`, changes at :math:`\dot Y\tilde\theta`.
    """
    data = robot.model.createData()

    def Y(t):
        qd, dqd, ddqd = (np.asarray(x, dtype=float) for x in trajectory(float(t)))
        return np.asarray(space.regressor(robot.model, data, qd, dqd, dqd, ddqd, check=False)[1], dtype=float)

    ts = np.linspace(h, t_span - h, n_samples)
    return np.stack([(Y(t + h) - Y(t - h)) / (2.0 * h) for t in ts])


def hold_design(
    robot,
    trajectory,
    space,
    inertia,
    *,
    rate: float,
    theta_tilde,
    headroom=None,
    omega0: float = 20.0,
    q_rate: float = 1e5 / SCARA_M11,
    target: float = 0.01,
    control_dt: float = 1e-3,
    velocity_cutoff_hz: float | None = None,
    zeta_floor: float = 0.4,
    error_scale: float = 0.02,
    step: float = 1.15,
    t_span: float = 10.0,
    n_samples: int = 41,
) -> tuple[HoldDesign, GainInertia]:
    r"""Gains for a law that does **not** adapt θ̂ but must hold the box's mismatch (DCRC(I)).

    With θ̂ fixed the model leaves :math:`d(t) = Y(q_d,\dots)\tilde\theta`. The integrator absorbs
    its constant part; in the quasi-static regime of the loop of :func:`integrator_loop`
    (:math:`K_I z \approx d`, :math:`e = \dot z`) the error that stays is
    :math:`e(t) \approx K_I^{-1}\dot Y(t)\tilde\theta`. The predicted residual of joint i is
    :math:`r_i = \max_t \sum_j |K_I^{-1}\dot Y(t)|_{ij}\,\tilde\theta_j` with :math:`\tilde\theta` =
    ``theta_tilde`` (the worst distance of θ̂ to the box). :math:`K_I` grows exactly ∝ c for
    M_g → c M_g and with :math:`\omega_\sigma^2`. Starting from :math:`\omega_\sigma = \omega_0` on
    every joint, with the sampling limit :math:`r_{max}` = :data:`HOLD_SAMPLING` · 2π/ΔT (and a
    fifth of the velocity filter's cut-off [rad/s] when there is one):

    1. ``inertia(kp)`` (:func:`gain_inertia` at :math:`k_p = 2\omega_\sigma` per joint) gives M_g;
       it is **scaled** by the smallest c ≥ 1 with :math:`\sum_i r_i \le` ``target``, within the
       sampling limit (c ≤ r_max / fastest σ-rate) and the effort headroom (the proportional torque
       :math:`2\omega_i k c M_{g,ii}` · ``error_scale`` within ``headroom``, as in :func:`gain_inertia`);
    2. while :math:`\sum_i r_i` > ``target``, the **integrator corners** are raised by ``step``:
       all at once, or else that of one joint, the largest :math:`r_i` first (and 1 redone), the
       first move for which every pole of the sampled loop linearized along the
       trajectory (:func:`sampled_loop_poles`) keeps a damping ratio of at least the floor, its
       largest :math:`|s|` stays below :math:`r_{max}`, :math:`\omega_i \le r_{max}/4`, the raised
       joints' proportional torque fits their headroom and :math:`\sum_i r_i` decreases;
    3. while :math:`\sum_i r_i` > ``target``, **one diagonal entry** of c M_g (the stiffness of one
       joint: :math:`K, K_P, K_I` all scale with it) is raised by ``step``, the largest
       :math:`r_i` first, under the same damping, pole and headroom checks and the σ-rate
       :math:`k\max_t\lambda_{max}(M^{-1}M_g) \le r_{max}`. Raising a diagonal keeps M_g s.p.d.

    Each step stops when no move is admissible. The damping floor is min(``zeta_floor``, the
    damping of the default gains: c = 1, :math:`\omega_\sigma = \omega_0`, the gains DCARC runs
    with on the same arm), so the design never leaves the loop less damped than they do. ``zeta_floor`` = 0.4
    is the damping of the §7.4.2 SCARA loop at its own inertia (poles at −17.8 ± 38.8j and −10 1/s).
    Adaptive laws do not need any of this: θ̃ → 0 removes d.

    Returns:
        ``(design, gi)``: the :class:`HoldDesign` and the :class:`GainInertia` at its ω_σ (unscaled).
    """
    n = robot.nv
    Ms = plant_samples(robot, trajectory, space, t_span=t_span, n_samples=n_samples)
    Yd = mismatch_rate(robot, trajectory, space, t_span=t_span).transpose(1, 0, 2)  # (n, N, p)
    th = np.abs(np.asarray(theta_tilde, dtype=float))
    hr = np.full(n, np.inf) if headroom is None else np.asarray(headroom, dtype=float)
    zoh = zoh_samples(Ms, control_dt)
    Mq = np.stack([M for M, _, _ in Ms])
    rmax = HOLD_SAMPLING * 2.0 * np.pi / control_dt
    if velocity_cutoff_hz:
        rmax = min(rmax, 2.0 * np.pi * velocity_cutoff_hz / 5.0)

    def fit(gi):  # the proportional torque a joint may take: its headroom, at least the default's
        return np.maximum(hr, 2.0 * omega0 * rate * np.diag(gi.M) * error_scale)

    def poles(Mg, w):
        return sampled_loop_poles(zoh, *integrator_loop(Mg, rate, w, q_rate), control_dt)

    def residual(Mg, w):
        KI = integrator_loop(Mg, rate, w, q_rate)[2]
        R = np.linalg.solve(KI, Yd.reshape(n, -1)).reshape(Yd.shape)
        return (np.abs(R) @ th).max(axis=1)

    def evaluate(w):
        gi = inertia(2.0 * w)
        d = np.diag(gi.M)
        r1 = residual(gi.M, w)  # at c = 1; the residual is exactly ∝ 1/c
        with np.errstate(divide="ignore"):
            cap = min(
                rmax / max(gi.fastest_rate, 1e-12),
                float(np.min(hr / (2 * w * rate * d * error_scale))),
            )
        c = float(np.clip(r1.sum() / target, 1.0, max(1.0, cap)))
        zeta, fast = poles(c * gi.M, w)
        fits = 2.0 * w * rate * c * d * error_scale <= fit(gi)
        return dict(w=w, gi=gi, c=c, r=r1 / c, zeta=zeta, fast=fast, fits=fits, asks=r1.sum() / target)

    cur = evaluate(np.full(n, float(omega0)))
    r0 = float(cur["r"].sum() * cur["c"])
    floor = min(zeta_floor, poles(cur["gi"].M, cur["w"])[0])  # the default gains' damping
    while cur["r"].sum() > target:
        order = np.argsort(-cur["r"])
        for move in [None, *order]:  # every corner at once, then one joint, the worst first
            w2 = cur["w"] * step if move is None else cur["w"].copy()
            if move is not None:
                w2[move] *= step
            if w2.max() > rmax / 4.0:
                continue
            nxt = evaluate(w2)
            raised = w2 > cur["w"]
            if (
                np.all(nxt["fits"][raised])
                and nxt["zeta"] >= floor - 1e-3
                and nxt["fast"] <= rmax
                and nxt["r"].sum() < cur["r"].sum()
            ):
                cur = nxt
                break
        else:
            break
    gi, w = cur["gi"], cur["w"]
    Mg, r, zeta, fast = cur["c"] * gi.M, cur["r"], cur["zeta"], cur["fast"]
    allowed = fit(gi)
    while r.sum() > target:  # 3. one joint's stiffness, the worst first
        for i in np.argsort(-r):
            M2 = Mg.copy()
            M2[i, i] *= step
            if 2.0 * w[i] * rate * M2[i, i] * error_scale > allowed[i] or sigma_rate(Mq, M2, rate) > rmax:
                continue
            r2 = residual(M2, w)
            if r2.sum() >= r.sum():
                continue
            z2, f2 = poles(M2, w)
            if z2 >= floor - 1e-3 and f2 <= rmax:
                Mg, r, zeta, fast = M2, r2, z2, f2
                break
        else:
            break
    notes = []
    if cur["asks"] > cur["c"]:
        notes.append(
            f"sampling/effort limit the gain scale to {cur['c']:.2f} (the residual asks {cur['asks']:.2f})"
        )
    if r.sum() > target:
        notes.append(
            f"predicted residual {r.sum():.4f} rad at the worst θ̃ stays above {target:g} rad: damping "
            f"(≥ {floor:.2f}), sampling ({rmax:.0f} 1/s) and effort headroom limit the corners and stiffness"
        )
    design = HoldDesign(cur["c"], w, r, r0, zeta, floor, fast, tuple(notes), Mg, rmax)
    return design, gi
