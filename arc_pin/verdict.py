r"""Did a run work? A verdict with its reasons, so that a failed run never looks like a result.

:func:`judge` reads a :class:`~arc_pin.simulation.result.Result` and says *failed* when any of:

* **tracking failed**: a joint's final-window error :math:`e_{iF} = \max_{t \ge T_f - T_w}|e_i(t)|`
  exceeds ``tracking_fraction`` (5 %) of the range the desired motion sweeps on that joint,
  :math:`\max_t q_{d,i} - \min_t q_{d,i}` (at least ``min_range`` = 0.1 rad, so a joint that
  barely moves is judged against 5 mrad). A controller that tracks leaves a small fraction of the
  motion as error; one that lags, oscillates or sags under the payload does not;
* **estimate held at a bound**: an estimated parameter :math:`\hat\theta_j` sits within 0.1 % of the
  box width of :math:`\theta_{min,j}` or :math:`\theta_{max,j}` for more than half of the run (the
  projection (7.28) is holding it; the box is wrong or the adaptation is driven by something else);
* **joints saturated**: a joint's commanded torque exceeds its effort limit on more than half of
  the control instants;
* **diverged**: the simulation stopped on a non-finite or huge state (``diverged_at``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from arc_pin._checks import effort_limits

__all__ = ["Verdict", "judge", "diverged"]


@dataclass(frozen=True)
class Verdict:
    """The outcome of a run: ``ok`` and one sentence per reason it failed.

    Attributes:
        ok: no failure found.
        reasons: what failed, one sentence each (empty when ``ok``).
        checks: the measured quantities behind the verdict (JSON-able).
    """

    ok: bool
    reasons: tuple[str, ...] = ()
    checks: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-able form: ``{"ok": ..., "reasons": [...], "checks": {...}}``."""
        return {"ok": self.ok, "reasons": list(self.reasons), "checks": self.checks}


def diverged(t: float | None, message: str) -> Verdict:
    """The verdict of a run stopped by a divergence at time ``t`` [s]."""
    return Verdict(False, (f"diverged at t = {t} s: {message}",), {"diverged_at": t})


def judge(
    result,
    *,
    joint_names=None,
    lower=None,
    upper=None,
    effort_limit=None,
    window: float = 3.0,
    tracking_fraction: float = 0.05,
    min_range: float = 0.1,
    bound_fraction: float = 0.5,
    saturation_fraction: float = 0.5,
) -> Verdict:
    """Judge one run (see the module docstring for the rules).

    Args:
        result: a Result with ``t``, ``q``, ``qd``, ``theta_hat`` and ``u_cmd`` (or ``u``).
        joint_names: names for the messages (default ``joint i``).
        lower: θ_min of the parameter box of ``theta_hat`` (the check is skipped when None).
        upper: θ_max of the box.
        effort_limit: effort limits (nv,) [N·m]; non-finite or ≤ 0 means none (skipped).
        window: final window T_w [s] (shortened to 30 % of shorter runs).
        tracking_fraction: allowed final error as a fraction of the swept range.
        min_range: smallest range [rad] the fraction applies to.
        bound_fraction: largest fraction of the run an estimate may sit at a bound.
        saturation_fraction: largest fraction of the run a joint may be saturated.
    """
    t = np.asarray(result.t, dtype=float)
    e = np.asarray(result.q, dtype=float) - np.asarray(result.qd, dtype=float)
    n = e.shape[1]
    names = list(joint_names) if joint_names is not None else [f"joint {i}" for i in range(n)]
    tw = min(window, 0.3 * float(t[-1] - t[0]))
    final = t >= t[-1] - tw - 1e-12
    eF = np.abs(e[final]).max(axis=0)
    swept = np.ptp(np.asarray(result.qd, dtype=float), axis=0)
    allowed = tracking_fraction * np.maximum(swept, min_range)
    reasons = [
        f"tracking failed on {names[i]}: final error {eF[i]:.3g} rad > {allowed[i]:.3g} rad "
        f"({tracking_fraction:.0%} of the {swept[i]:.3g} rad it sweeps)"
        for i in np.flatnonzero(eF > allowed)
    ]
    checks: dict = {"eF_joint": eF.tolist(), "eF_allowed": allowed.tolist()}
    th = np.asarray(result.theta_hat, dtype=float)
    if lower is not None and upper is not None and th.size:
        lo, hi = np.asarray(lower, float), np.asarray(upper, float)
        tol = 1e-3 * (hi - lo)
        at = ((th <= lo + tol) | (th >= hi - tol)).mean(axis=0)
        checks["at_bound_fraction"] = at.tolist()
        reasons += [
            f"estimate {j} held at a bound for {at[j]:.0%} of the run"
            for j in np.flatnonzero(at > bound_fraction)
        ]
    if effort_limit is not None:
        lim = effort_limits(effort_limit)
        u = np.asarray(result.u_cmd if getattr(result, "u_cmd", None) is not None else result.u, dtype=float)
        sat = (np.abs(u) >= lim * (1 - 1e-9)).mean(axis=0)
        checks["saturated_fraction"] = sat.tolist()
        reasons += [
            f"{names[i]} saturated for {sat[i]:.0%} of the run"
            for i in np.flatnonzero(sat > saturation_fraction)
        ]
    return Verdict(not reasons, tuple(reasons), checks)
