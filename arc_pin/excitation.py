r"""Exciting trajectories that an arm can follow at its parameter bound, by construction.

:func:`exciting_trajectory` returns a :class:`~arc_pin.trajectories.MultiSine` (re-exported by
:mod:`arc_pin.trajectories`) whose peak speeds, excursions and worst-case torques over the
parameter box are chosen from the arm's limits (docs/robots.md, "Feasibility before running").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from arc_pin._checks import as_vector
from arc_pin.errors import InfeasibleError, ShapeError, TrajectoryError

if TYPE_CHECKING:
    from arc_pin.trajectories import MultiSine

__all__ = ["exciting_trajectory"]


def _unit_shapes(n: int, L: int, f0: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seeded Fourier coefficients (n, L) scaled to a sampled peak speed of 1 [rad/s] at ``f0``.

    Returns ``(a, b, rho)`` with ``rho`` (n,) [s] the sampled peak excursion per unit peak speed.
    """
    from arc_pin.trajectories import MultiSine

    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.0, 1.0, (n, L))
    b = rng.uniform(-1.0, 1.0, (n, L))
    unit = MultiSine(np.zeros(n), a, b, f0)
    q, dq, _ = unit.sample(np.linspace(0.0, 1.0 / f0, _PERIOD_SAMPLES, endpoint=False))
    peak = np.abs(dq).max(axis=0)
    return a / peak[:, None], b / peak[:, None], np.abs(q).max(axis=0) / peak


#: samples per period for the peak speeds, excursions and accelerations of exciting_trajectory
_PERIOD_SAMPLES = 2000


def _gravity_offset(robot, theta, lo, hi, start) -> np.ndarray:
    r"""The configuration in [lo, hi] minimizing :math:`\sum_i (G_i(q,\theta)/\bar\tau_i)^2`."""
    from scipy.optimize import minimize

    from arc_pin.dynamics import gravity
    from arc_pin.robots.feasibility import given_limit

    model, data = robot.model, robot.model.createData()
    w = 1.0 / np.nan_to_num(given_limit(robot.effort_limit), nan=np.inf)
    w = np.where(np.isfinite(w) & (w > 0), w, 0.0)
    heavy = robot.with_payload_mass(float(theta)) if theta > 0 else robot
    model, data = heavy.model, heavy.model.createData()

    def cost(q):
        return float(np.sum((gravity(model, data, q) * w) ** 2))

    res = minimize(cost, start, method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)))
    return np.clip(res.x, lo, hi)


