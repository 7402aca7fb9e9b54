r"""Can this arm follow this trajectory with any parameter of the box? A report, joint by joint.

For a robot, a desired trajectory :math:`q_d(t)` and a parameter box
:math:`\Omega_\theta = [\theta_{min}, \theta_{max}]` (a :class:`~arc_pin.parameters.ParameterSpace`),
the torque that tracks the trajectory exactly is affine in θ (7.2):

.. math::

    \tau(t, \theta) = W(q_d, \dot q_d, \dot q_d, \ddot q_d)\,(\phi_0 + P\theta)
                   = a(t) + Y(t)\,\theta

with the friction of the robot model included (:func:`~arc_pin.dynamics.full_regressor`: rigid
body, armature, viscous and Coulomb friction). The **worst case over the box** of each joint's
torque is exact, not a bound: with the centre :math:`\theta_c` and half-width :math:`h` of the box,

.. math::

    \max_{\theta\in\Omega_\theta} |\tau_i(t,\theta)| = |a_i(t) + Y_i(t)\theta_c| + |Y_i(t)|\,h

(an affine function's extreme over a box is at a vertex, and this is the value at the best vertex
for joint i and time t; different joints and times may pick different vertices, so the report is
the worst vertex per joint and instant). The report compares it with the effort limits, and the
trajectory with the joint position and velocity limits, sampled every ``dt`` over
``[0, t_final]``, and gives the margin per joint (limit minus peak, negative when violated).

**Limits not given.** A URDF effort or velocity limit of 0 (or a missing or infinite one) means
"not given". Such a joint is reported in :attr:`FeasibilityReport.not_given` and is not checked
against anything: it is never taken as a real limit of 0, and never silently as a limit.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass, field, fields

import numpy as np

from arc_pin.errors import InfeasibleError, ShapeError

__all__ = ["FeasibilityReport", "feasibility_report", "check_feasible", "given_limit", "position_limits"]


#: the reports of the last inputs, keyed by the digest of everything a report is computed from (a
#: sweep builds the same controller on the same trajectory for each of its runs); bounded, locked
_REPORTS: OrderedDict[str, FeasibilityReport] = OrderedDict()
_REPORTS_KEPT = 32
_REPORTS_LOCK = threading.Lock()


def _digest(model, *parts) -> str | None:
    """SHA-256 of the model and of the other inputs (strings, and arrays with shapes and dtypes).

    The model enters as Pinocchio's serialization: every inertia, placement, joint and limit. None
    when Pinocchio cannot serialize the model (then the report is computed and not kept).
    """
    try:
        h = hashlib.sha256(model.saveToString().encode())
    except (RuntimeError, TypeError, ValueError):
        return None
    for part in parts:
        if isinstance(part, np.ndarray):
            a = np.ascontiguousarray(part)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(repr(part).encode())
    return h.hexdigest()


def given_limit(raw) -> np.ndarray:
    """A URDF limit vector with "not given" (0, negative, NaN or infinite) as NaN."""
    lim = np.array(raw, dtype=float)
    return np.where(np.isfinite(lim) & (lim > 0), lim, np.nan)


@dataclass(frozen=True)
class FeasibilityReport:
    r"""Peaks and margins per joint of one (robot, trajectory, parameter box).

    Arrays are per joint (nv,); a limit that is not given is NaN and so is its margin.

    Attributes:
        robot: the robot's name.
        joints: joint names.
        effort_peak: worst case over the box of :math:`\max_t |\tau_i|` [N·m or N].
        effort_time: the time [s] of that peak.
        effort_limit: the URDF effort limit (NaN: not given).
        speed_peak: :math:`\max_t |\dot q_{d,i}|` [rad/s or m/s]; speed_time its time [s].
        velocity_limit: the URDF velocity limit (NaN: not given).
        position_min, position_max: the range of q_d,i [rad or m] (tangent coordinates).
        lower, upper: the position limits (NaN: not given).
        t_final: horizon checked [s]; theta_worst: the box (lower, upper) used.
    """

    robot: str
    joints: tuple[str, ...]
    effort_peak: np.ndarray
    effort_time: np.ndarray
    effort_limit: np.ndarray
    speed_peak: np.ndarray
    speed_time: np.ndarray
    velocity_limit: np.ndarray
    position_min: np.ndarray
    position_max: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    t_final: float
    box: tuple[np.ndarray, np.ndarray] = field(repr=False)

    @property
    def effort_margin(self) -> np.ndarray:
        """Effort limit minus worst-case peak [N·m] (NaN where no limit is given)."""
        return self.effort_limit - self.effort_peak

    @property
    def velocity_margin(self) -> np.ndarray:
        """Velocity limit minus peak speed [rad/s] (NaN where no limit is given)."""
        return self.velocity_limit - self.speed_peak

    @property
    def position_margin(self) -> np.ndarray:
        """The smaller distance [rad] of q_d's range to either position limit (NaN: none given)."""
        return np.minimum(self.position_min - self.lower, self.upper - self.position_max)

    @property
    def effort_use(self) -> np.ndarray:
        """Worst-case peak over the effort limit [-] per joint (NaN where no limit is given)."""
        return self.effort_peak / self.effort_limit

    @property
    def not_given(self) -> tuple[str, ...]:
        """One note per kind of limit that the URDF does not give (0 or missing)."""
        notes = []
        for what, lim in (
            ("effort", self.effort_limit),
            ("velocity", self.velocity_limit),
            ("position", self.lower + self.upper),
        ):
            idx = np.flatnonzero(np.isnan(lim))
            if idx.size:
                names = ", ".join(self.joints[i] for i in idx)
                notes.append(f"{what} limit not given (0 or missing in the URDF) for {names}: not checked")
        return tuple(notes)

    @property
    def violations(self) -> tuple[str, ...]:
        """One sentence per violated limit: which joint, when, by how much."""
        out = []
        lo, hi = self.box
        box = f"θ in [{', '.join(f'{x:g}' for x in lo)}] .. [{', '.join(f'{x:g}' for x in hi)}]"
        for i, j in enumerate(self.joints):
            if self.effort_margin[i] < 0:
                out.append(
                    f"joint {j!r} needs {self.effort_peak[i]:.3g} N·m at t = {self.effort_time[i]:.3g} s "
                    f"(worst case over {box}, friction included) against its effort limit "
                    f"{self.effort_limit[i]:.3g} N·m: {-self.effort_margin[i]:.3g} N·m over"
                )
            if self.velocity_margin[i] < 0:
                out.append(
                    f"joint {j!r} moves at {self.speed_peak[i]:.3g} rad/s at t = {self.speed_time[i]:.3g} s "
                    f"against its velocity limit {self.velocity_limit[i]:.3g} rad/s"
                )
            if self.position_margin[i] < 0:
                out.append(
                    f"joint {j!r} goes to [{self.position_min[i]:.3g}, {self.position_max[i]:.3g}] rad, "
                    f"outside its range [{self.lower[i]:.3g}, {self.upper[i]:.3g}] rad"
                )
        return tuple(out)

    @property
    def feasible(self) -> bool:
        """No given limit is violated."""
        return not self.violations

    def text(self) -> str:
        """A table: joint, effort peak / limit / margin, speed peak / limit, position margin."""
        lines = [
            f"feasibility of {self.robot} over {self.t_final:g} s: "
            + ("feasible" if self.feasible else "INFEASIBLE"),
            f"  {'joint':24s} {'|τ| peak':>9s} {'limit':>8s} {'margin':>8s} {'|q̇| peak':>9s} "
            f"{'limit':>7s} {'q margin':>9s}",
        ]
        for i, j in enumerate(self.joints):
            lines.append(
                f"  {j[:24]:24s} {self.effort_peak[i]:9.3g} {self.effort_limit[i]:8.3g} "
                f"{self.effort_margin[i]:8.3g} {self.speed_peak[i]:9.3g} {self.velocity_limit[i]:7.3g} "
                f"{self.position_margin[i]:9.3g}"
            )
        lines += [f"  note: {n}" for n in self.not_given]
        lines += [f"  violated: {v}" for v in self.violations]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-able summary (NaN limits as None)."""

        def lst(a):
            return [None if not np.isfinite(x) else float(x) for x in a]

        return {
            "robot": self.robot,
            "feasible": self.feasible,
            "joints": list(self.joints),
            "effort_peak": lst(self.effort_peak),
            "effort_limit": lst(self.effort_limit),
            "effort_margin": lst(self.effort_margin),
            "speed_peak": lst(self.speed_peak),
            "velocity_limit": lst(self.velocity_limit),
            "position_margin": lst(self.position_margin),
            "not_given": list(self.not_given),
            "violations": list(self.violations),
        }


def _friction_filled(robot, space) -> np.ndarray:
    """φ0 of ``space`` with the robot's friction where the space neither has it nor makes it uncertain."""
    nv = robot.nv
    phi0 = np.array(space.phi0, dtype=float)
    P = np.asarray(space.P, dtype=float)
    for k, value in ((2, robot.viscous), (1, robot.coulomb)):
        rows = slice(phi0.size - k * nv, phi0.size - (k - 1) * nv)
        fixed = ~np.any(P[rows] != 0, axis=1) & (phi0[rows] == 0)
        phi0[rows] = np.where(fixed, np.asarray(value, dtype=float), phi0[rows])
    return phi0


