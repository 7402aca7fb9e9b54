"""µs per closed-loop period for comparing two checkouts in alternating processes (docs/performance.md).

Usage: ``PYTHONPATH=CHECKOUT python benchmarks/period_ab.py LABEL [N] [T]``, alternating checkouts
in the same minutes (e.g. ``for i in 1 2 3; do PYTHONPATH=/tmp/speed_base python ... base 3;
PYTHONPATH=. python ... new 3; done``). One process prints the minimum over ``N`` runs (default 3)
of:

* ``scara``: ``table_7_1._simulate_one("DCARC", T)`` (the Table 7.1 SCARA set-up, T = 10 s by default);
* ``panda``: ``simulate`` of DCARC on the Panda, ``uncertain="payload"``, ``Sensor(153_600)``, 1 s
  (the run of ``benchmarks/ab_loop.py``);
* ``step``: ``PinocchioPlant.step`` of the SCARA and of the Panda (RK4, 1 ms), best of 7 × 5 000,
  from a state reached by 3 000 steps under a sine torque.

A period is ``simulate``'s ``meta["wall_time_s"] / (n_samples - 1)``, so it includes the
controller's precompute at k = 0. With ``--save FILE.npz`` the last runs' ``q, dq, u, theta_hat``
and the plants' final states are saved, so two checkouts can be compared bit for bit.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("label")
    p.add_argument("n", nargs="?", type=int, default=3, help="runs per process (default 3)")
    p.add_argument("t", nargs="?", type=float, default=10.0, help="SCARA horizon [s] (default 10)")
    p.add_argument("--save", default=None, help="an .npz of the last runs' records and plant states")
    a = p.parse_args(argv)

    from arc_pin.control.presets import make_controller
    from arc_pin.experiments import table_7_1 as T
    from arc_pin.experiments.run_arm import arm_trajectory
    from arc_pin.robots import load_robot
    from arc_pin.simulation import Sensor, simulate
    from arc_pin.simulation.plants.pinocchio import PinocchioPlant

    panda_robot = load_robot("panda")
    traj = arm_trajectory(panda_robot)

    def scara(tf):
        _, r, _ = T._simulate_one("DCARC", tf)
        return r.meta["wall_time_s"] / (r.n_samples - 1) * 1e6, r

    def panda():
        c = make_controller("DCARC", panda_robot, traj, "payload", control_dt=1e-3, force=True)
        r = simulate(panda_robot, c, 1.0, sensor=Sensor(153_600))
        return r.meta["wall_time_s"] / (r.n_samples - 1) * 1e6, r

    def step(robot):
        plant = PinocchioPlant(robot)
        n = plant.nv
        plant.reset(0.0, (plant._q + 0.1, np.full(n, 0.1)))
        for k in range(3000):
            plant.step(k * 1e-3, 2.0 * np.sin(k * 1e-2 + np.arange(n)), 1e-3)
        state = np.concatenate((plant._q, plant._v))
        u, best = np.full(n, 0.5), float("inf")
        for _ in range(7):
            t0 = time.perf_counter()
            for _ in range(5000):
                plant.step(0.0, u, 1e-3)
            best = min(best, (time.perf_counter() - t0) / 5000 * 1e6)
        return best, state

    scara(0.1), panda()  # warm up (numba cache, imports)
    ws, wp = [], []
    for _ in range(a.n):
        w, rs = scara(a.t)
        ws.append(w)
        w, rp = panda()
        wp.append(w)
    s_step, s_state = step(T.plant_robot())
    p_step, p_state = step(panda_robot)
    print(
        f"{a.label}: scara {min(ws):.1f} µs/period | panda {min(wp):.1f} µs/period | "
        f"step scara {s_step:.2f} µs, panda {p_step:.2f} µs"
    )
    if a.save:
        np.savez(
            a.save,
            **{f"scara_{k}": getattr(rs, k) for k in ("q", "dq", "u", "theta_hat")},
            **{f"panda_{k}": getattr(rp, k) for k in ("q", "dq", "u", "theta_hat")},
            scara_state=s_state,
            panda_state=p_state,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