def exciting_trajectory(
    robot_or_model,
    *,
    space="payload",
    n_harmonics: int = 4,
    base_freq_hz: float = 0.2,
    position_fraction: float = 0.5,
    velocity_fraction: float = 0.4,
    effort_fraction: float = 0.6,
    min_velocity_fraction: float = 1.0 / 3.0,
    max_freq_hz: float = 0.5,
    acceleration_limit=None,
    default_range: float = 1.0,
    default_velocity: float = 1.0,
    seed: int = 0,
) -> MultiSine:
    r"""A seeded multi-sine that is feasible for the arm at the parameter bound, by construction.

    The construction, per joint i (all peaks are sampled over one period, 2000 samples):

    1. seeded random Fourier coefficients, scaled so the peak speed is
       ``velocity_fraction`` :math:`\cdot\bar v_i` (the URDF velocity limit, ``default_velocity``
       [rad/s] where none is given);
    2. the fundamental :math:`f_0` is raised from ``base_freq_hz`` (up to ``max_freq_hz``) until
       every joint's excursion fits in ``position_fraction`` of its half range (``default_range``
       [rad] about the neutral where no position limit is given);
    3. with a :class:`~arc_pin.robots.Robot` and a parameter ``space`` (default ``"payload"``: the
       payload mass over its bounds), the worst-case torque over the box
       (:func:`~arc_pin.robots.feasibility.feasibility_report`, friction included) must stay within
       ``effort_fraction`` of each given effort limit (the rest is the feedback's headroom). The
       offset is first the middle of the ranges, then the configuration of least weighted gravity
       torque at the upper bound; for each the speeds are lowered in steps down to
       ``min_velocity_fraction`` :math:`\cdot\bar v_i`. The first feasible one is returned.

    Its ``info`` dict says what was chosen (f0, offset kind, speed factor, effort use).

    Args:
        robot_or_model: a :class:`~arc_pin.robots.Robot`, or a bare ``pin.Model`` (then only the
            position and velocity limits are used).
        space: a :class:`~arc_pin.parameters.ParameterSpace`, a preset name, or None (no effort check).
        n_harmonics: number of harmonics L.
        base_freq_hz: smallest fundamental f0 [Hz] (period 1/f0).
        position_fraction: fraction of the half position range used, in (0, 1].
        velocity_fraction: peak speed as a fraction of the velocity limit, in (0, 1].
        effort_fraction: largest worst-case torque as a fraction of the effort limit, in (0, 1].
        min_velocity_fraction: the speed may be lowered down to this fraction for feasibility.
        max_freq_hz: largest fundamental [Hz].
        acceleration_limit: optional peak :math:`|\ddot q_d|` [rad/s²] (scalar or (nv,)), lowering the speeds.
        default_range: half-range [rad] for joints without position limits.
        default_velocity: velocity limit [rad/s] assumed where none is given.
        seed: seed of :func:`numpy.random.default_rng`.

    Returns:
        A :class:`MultiSine` of dimension nv.

    Raises:
        InfeasibleError: no offset and speed in the admissible range keeps every joint within its
            effort limit (the message names the joints and what to do), or a range too small.
    """
    import pinocchio as pin

    from arc_pin.robots.feasibility import given_limit, position_limits
    from arc_pin.trajectories import MultiSine

    robot = robot_or_model if hasattr(robot_or_model, "model") else None
    model = getattr(robot_or_model, "model", robot_or_model)
    if model.nq != model.nv:
        raise ShapeError(
            f"exciting_trajectory needs nq == nv (revolute/prismatic arm), got nq={model.nq}, nv={model.nv}"
        )
    for name, v in (
        ("position_fraction", position_fraction),
        ("velocity_fraction", velocity_fraction),
        ("effort_fraction", effort_fraction),
        ("min_velocity_fraction", min_velocity_fraction),
    ):
        if not (0 < v <= 1):
            raise TrajectoryError(f"{name} must be in (0, 1], got {v!r}")
    if int(n_harmonics) < 1:
        raise TrajectoryError(f"n_harmonics must be >= 1, got {n_harmonics!r}")
    if not (0 < base_freq_hz <= max_freq_hz):
        raise TrajectoryError(
            f"expected 0 < base_freq_hz <= max_freq_hz [Hz], got {base_freq_hz}, {max_freq_hz}"
        )
    n, L = model.nv, int(n_harmonics)
    lo, hi = position_limits(model)
    given = ~np.isnan(lo)
    center = np.where(given, 0.5 * (lo + hi), pin.neutral(model))
    half = np.where(given, 0.5 * (hi - lo), default_range)
    vbar = np.nan_to_num(given_limit(model.velocityLimit), nan=default_velocity)
    speed = velocity_fraction * vbar
    a, b, rho = _unit_shapes(n, L, base_freq_hz, seed)
    f0 = max(base_freq_hz, float(np.max(base_freq_hz * speed * rho / (position_fraction * half))))
    if f0 > max_freq_hz * (1 + 1e-12):
        i = int(np.argmax(speed * rho / half))
        raise InfeasibleError(
            f"joint {i} ({_joint_name(robot, i)}): a range of ±{half[i]:.3g} rad is too small for "
            f"{speed[i]:.3g} rad/s at f0 <= {max_freq_hz} Hz; lower velocity_fraction or raise max_freq_hz"
        )
    rho = rho * base_freq_hz / f0  # the excursion per unit speed shrinks as 1/f0
    if acceleration_limit is not None:
        amax = as_vector(
            np.broadcast_to(np.asarray(acceleration_limit, float), (n,)), n, "acceleration_limit"
        )
        if np.any(amax <= 0):
            raise TrajectoryError(f"acceleration_limit must be > 0 [rad/s²], got {amax}")
        unit = MultiSine(np.zeros(n), a * base_freq_hz / f0, b * base_freq_hz / f0, f0)  # unit peak speed
        acc = np.abs(unit.sample(np.linspace(0.0, 1.0 / f0, _PERIOD_SAMPLES, endpoint=False))[2]).max(axis=0)
        speed = np.minimum(speed, amax / acc)

    def build(offset, k):
        s = k * speed * base_freq_hz / f0  # unit peak speed at f0 (speed scales with f0)
        traj = MultiSine(offset, a * s[:, None], b * s[:, None], f0)
        traj.info = {"f0_hz": f0, "speed_factor": k, "peak_speed": (k * speed).tolist()}
        return traj

    if robot is None or space is None:
        traj = build(center, 1.0)
        traj.info["offset"] = "middle of the ranges"
        return traj
    from arc_pin.parameters import make_parameter_space

    space = make_parameter_space(robot, space)
    return _search(
        robot,
        space,
        build,
        [("middle of the ranges", center)],
        box=(np.where(given, lo, center - default_range), np.where(given, hi, center + default_range)),
        amp=speed * rho,
        k_min=min(1.0, min_velocity_fraction / velocity_fraction),
        effort_fraction=effort_fraction,
        f0=f0,
    )


