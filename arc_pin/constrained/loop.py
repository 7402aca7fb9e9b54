r"""The sampled-data closed loop shared by the chapter-8 simulations.

:func:`~arc_pin.constrained.plant.simulate_constrained` (§8.1, rigid surface),
:func:`~arc_pin.constrained.compliant.simulate_compliant` (§8.3, compliant wall) and
:func:`~arc_pin.constrained.multiarm.simulate_multiarm` (§8.2, arms holding an object) all run the
same loop: at every sample :math:`t_k = k\,\Delta T` the controller is given the state and a force
measurement and returns :math:`u_k`, held (ZOH) on :math:`[t_k, t_{k+1})` while the plant advances
by ``control_dt / physics_dt`` RK4 steps. What differs (what is measured, what is recorded, how the
plant steps) is passed in as two callables; this module owns the rest: the timing checks, the
sample grid, the divergence guard, the recording of the rows and of the controller's ``state()``,
the progress line and the assembly of the :class:`~arc_pin.simulation.result.Result`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import numpy as np

from arc_pin.errors import DivergenceError, TimingError
from arc_pin.simulation.result import Result

__all__ = ["sample_grid", "torque_limits", "run_sampled", "make_result"]

#: keys of a recorded row that become fields of the Result (all other keys go to ``internal``)
RESULT_KEYS = ("q", "dq", "u", "u_cmd", "theta_hat", "qd", "dqd")


def sample_grid(
    t_final: float, control_dt: float, physics_dt: float, *, strict_horizon: bool = False
) -> tuple[np.ndarray, int]:
    r"""Sampling instants :math:`t_k = k\,\Delta T`, :math:`k = 0..N-1`, and RK4 steps per period.

    Args:
        t_final: horizon [s]; :math:`N = \mathrm{round}(t_f/\Delta T) + 1`.
        control_dt: sampling period :math:`\Delta T` [s], > 0.
        physics_dt: RK4 step [s], > 0, dividing ``control_dt`` exactly.
        strict_horizon: also require ``t_final > 0``.

    Returns:
        ``(ts, nsub)``: the (N,) sampling instants [s] and ``control_dt / physics_dt``.

    Raises:
        TimingError: a non-positive period, a step that does not divide the period (or a
            non-positive horizon with ``strict_horizon``).
    """
    if not (control_dt > 0 and physics_dt > 0 and (t_final > 0 or not strict_horizon)):
        what = "control_dt, physics_dt and t_final" if strict_horizon else "control_dt and physics_dt"
        got = f"{control_dt}, {physics_dt}" + (f", {t_final}" if strict_horizon else "")
        raise TimingError(f"{what} must be > 0 [s]; got {got}")
    nsub = int(round(control_dt / physics_dt))
    if nsub < 1 or abs(nsub * physics_dt - control_dt) > 1e-9 * control_dt:
        raise TimingError(f"physics_dt = {physics_dt} s must divide control_dt = {control_dt} s exactly")
    N = int(round(t_final / control_dt)) + 1
    return np.arange(N) * control_dt, nsub


def torque_limits(robots) -> np.ndarray:
    """Stacked ``effort_limit`` [N·m] of ``robots``; a missing (non-finite or <= 0) limit reads as ∞."""
    return np.concatenate(
        [
            np.where(np.isfinite(lim) & (lim > 0), lim, np.inf)
            for lim in (np.asarray(r.effort_limit, dtype=float).reshape(-1) for r in robots)
        ]
    )


def run_sampled(
    controller,
    ts: np.ndarray,
    nsub: int,
    physics_dt: float,
    state: tuple,
    sample: Callable,
    advance: Callable,
    *,
    u_init: np.ndarray,
    progress: bool = False,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    r"""The loop: guard, sample, record, hold the torque over ``nsub`` plant steps.

    Args:
        controller: object with ``theta_hat`` and ``state() -> dict`` (both recorded at every sample,
            after ``sample`` has called its ``step``).
        ts: sampling instants [s] (:func:`sample_grid`).
        nsub: RK4 steps per sampling period.
        physics_dt: RK4 step [s].
        state: initial plant state, a tuple whose first two entries are :math:`q` [rad] and
            :math:`\dot q` [rad/s].
        sample: ``(k, t, state, u_held) -> (u_cmd, u, extra)``: measures, calls the controller and
            returns the commanded torque, the applied torque ``u`` held on :math:`[t_k, t_{k+1})` and
            a dict of further values to record (``qd``, ``dqd`` and the ``internal`` signals);
            ``u_held`` is the torque held on the previous period (``u_init`` before the first sample).
            ``q, dq, u, u_cmd, theta_hat`` are recorded by the loop.
        advance: ``(t, state, u) -> state``: one RK4 step of ``physics_dt`` from ``t``.
        u_init: torque held before :math:`t = 0` [N·m].
        progress: print a one-line progress indicator to stderr.

    Returns:
        ``(rec, internal)``: the recorded rows and the controller's states, stacked along time.

    Raises:
        DivergenceError: if :math:`q` or :math:`\dot q` becomes non-finite.
    """
    N = ts.size
    t_final = float(ts[-1]) if N else 0.0
    rec: dict[str, list] = {}
    internal: dict[str, list] = {}
    u = np.asarray(u_init, dtype=float)
    for k, t in enumerate(ts):
        if not (np.all(np.isfinite(state[0])) and np.all(np.isfinite(state[1]))):
            raise DivergenceError(f"non-finite state at t = {t:.4f} s", t=t, signal="state")
        u_cmd, u, extra = sample(k, t, state, u)
        row = {"q": state[0], "dq": state[1], "u": u, "u_cmd": u_cmd, "theta_hat": controller.theta_hat}
        row.update(extra)
        for key, val in row.items():
            rec.setdefault(key, []).append(np.array(val, dtype=float, copy=True))
        for key, val in controller.state().items():
            internal.setdefault(key, []).append(np.array(val, dtype=float, copy=True))
        if k == N - 1:
            break
        for i in range(nsub):
            state = advance(t + i * physics_dt, state, u)
        if progress and k % max(1, N // 20) == 0:
            print(f"\r  t = {t:6.3f} / {t_final:g} s", end="", file=sys.stderr)
    if progress:
        print(file=sys.stderr)
    return {k: np.array(v) for k, v in rec.items()}, {k: np.array(v) for k, v in internal.items()}


def make_result(ts: np.ndarray, rec: dict, internal: dict, meta: dict) -> Result:
    """The :class:`Result` of a run: the ``RESULT_KEYS`` rows as fields, the others in ``internal``.

    ``q_meas``/``dq_meas`` are the true ``q``/``dq`` (no sensor model); ``qd``/``dqd`` are NaN when not
    recorded; the controller's states are added to ``internal`` after the recorded rows.
    """
    inner = {k: v for k, v in rec.items() if k not in RESULT_KEYS}
    inner.update(internal)
    return Result(
        t=ts,
        q=rec["q"],
        dq=rec["dq"],
        q_meas=rec["q"],
        dq_meas=rec["dq"],
        qd=rec["qd"] if "qd" in rec else np.full_like(rec["q"], np.nan),
        dqd=rec["dqd"] if "dqd" in rec else np.full_like(rec["dq"], np.nan),
        u=rec["u"],
        u_cmd=rec["u_cmd"],
        theta_hat=rec["theta_hat"].reshape(ts.size, -1),
        internal=inner,
        meta=meta,
    )
