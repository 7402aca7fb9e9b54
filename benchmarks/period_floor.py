"""The Pinocchio floor of a closed-loop period, as ratios to MuJoCo's bare RK4 ``mj_step`` (issue 11).

Usage: ``python benchmarks/period_floor.py [--robot NAME] [--n N]``.

On the arm of issue 11's loop goal (the Panda, DCARC, ``uncertain="payload"``, RK4 at 1 ms) it times,
interleaved in one process, best of 7 loops of ``--n`` calls each [µs]:

* ``mj_step``: MuJoCo's bare RK4 step of the same URDF (the goal's reference);
* ``4 aba``: four bare ``pin.aba`` calls, what one RK4 step of the Pinocchio plant cannot do without;
* ``regressor``: one ``pin.computeJointTorqueRegressor``, what DCARC's desired sample needs per grid
  point (the precompute);
* ``law``: the controller's ``step`` with its desired sample cached (the compiled law and its checks);
* ``plant step``: ``PinocchioPlant.step`` (the four ABA calls and their compiled stages);
* ``simulate``: one period of ``simulate`` (sensor and records included), from ``meta["wall_time_s"]``.

The sum of the first three below the goal's 2× is what is left for the sensor, the records, the
guards, saturation and the loop (docs/performance.md, "Why the goals are not met").
"""

from __future__ import annotations

import argparse
import time


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="panda", help="a load_robot name (default the Panda)")
    p.add_argument("--n", type=int, default=2000, help="calls per loop (default 2000)")
    a = p.parse_args(argv)

    import mujoco
    import pinocchio as pin

    from arc_pin.control.presets import make_controller
    from arc_pin.experiments.run_arm import arm_trajectory
    from arc_pin.robots import load_robot
    from arc_pin.simulation import Sensor, simulate
    from arc_pin.simulation.plants.mujoco import MujocoPlant
    from arc_pin.simulation.plants.pinocchio import PinocchioPlant

    robot = load_robot(a.robot)
    traj = arm_trajectory(robot)
    q0, dq0, ddq0 = traj(0.0)
    model, data = robot.model, robot.model.createData()
    tau = pin.computeGeneralizedGravity(model, data, q0)
    mj = MujocoPlant(robot, physics_dt=1e-3)
    mj.reset(0.0, (q0, dq0))
    mj.data.ctrl[:] = tau
    plant = PinocchioPlant(robot)
    plant.reset(0.0, (q0, dq0))
    ctrl = make_controller("DCARC", robot, traj, "payload", control_dt=1e-3, force=True)
    ctrl.reset(0.0, q0, dq0)
    ctrl.step(0.0, q0, dq0)  # the sample at t = 0 is cached now
    N = a.n

    def mj_step():
        for _ in range(N):
            mujoco.mj_step(mj.model, mj.data)

    def aba4():
        for _ in range(N):
            for _ in range(4):
                pin.aba(model, data, q0, dq0, tau)

    def regressor():
        for _ in range(N):
            pin.computeJointTorqueRegressor(model, data, q0, dq0, ddq0)

    def law():
        for _ in range(N):
            ctrl.step(0.0, q0, dq0)

    def plant_step():
        for _ in range(N):
            plant.step(0.0, tau, 1e-3)

    parts = {"mj_step": mj_step, "4 aba": aba4, "regressor": regressor, "law": law, "plant step": plant_step}
    best = dict.fromkeys(parts, float("inf"))
    for _ in range(7):  # interleaved, so that the host's speed hits every part alike
        for name, f in parts.items():
            t0 = time.perf_counter()
            f()
            best[name] = min(best[name], (time.perf_counter() - t0) / N * 1e6)
    periods = []
    for _ in range(3):
        c = make_controller("DCARC", robot, traj, "payload", control_dt=1e-3, force=True)
        r = simulate(robot, c, 1.0, sensor=Sensor(153_600), progress=False)
        periods.append(r.meta["wall_time_s"] / (r.n_samples - 1) * 1e6)
    best["simulate"] = min(periods)
    ref = best["mj_step"]
    print(f"{robot.name}, best of 7 loops of {N} calls [µs] and the ratio to mj_step")
    for name, us in best.items():
        print(f"  {name:11s} {us:7.2f} µs  {us / ref:5.2f}×")
    floor = best["4 aba"] + best["regressor"] + best["law"]
    print(f"  4 aba + regressor + law = {floor / ref:.2f}× mj_step (the goal: simulate <= 2×)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
