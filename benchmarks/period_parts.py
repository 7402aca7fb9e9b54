"""What each part of a closed-loop period costs, by removing it (docs/performance.md, "Sixth pass").

Usage: ``python benchmarks/period_parts.py [N] [T]``. It runs ``simulate`` of DCARC on the Table 7.1
SCARA set-up (the plant and gains of ``arc_pin/experiments/table_7_1.py``, RK4 at 1 ms, the 153,600-count
encoder with its 100 Hz velocity filter) for ``T`` seconds (default 2), in these variants, each ``N``
times (default 5) in rotation, and prints the minimum µs per period of each:

* ``base``: as ``reproduce table-7.1`` runs it;
* ``noise``: plus Gaussian encoder noise of one count (what the Monte-Carlo study adds);
* ``ideal``: the ideal sensor (no encoder, no filter): the sensor's share;
* ``nosig``: the controller's ``signals()`` (and ``signal_vector()``) return nothing: the share of
  the signals' guard and records;
* ``noplant``: the plant's ``step`` does nothing: the share of the RK4 plant step.

A period is ``meta["wall_time_s"] / (n_samples - 1)``, the controller's precompute included. The
variants change what is simulated (``noplant`` tracks nothing), so only their times mean anything.
"""

from __future__ import annotations

import sys

import numpy as np


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    n = int(argv[0]) if argv else 5
    tf = float(argv[1]) if len(argv) > 1 else 2.0

    from arc_pin.experiments import table_7_1 as T
    from arc_pin.simulation import simulate
    from arc_pin.simulation.plants.pinocchio import PinocchioPlant
    from arc_pin.simulation.sensors import NSK_COUNTS_PER_REV, Sensor

    plant_robot = T.plant_robot(T.TRUE_PAYLOAD)
    nominal, traj = T.nominal_robot(), T.desired_trajectory()

    def period(variant: str) -> float:
        ctrl = T.controller("DCARC", robot=nominal, trajectory=traj)
        noise = 2 * np.pi / NSK_COUNTS_PER_REV if variant == "noise" else None
        sensor = Sensor(NSK_COUNTS_PER_REV, cutoff_hz=100.0, position_noise_std=noise)
        if variant == "ideal":
            sensor = None
        plant = PinocchioPlant(plant_robot, integrator="rk4")
        if variant == "nosig":
            ctrl.signals = dict  # type: ignore[method-assign]
            ctrl.signal_vector = lambda: np.zeros(0)  # type: ignore[method-assign]
        if variant == "noplant":
            plant.step = lambda t, u, h: None  # type: ignore[method-assign]
        r = simulate(plant, ctrl, tf, sensor=sensor, progress=False)
        return r.meta["wall_time_s"] / (r.n_samples - 1) * 1e6

    variants = ("base", "noise", "ideal", "nosig", "noplant")
    period("base")  # compile / load the compiled code first
    best = dict.fromkeys(variants, float("inf"))
    for _ in range(n):
        for v in variants:
            best[v] = min(best[v], period(v))
    print(" | ".join(f"{v} {best[v]:.1f}" for v in variants), "µs/period (min of", n, "runs each)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