def position_limits(model) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper position limits (nv,) [rad or m] in tangent coordinates about the neutral.

    NaN where not given: a joint with nq ≠ 1 (continuous: unbounded), non-finite limits, an empty
    range or one wider than 1e6 (URDF parsers' stand-in for "none").
    """
    lo, hi = np.full(model.nv, np.nan), np.full(model.nv, np.nan)
    for j in model.joints[1:]:
        if j.nq != 1 or j.nv != 1:
            continue
        a, b = float(model.lowerPositionLimit[j.idx_q]), float(model.upperPositionLimit[j.idx_q])
        if np.isfinite(a) and np.isfinite(b) and a < b and b - a < 1e6:
            lo[j.idx_v], hi[j.idx_v] = a, b
    return lo, hi


#: samples per block of regressors in :func:`feasibility_report` (bounds its memory on long horizons)
_BLOCK = 1024


def feasibility_report(
    robot, trajectory, space="payload", *, t_final: float = 10.0, dt: float = 0.005
) -> FeasibilityReport:
    """Worst-case torques over the parameter box, speeds and positions along ``trajectory``.

    Args:
        robot: the nominal :class:`~arc_pin.robots.Robot` (its friction is included).
        trajectory: callable ``t -> (qd, dqd, ddqd)``.
        space: a :class:`~arc_pin.parameters.ParameterSpace` of ``robot`` or a preset name
            (``"payload"``: the payload mass over its bounds).
        t_final: horizon [s] sampled from 0.
        dt: sampling step [s].

    Returns:
        a :class:`FeasibilityReport`.
    """
    import pinocchio as pin

    from arc_pin.dynamics import full_regressor, n_phi
    from arc_pin.parameters import make_parameter_space
    from arc_pin.trajectories import FunctionTrajectory, Trajectory

    space = make_parameter_space(robot, space)
    model, data = robot.model, robot.model.createData()
    phi0, P = _friction_filled(robot, space), np.asarray(space.P, dtype=float)
    lo, hi = np.asarray(space.lower, float), np.asarray(space.upper, float)
    phi_c, phi_h = phi0 + P @ (0.5 * (lo + hi)), 0.5 * (hi - lo)
    ts = np.arange(0.0, float(t_final) + 0.5 * dt, dt)
    n = robot.nv
    traj = trajectory if isinstance(trajectory, Trajectory) else FunctionTrajectory(trajectory)
    if (traj.nq, traj.nv) != (model.nq, n):
        raise ShapeError(
            f"trajectory gives qd ({traj.nq},), dqd ({traj.nv},); expected ({model.nq},), ({n},)"
        )
    qd, dqd, ddqd = traj.sample(ts)  # one vectorized pass for the closed-form trajectories
    effort, velocity = given_limit(robot.effort_limit), given_limit(robot.velocity_limit)
    key = _digest(
        model, robot.name, tuple(robot.joint_names), effort, velocity, phi0, P, lo, hi, ts, qd, dqd, ddqd
    )
    with _REPORTS_LOCK:
        known = None if key is None else _REPORTS.get(key)
    if known is not None:
        return known
    tau = np.empty((ts.size, n))
    # W(q_d, q̇_d, q̇_d, q̈_d) per sample into blocks of one buffer, then |W φ_c| + |W P| φ_h per block
    W = np.zeros((min(ts.size, _BLOCK), n, n_phi(model)))
    for k0 in range(0, ts.size, _BLOCK):
        k1 = min(ts.size, k0 + _BLOCK)
        for k in range(k0, k1):
            full_regressor(model, data, qd[k], dqd[k], dqd[k], ddqd[k], out=W[k - k0], check=False)
        Wb = W[: k1 - k0]
        tau[k0:k1] = np.abs(Wb @ phi_c) + np.abs(Wb @ P) @ phi_h
    speed = np.abs(dqd)
    q_ref = pin.neutral(model)
    if model.nq == n:  # every joint is revolute or prismatic: the tangent difference is q - q_ref
        pos = qd - q_ref
    else:
        pos = np.array([pin.difference(model, q_ref, qk) for qk in qd]).reshape(ts.size, n)
    ke, ks = tau.argmax(axis=0), speed.argmax(axis=0)
    cols = np.arange(n)
    lower, upper = position_limits(model)
    report = FeasibilityReport(
        robot=robot.name,
        joints=tuple(robot.joint_names),
        effort_peak=tau[ke, cols],
        effort_time=ts[ke],
        effort_limit=effort,
        speed_peak=speed[ks, cols],
        speed_time=ts[ks],
        velocity_limit=velocity,
        position_min=pos.min(axis=0),
        position_max=pos.max(axis=0),
        lower=lower,
        upper=upper,
        t_final=float(t_final),
        box=(lo, hi),
    )
    for f in fields(report):  # shared by every caller with these inputs: read-only
        value = getattr(report, f.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    if key is not None:
        with _REPORTS_LOCK:
            _REPORTS[key] = report
            while len(_REPORTS) > _REPORTS_KEPT:
                _REPORTS.popitem(last=False)
    return report


def check_feasible(report: FeasibilityReport, *, force: bool = False, what: str = "the run") -> None:
    """Raise :class:`~arc_pin.errors.InfeasibleError` naming every violated limit, unless ``force``.

    The message says which joint, when, by how much, and what to do.
    """
    if report.feasible or force:
        return
    raise InfeasibleError(
        f"{what} on {report.robot} is not feasible within its limits:\n  "
        + "\n  ".join(report.violations)
        + "\nWhat to do: slow the trajectory or shrink its amplitudes (arc_pin.trajectories."
        "exciting_trajectory chooses them from the limits), lower the parameter bounds (e.g. the "
        "payload bound, upper=...), or run anyway with force=True (arc-pin run --force)."
    )
