r"""Controller benchmark: µs per ``step`` of every preset, against one ``pin.computeJointTorqueRegressor``.

For the bundled SCARA (``uncertain="payload"``) and the 7-DoF Panda (``uncertain="links"``, p = 70),
each preset is built with its default gains, reset on its desired trajectory and stepped along a
pre-recorded sequence of measured states (the desired motion plus seeded offsets), one control
period apart. The desired trajectory is precomputed on the control grid first
(:meth:`~arc_pin.control.controller.ARCController.precompute`), and for the ``desired``-compensation
presets (DCARC, DCAL, DCRC, ARCAG) so is :math:`Y(q_d, \dot q_d, \dot q_d, \ddot q_d)`; the lazy
path computes the same values once per grid point. Every call is timed individually
(``perf_counter_ns``); the reference ``pin.computeJointTorqueRegressor`` call on the same robot is
timed in the same run, interleaved with the steps (one reference call per step) so that machine
load hits both alike.

Goals on the Panda (issue 3): ASMC ≤ 3× one regressor call, DCARC ≤ 1.5×, p99 ≤ 250 µs (25 % of a
1 ms period). Nothing here is asserted in tests.

Each row says which path ran (``path``: ``"numba"`` — the law of :mod:`arc_pin.control.law`
compiled by numba, installed with the ``fast`` extra — or ``"numpy"``, the same source run by
Python; set ``ARC_PIN_NO_NUMBA=1`` before the run to time it). The law is compiled (or loaded from
numba's on-disk cache) when the first controller is built, before any timing.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

CASES = (("ucb_nsk_scara", "payload"), ("panda", "links"))
GOALS = {("panda", "ASMC"): 3.0, ("panda", "DCARC"): 1.5}
P99_GOAL_US = 250.0


def _trajectory(robot):
    if robot.name == "ucb_nsk_scara":
        from arc_pin.trajectories import chapter7_trajectory

        return chapter7_trajectory()
    from arc_pin.experiments.run_arm import arm_trajectory

    return arm_trajectory(robot)


def _time_preset(name, robot, uncertain, traj, n_steps, dt, rng):
    from arc_pin.control.presets import make_controller

    # force: the bundled SCARA with friction exceeds joint 2's effort limit by 0.8 N·m at the 10 kg
    # bound of the payload box; a timing benchmark is not about feasibility
    ctrl = make_controller(name, robot, traj, uncertain, control_dt=dt, force=True)
    qd, dqd, _ = traj.sample(np.arange(n_steps) * dt)
    qs = qd + 1e-3 * rng.standard_normal(qd.shape)
    dqs = dqd + 1e-2 * rng.standard_normal(dqd.shape)
    ctrl.reset(0.0, qs[0], dqs[0])
    ctrl.precompute(n_steps * dt)  # desired trajectory (and, for "desired" laws, Y(qd, ...)) on the grid
    model = robot.model
    data = model.createData()
    ref = np.empty(n_steps)
    st = np.empty(n_steps)
    clock = time.perf_counter_ns
    step = ctrl.step
    for k in range(n_steps):
        q, dq = qs[k], dqs[k]
        t0 = clock()
        pin.computeJointTorqueRegressor(model, data, q, dq, dq)
        t1 = clock()
        step(k * dt, q, dq)
        t2 = clock()
        ref[k] = t1 - t0
        st[k] = t2 - t1
    warm = min(50, n_steps // 10)
    return (
        st[warm:] * 1e-3,
        ref[warm:] * 1e-3,
        ctrl.p,
        ("numba" if getattr(ctrl, "uses_kernel", False) else "numpy"),
    )


def run(quick: bool = False, progress: bool = True) -> list[dict]:
    """Rows ``name, robot, us_p50, us_p99, ratio`` (+ ``goal``, ``note``) for every preset and case."""
    from arc_pin.control.presets import PRESET_NAMES
    from arc_pin.robots import load_robot

    n_steps = 400 if quick else 3000
    dt = 1e-3
    rows: list[dict] = []
    for robot_name, uncertain in CASES:
        robot = load_robot(robot_name, geometry=False)
        traj = _trajectory(robot)
        rng = np.random.default_rng(0)
        ref_all = []
        for name in PRESET_NAMES:
            st, ref, p, path = _time_preset(name, robot, uncertain, traj, n_steps, dt, rng)
            ref_all.append(ref)
            p50, p99, r50 = float(np.percentile(st, 50)), float(np.percentile(st, 99)), float(np.median(ref))
            row = {
                "name": f"controller step {name}",
                "robot": robot_name,
                "us_p50": p50,
                "us_p99": p99,
                "ratio": p50 / r50,
                "uncertain": uncertain,
                "p": int(p),
                "ref_us_p50": r50,
                "path": path,
            }
            goal = GOALS.get((robot_name, name))
            notes = [f"uncertain={uncertain} p={p} path={path}"]
            if goal is not None:
                row["goal"] = goal
                notes.append(f"goal ratio <= {goal}: {'met' if p50 / r50 <= goal else 'NOT met'}")
            if robot_name == "panda":
                notes.append(f"p99 <= {P99_GOAL_US:.0f} us: {'met' if p99 <= P99_GOAL_US else 'NOT met'}")
            row["note"] = "; ".join(notes)
            rows.append(row)
            if progress:
                print(
                    f"  {robot_name:14s} {name:9s} p50 {p50:7.1f} us  p99 {p99:7.1f} us  "
                    f"ratio {p50 / r50:5.2f}  ({path})",
                    flush=True,
                )
        ref = np.concatenate(ref_all)
        rows.append(
            {
                "name": "pin.computeJointTorqueRegressor (reference)",
                "robot": robot_name,
                "us_p50": float(np.percentile(ref, 50)),
                "us_p99": float(np.percentile(ref, 99)),
                "ratio": 1.0,
                "note": "timed interleaved with the steps above",
            }
        )
    return rows
