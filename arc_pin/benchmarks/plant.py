"""Plant-step benchmark: µs per plant step and real-time factor, vs one standard regressor call.

For each robot (the bundled SCARA, the UR5, the 7-DoF Panda) this times, in the same run:

* one ``pin.computeJointTorqueRegressor`` call (the reference, ``ratio`` = 1);
* one :meth:`~arc_pin.simulation.plants.pinocchio.PinocchioPlant.advance` of 1 ms with RK4 (4 ABA
  calls) and with semi-implicit Euler (1 ABA call), friction on;
* one control period of :func:`~arc_pin.simulate` with a zero-torque controller and an encoder
  sensor (the loop overhead every experiment pays on top of its controller);
* with mujoco installed, MuJoCo's bare RK4 ``mj_step`` of 1 ms and
  :meth:`~arc_pin.simulation.plants.mujoco.MujocoPlant.step` on the same arm (:func:`mujoco_rows`).

The real-time factor is ``1 ms / (time of one 1 ms step)``. Goal (issue 2): Panda RK4 1 ms plant
step ≥ 40× faster than real time. Nothing here is asserted in tests.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from arc_pin.progress import track

ROBOTS = ("ucb_nsk_scara", "ur5", "panda")
RTF_GOAL = 40.0


def _time_per_call(fn, *, batch: int, repeats: int) -> np.ndarray:
    """µs per call of ``fn()`` for each of ``repeats`` batches of ``batch`` calls."""
    for _ in range(min(batch, 50)):  # warm up
        fn()
    out = np.empty(repeats)
    for r in range(repeats):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        out[r] = (time.perf_counter() - t0) / batch * 1e6
    return out


def _load(name: str):
    from arc_pin.robots import load_robot

    return load_robot(name)


class _ZeroController:
    def __init__(self, nv, traj):
        self.nv, self.trajectory, self.control_dt = nv, traj, 1e-3
        self._u = np.zeros(nv)

    def reset(self, t0, q, dq):
        pass

    def step(self, t, q, dq):
        return self._u


def run(quick: bool = False, progress: bool = True) -> list[dict]:
    """Benchmark rows (``name, robot, us_p50, us_p99, ratio`` + ``rtf``, ``goal``, ``note``)."""
    from arc_pin.simulation import PinocchioPlant, Sensor, simulate
    from arc_pin.trajectories import Sinusoid

    batch, repeats = (200, 15) if quick else (1000, 40)
    rows: list[dict] = []
    names = ROBOTS
    for name in track(names, "bench plant", progress=None if progress else False):
        try:
            robot = _load(name)
        except Exception as exc:  # a missing robot is reported, not fatal
            rows.append(
                {
                    "name": "plant step rk4 dt=1ms",
                    "robot": name,
                    "us_p50": float("nan"),
                    "us_p99": float("nan"),
                    "ratio": float("nan"),
                    "note": f"skipped: {exc}",
                }
            )
            continue
        model = robot.model
        data = model.createData()
        rng = np.random.default_rng(0)
        q = pin.randomConfiguration(model)
        v = rng.normal(size=model.nv) * 0.5
        a = rng.normal(size=model.nv)

        def regressor(model=model, data=data, q=q, v=v, a=a):
            return pin.computeJointTorqueRegressor(model, data, q, v, a)

        ref = _time_per_call(regressor, batch=batch, repeats=repeats)
        ref50 = float(np.median(ref))
        rname = getattr(robot, "name", name)
        rows.append(
            {
                "name": "pin.computeJointTorqueRegressor (reference)",
                "robot": rname,
                "us_p50": ref50,
                "us_p99": float(np.percentile(ref, 99)),
                "ratio": 1.0,
                "note": f"nv={model.nv}",
            }
        )
        tau = pin.computeGeneralizedGravity(model, data, q).copy()
        rk4_us = float("nan")
        for integ in ("rk4", "semi_implicit"):
            plant = PinocchioPlant(robot, integrator=integ)

            def plant_step(p=plant, q=q, v=v, tau=tau):
                return p.advance(0.0, q, v, tau, 1e-3)

            times = _time_per_call(plant_step, batch=batch, repeats=repeats)
            p50 = float(np.median(times))
            rtf = 1e3 / p50
            row: dict[str, object] = {
                "name": f"plant step {integ} dt=1ms",
                "robot": rname,
                "us_p50": p50,
                "us_p99": float(np.percentile(times, 99)),
                "ratio": p50 / ref50,
                "rtf": rtf,
                "note": f"{rtf:.0f}x real time",
            }
            if integ == "rk4" and rname == "panda":  # the goal is stated for the 7-DoF Panda
                row["goal"] = f">= {RTF_GOAL:.0f}x real time"
                row["goal_met"] = bool(rtf >= RTF_GOAL)
                met = "met" if rtf >= RTF_GOAL else "NOT met"
                row["note"] = f"{rtf:.0f}x real time (goal >= {RTF_GOAL:.0f}x: {met})"
            rows.append(row)
            if integ == "rk4":
                rk4_us = p50
        rows += mujoco_rows(robot, q, v, tau, ref50=ref50, pin_rk4_us=rk4_us, batch=batch, repeats=repeats)
        # full loop overhead: simulate() with a zero-torque controller and an encoder sensor
        if model.nq == model.nv:
            q0 = pin.neutral(model)
            traj = Sinusoid(q0, 0.1, 0.5)
            t_final = 0.2 if quick else 1.0
            per_list: list[float] = []
            for _ in range(3):
                res = simulate(
                    robot,
                    _ZeroController(model.nv, traj),
                    t_final,
                    sensor=Sensor(153_600),
                    q0=q0,
                    dq0=np.zeros(model.nv),
                )
                per_list.append(res.meta["wall_time_s"] / (res.n_samples - 1) * 1e6)
            per = np.array(per_list)
            p50 = float(np.median(per))
            rows.append(
                {
                    "name": "simulate() per 1 ms period, zero ctrl, rk4",
                    "robot": rname,
                    "us_p50": p50,
                    "us_p99": float(per.max()),
                    "ratio": p50 / ref50,
                    "rtf": 1e3 / p50,
                    "note": f"{1e3 / p50:.0f}x real time, loop + sensor + records",
                }
            )
    return rows


def mujoco_rows(robot, q, v, tau, *, ref50: float, pin_rk4_us: float, batch: int, repeats: int) -> list[dict]:
    """MuJoCo's bare RK4 ``mj_step`` of 1 ms and ``MujocoPlant.step``, same arm compiled from the URDF.

    Rows are empty when mujoco is not installed. ``ratio`` is against the regressor call as in the
    other rows; the note gives the time as a multiple of the Pinocchio plant's RK4 step measured
    in the same run (``pin_rk4_us``).
    """
    try:
        import mujoco

        from arc_pin.simulation.plants.mujoco import MujocoPlant
    except ImportError:
        return []
    version = mujoco.__version__
    plant = MujocoPlant(robot, physics_dt=1e-3)
    plant.reset(0.0, (q, v))
    model, data = plant.model, plant.data
    data.ctrl[:] = tau
    rows = []
    for name, fn in (
        ("mujoco mj_step rk4 dt=1ms", lambda: mujoco.mj_step(model, data)),
        ("MujocoPlant.step rk4 dt=1ms", lambda: plant.step(0.0, tau, 1e-3)),
    ):
        plant.reset(0.0, (q, v))  # the same state as the Pinocchio rows (the arm drifts a little)
        times = _time_per_call(fn, batch=batch, repeats=repeats)
        p50 = float(np.median(times))
        rows.append(
            {
                "name": name,
                "robot": getattr(robot, "name", "?"),
                "us_p50": p50,
                "us_p99": float(np.percentile(times, 99)),
                "ratio": p50 / ref50,
                "rtf": 1e3 / p50,
                "note": f"{p50 / pin_rk4_us:.2f}x the Pinocchio plant's rk4 step (mujoco {version})",
            }
        )
    return rows
