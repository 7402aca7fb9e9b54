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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arc_pin._checks import symmetric

__all__ = ["GainInertia", "gain_inertia", "mean_inertia", "SCARA_M11"]

#: SCARA joint-1 inertia M11(0) [kg·m²] that the §7.4.2 gains were tuned for.
SCARA_M11 = 3.508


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

    def fastest(d):
        Mg = Mbar + np.diag(d)
        return rate * max(float(np.linalg.eigvals(np.linalg.solve(M, Mg)).real.max()) for M in Ms)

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
