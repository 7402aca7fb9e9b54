"""Before/after timing of one closed-loop period, for comparing two checkouts in the same run.

Usage: ``PYTHONPATH=CHECKOUT python benchmarks/ab_loop.py LABEL`` once per checkout, back to back
(for example an older commit extracted with ``git archive COMMIT | tar -x -C DIR``). Prints the
median over 5 runs of µs per 1 ms period of ``simulate``, each with a new controller as a user
builds one: DCARC on the Panda (``uncertain="payload"``, RK4 at 1 ms, ``Sensor(153_600)``, all
records, 1 s) and the Table 7.1 SCARA set-up (``arc_pin/experiments/table_7_1.py``, 100 Hz velocity
filter, 1 s), and of MuJoCo's bare RK4 ``mj_step`` of the same Panda. Used for docs/performance.md.
"""

import sys
import time

import mujoco
import numpy as np

try:
    from arc_pin.robots import load_robot
except ImportError:  # checkouts before the robots package
    from arc_pin.robot import load_robot
from arc_pin.control.presets import make_controller
from arc_pin.experiments import table_7_1 as T
from arc_pin.experiments.run_arm import arm_trajectory
from arc_pin.simulation import Sensor, simulate
from arc_pin.simulation.plants.mujoco import MujocoPlant

robot = load_robot("panda")
traj = arm_trajectory(robot)
plant = T.plant_robot()
mj = MujocoPlant(robot, physics_dt=1e-3)
q0 = traj(0.0)[0]


def panda() -> float:
    c = make_controller("DCARC", robot, traj, "payload", control_dt=1e-3, force=True)
    r = simulate(robot, c, 1.0, sensor=Sensor(153_600))
    return r.meta["wall_time_s"] / (r.n_samples - 1) * 1e6


def scara() -> float:
    c = T.controller("DCARC")
    r = simulate(plant, c, 1.0, control_dt=1e-3, sensor=Sensor.from_robot(plant, cutoff_hz=100.0))
    return r.meta["wall_time_s"] / (r.n_samples - 1) * 1e6


def mj_step() -> float:
    mj.reset(0.0, (q0, np.zeros(robot.model.nv)))
    t = time.perf_counter()
    for _ in range(1000):
        mujoco.mj_step(mj.model, mj.data)
    return (time.perf_counter() - t) * 1e3


if __name__ == "__main__":
    panda(), scara()  # warm up (numba cache, imports)
    out: dict[str, list[float]] = {"panda": [], "scara": [], "mj_step": []}
    for _ in range(5):
        for name, fn in (("panda", panda), ("scara", scara), ("mj_step", mj_step)):
            out[name].append(fn())
    med = {k: float(np.median(v)) for k, v in out.items()}
    label = sys.argv[1] if len(sys.argv) > 1 else "run"
    print(
        label,
        {k: round(v, 1) for k, v in med.items()},
        "panda/mj_step",
        round(med["panda"] / med["mj_step"], 2),
    )
