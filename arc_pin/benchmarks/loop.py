r"""Closed-loop benchmark: the paths a user takes, as ratios to a reference timed in the same run.

Three goals of issue 11, none asserted in tests:

* **closed loop** — one control period of :func:`~arc_pin.simulate` (DCARC on the Panda,
  ``uncertain="payload"``, RK4 at 1 ms, an encoder :class:`~arc_pin.simulation.sensors.Sensor`, all
  records), a fresh controller per run (so the reference grid and the controller's cache are part
  of the time), against MuJoCo's bare RK4 ``mj_step`` of 1 ms of the same arm compiled from the same
  URDF (:class:`~arc_pin.simulation.plants.mujoco.MujocoPlant`'s model), the two timed alternately in
  the same run; goal ≤ 2×. Skipped without mujoco. Beside it, the period's Pinocchio floor: four
  bare ``pin.aba`` calls, one regressor call and the controller's step with its sample cached (the
  calls a period cannot avoid), as a ratio to the same ``mj_step``.
* **online step** — :meth:`~arc_pin.control.controller.ARCController.step` of ASMC and DCARC on the
  Panda (``uncertain="links"``, p = 70) driven by a user's own loop with a plain Python callable
  trajectory and nothing precomputed (each step is at a new grid point, so the lazy cache fills
  as it goes), minus the callable's own time at the same instant, against one
  ``pin.computeJointTorqueRegressor`` call timed interleaved; goal ≤ 3×.
* **table-7.1** — the wall time of :func:`arc_pin.experiments.table_7_1.reproduce` (what
  ``arc-pin reproduce table-7.1`` runs: ten 10 s runs in two processes, plus the table); goal ≤ 3 s.
  With ``quick`` the 1.5 s horizon is timed instead (the goal is for the full run).
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

LOOP_GOAL = 2.0
ONLINE_GOAL = 3.0
TABLE_GOAL_S = 3.0


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def _closed_loop(quick: bool) -> list[dict]:
    try:
        import mujoco

        from arc_pin.simulation.plants.mujoco import MujocoPlant
    except ImportError:
        return []
    from arc_pin.control.presets import make_controller
    from arc_pin.experiments.run_arm import arm_trajectory
    from arc_pin.robots import load_robot
    from arc_pin.simulation import Sensor, simulate

    robot = load_robot("panda")
    traj = arm_trajectory(robot)
    q0, dq0, _ = traj(0.0)
    mj = MujocoPlant(robot, physics_dt=1e-3)
    t_final, repeats, n_mj = (0.5, 3, 500) if quick else (2.0, 5, 2000)
    loop_us, mj_us, floor_us = [], [], []
    for _ in range(repeats):  # alternate, so that machine load hits both alike
        ctrl = make_controller("DCARC", robot, traj, "payload", control_dt=1e-3, force=True)
        res = simulate(robot, ctrl, t_final, sensor=Sensor(153_600))
        loop_us.append(res.meta["wall_time_s"] / (res.n_samples - 1) * 1e6)
        mj.reset(0.0, (q0, dq0))
        model, data = mj.model, mj.data
        data.ctrl[:] = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q0)
        t0 = time.perf_counter()
        for _ in range(n_mj):
            mujoco.mj_step(model, data)
        mj_us.append((time.perf_counter() - t0) / n_mj * 1e6)
        floor_us.append(_floor_us(robot, ctrl, (q0, dq0, traj(0.0)[2]), n_mj))
    lp, mp = float(np.median(loop_us)), float(np.median(mj_us))
    ratio = lp / mp
    verdict = f"goal <= {LOOP_GOAL:g}x: {_met(ratio <= LOOP_GOAL)}"
    fl = float(np.median(floor_us))
    return [
        {
            "name": "mujoco mj_step rk4 dt=1ms (loop reference)",
            "robot": "panda",
            "us_p50": mp,
            "us_p99": float(max(mj_us)),
            "ratio": 1.0,
            "note": f"bare, same arm from the same URDF (mujoco {mujoco.__version__})",
        },
        {
            "name": "simulate() period DCARC payload rk4+sensor",
            "robot": "panda",
            "us_p50": lp,
            "us_p99": float(max(loop_us)),
            "ratio": ratio,
            "goal": LOOP_GOAL,
            "goal_met": bool(ratio <= LOOP_GOAL),
            "note": f"x mj_step, records, new controller ({verdict})",
        },
        {
            "name": "Pinocchio floor of that period",
            "robot": "panda",
            "us_p50": fl,
            "us_p99": float(max(floor_us)),
            "ratio": fl / mp,
            "note": "x mj_step: 4 pin.aba + 1 regressor + the cached law step, what a period cannot avoid",
        },
    ]


def _floor_us(robot, ctrl, state, n: int) -> float:
    """µs of what one period cannot do without, timed together.

    Four ``pin.aba`` calls (one RK4 step), one regressor call (the desired sample of a grid point)
    and the controller's step with its sample cached.
    """
    model, data = robot.model, robot.model.createData()
    q, dq, ddq = state
    tau = pin.computeGeneralizedGravity(model, data, q)
    ctrl.reset(0.0, q, dq)
    ctrl.step(0.0, q, dq)  # caches the sample at t = 0
    t0 = time.perf_counter()
    for _ in range(n):
        for _ in range(4):
            pin.aba(model, data, q, dq, tau)
        pin.computeJointTorqueRegressor(model, data, q, dq, ddq)
        ctrl.step(0.0, q, dq)
    return (time.perf_counter() - t0) / n * 1e6


def _online(quick: bool) -> list[dict]:
    from arc_pin.control.presets import make_controller
    from arc_pin.robots import load_robot

    robot = load_robot("panda", geometry=False)
    q0 = pin.neutral(robot.model)
    amp, w = 0.2 * np.ones(robot.model.nv), 2 * np.pi * 0.3 * np.ones(robot.model.nv)

    def plain(t: float):  # a user's own callable (no arc_pin Trajectory): q0 + A sin(wt) [rad]
        s, c = np.sin(w * t), np.cos(w * t)
        return q0 + amp * s, amp * w * c, -amp * w * w * s

    n_steps = 400 if quick else 3000
    rng = np.random.default_rng(0)
    ref_states = [plain(k * 1e-3) for k in range(n_steps)]
    qs = np.array([r[0] for r in ref_states]) + 1e-3 * rng.standard_normal((n_steps, robot.model.nv))
    dqs = np.array([r[1] for r in ref_states]) + 1e-2 * rng.standard_normal((n_steps, robot.model.nv))
    model = robot.model
    data = model.createData()
    clock = time.perf_counter_ns
    rows = []
    for name in ("ASMC", "DCARC"):
        ctrl = make_controller(name, robot, plain, "links", control_dt=1e-3, force=True)
        ctrl.reset(0.0, qs[0], dqs[0])
        st, ref, cb = (np.empty(n_steps) for _ in range(3))
        step = ctrl.step
        for k in range(1, n_steps):
            q, dq, t = qs[k], dqs[k], k * 1e-3
            a = clock()
            pin.computeJointTorqueRegressor(model, data, q, dq, dq)
            b = clock()
            plain(t)
            c = clock()
            step(t, q, dq)
            d = clock()
            ref[k], cb[k], st[k] = b - a, c - b, d - c
        warm = max(1, min(50, n_steps // 10))
        st, ref, cb = st[warm:] * 1e-3, ref[warm:] * 1e-3, cb[warm:] * 1e-3
        p50 = float(np.median(st)) - float(np.median(cb))
        r50 = float(np.median(ref))
        ratio = p50 / r50
        rows.append(
            {
                "name": f"online step {name} (plain callable)",
                "robot": "panda",
                "us_p50": p50,
                "us_p99": float(np.percentile(st, 99)),
                "ratio": ratio,
                "goal": ONLINE_GOAL,
                "goal_met": bool(ratio <= ONLINE_GOAL),
                "ref_us_p50": r50,
                "note": (
                    f"links p={ctrl.p}, nothing precomputed, minus the callable's "
                    f"{float(np.median(cb)):.2f} us (goal <= {ONLINE_GOAL:g}x: {_met(ratio <= ONLINE_GOAL)})"
                ),
            }
        )
    return rows


def _table(quick: bool) -> list[dict]:
    from arc_pin.experiments import table_7_1

    t0 = time.perf_counter()
    table_7_1.reproduce(None, quick=quick, progress=False)
    wall = time.perf_counter() - t0
    goal = (
        "goal applies to the full run"
        if quick
        else f"goal <= {TABLE_GOAL_S:g} s: {_met(wall <= TABLE_GOAL_S)}"
    )
    return [
        {
            "name": f"reproduce table-7.1{' --quick' if quick else ''} wall",
            "robot": "ucb_nsk_scara",
            "us_p50": wall * 1e6,
            "us_p99": wall * 1e6,
            "ratio": float("nan"),
            "wall_s": wall,
            "goal": None if quick else TABLE_GOAL_S,
            "goal_met": None if quick else bool(wall <= TABLE_GOAL_S),
            "note": f"{wall:.2f} s on 2 processes ({goal})",
        }
    ]


def run(quick: bool = False, progress: bool = True) -> list[dict]:
    """Rows ``name, robot, us_p50, us_p99, ratio`` (+ ``goal``, ``goal_met``, ``note``) of the three goals."""
    rows: list[dict] = []
    for part in (_closed_loop, _online, _table):
        rows += part(quick)
        if progress:
            print(f"  bench loop: {part.__name__[1:]} done", flush=True)
    return rows
