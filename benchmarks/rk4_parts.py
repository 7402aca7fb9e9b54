"""Where one RK4 step of the Pinocchio plant goes: the step against its parts, timed in the same run.

Usage: ``python benchmarks/rk4_parts.py [--robot NAME] [--n N]``.

Each line is the best of 5 loops of ``--n`` calls [µs per step]: ``PinocchioPlant.step`` (RK4 at
1 ms), four ``pin.aba`` calls, four friction terms (``_minus_friction``), the three stages and the
combine of ``integrators`` (``rk4_stage``, ``rk4_combine``), and ``rk4_second_order`` with an
acceleration that returns a constant (its own Python: the rest is the glue around the calls).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="ucb_nsk_scara", help="a load_robot name (default the SCARA)")
    p.add_argument("--n", type=int, default=20000, help="calls per loop (default 20000)")
    a = p.parse_args(argv)

    from arc_pin.robots import load_robot
    from arc_pin.simulation.integrators import rk4_combine, rk4_second_order, rk4_stage
    from arc_pin.simulation.plants.pinocchio import PinocchioPlant, _minus_friction

    robot = load_robot(a.robot)
    plant = PinocchioPlant(robot)
    m, d, n = plant.model, plant.data, plant.nv
    q, v, u = pin.neutral(m), np.full(n, 0.1), np.full(n, 0.5)
    plant.reset(0.0, (q, v))
    out, q2, v2 = np.empty(n), np.empty(n), np.empty(n)
    vis, cou, N = plant.viscous, plant.coulomb, a.n

    def step():
        for _ in range(N):
            plant.step(0.0, u, 1e-3)

    def aba4():
        for _ in range(N):
            for _ in range(4):
                pin.aba(m, d, q, v, u)

    def friction4():
        for _ in range(N):
            for _ in range(4):
                _minus_friction(u, v, vis, cou, out)

    def stages():
        for _ in range(N):
            for _ in range(3):
                rk4_stage(q, v, v, u, 5e-4, True, q2, v2)
            rk4_combine(q, v, v, v, v, u, u, u, u, 1e-3 / 6, True, q2, v2)

    def rk4_body():
        def acc(t, qq, vv):
            return u

        for _ in range(N):
            rk4_second_order(acc, 0.0, q, v, 1e-3, None)

    print(f"{robot.name} (nv = {n}), best of 5 loops of {N} [µs per step]")
    for f in (step, aba4, friction4, stages, rk4_body):
        best = float("inf")
        for _ in range(5):
            t0 = time.perf_counter()
            f()
            best = min(best, (time.perf_counter() - t0) / N * 1e6)
        print(f"  {f.__name__:10s} {best:7.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