def _search(robot, space, build, offsets, *, box, amp, k_min, effort_fraction, f0):
    """The first (offset, speed factor) whose trajectory is feasible within ``effort_fraction``.

    Offsets: the given ones, then the least-gravity configuration at the upper bound kept
    ``1.02 amp`` inside the position box (2 % for the sampled peaks); speed factors from 1 down to
    ``k_min`` in 5 geometric steps.
    """
    from arc_pin.robots.feasibility import feasibility_report

    factors = np.geomspace(1.0, k_min, 5) if k_min < 1 else np.ones(1)
    last = None
    for kind, offset in offsets:
        for k in factors:
            traj = build(offset, float(k))
            rep = feasibility_report(robot, traj, space, t_final=1.0 / f0, dt=1.0 / (f0 * 1000))
            use = np.nan_to_num(rep.effort_use, nan=0.0)
            if np.all(use <= effort_fraction) and rep.feasible:
                traj.info.update(
                    offset=kind, effort_use=use.tolist(), payload_box=[*space.lower, *space.upper]
                )
                return traj
            last = rep
        if len(offsets) == 1:  # second candidate: least gravity at the upper bound, inside the ranges
            theta = float(space.upper[0]) if space.kind == "payload" else 0.0
            lo, hi = box[0] + 1.02 * amp, box[1] - 1.02 * amp
            offsets.append(("least gravity", _gravity_offset(robot, theta, lo, hi, offsets[0][1])))
    assert last is not None
    over = [
        f"{last.joints[i]} ({last.effort_peak[i]:.3g} of {last.effort_limit[i]:.3g} N·m)"
        for i in np.flatnonzero(np.nan_to_num(last.effort_use, nan=0.0) > effort_fraction)
    ]
    box_text = ", ".join(
        f"{n} in [{a:g}, {b:g}]" for n, a, b in zip(space.names, space.lower, space.upper, strict=True)
    )
    raise InfeasibleError(
        f"no feasible exciting trajectory for {robot.name} with {box_text}: even at {k_min:.2f} of the "
        f"chosen speeds and at the least-gravity offset the worst-case torque exceeds {effort_fraction:.0%} "
        "of the effort limit at "
        + ", ".join(over or last.violations)
        + ". Lower the parameter bounds (e.g. the payload bound: make_parameter_space(robot, 'payload', "
        "upper=...)) or raise effort_fraction."
    )


def _joint_name(robot, i: int) -> str:
    return robot.joint_names[i] if robot is not None else f"joint {i}"
