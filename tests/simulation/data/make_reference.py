"""Write ``simulate_reference.npz``: small-horizon runs of ``arc_pin.simulate`` on a Robot.

The file was written ONCE, from the code before the one-loop rewrite (issue 9, commit b10a21f), so
that ``tests/simulation/test_reference.py`` proves the rewrite changed no array beyond 1e-12.
Re-running this script overwrites the reference with the current code's output (do that only on
purpose, after a deliberate change of the simulation); given case names, it rewrites only those
cases and keeps the others' arrays as they are.

    python tests/simulation/data/make_reference.py [CASE ...]

Rewritten on purpose since: ``asmc_sensor``, when the actual-state model's friction moved from the
measured velocity to the reference velocity q̇_r (``parameters.map_columns``, issue 8; ASMC with
``"payload"`` has the SCARA's friction in its model). The other two cases are still the arrays of
b10a21f.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

CASES = ("dcarc_friction_disturbance", "asmc_sensor", "dcrc_saturation")


def run(case: str):
    """The run of one reference case (same arguments before and after the rewrite)."""
    import inspect

    from arc_pin import load_robot, make_controller, simulate
    from arc_pin.simulation import Sensor
    from arc_pin.trajectories import chapter7_trajectory

    if "force" in inspect.signature(make_controller).parameters:  # the feasibility check came later
        make_controller = functools.partial(make_controller, force=True)
    true = load_robot("ucb_nsk_scara", payload_mass=1.0)
    nominal = load_robot("ucb_nsk_scara")
    traj = chapter7_trajectory()
    if case == "dcarc_friction_disturbance":
        ctrl = make_controller("DCARC", nominal, traj)

        def dist(t, q, dq):
            return np.array([2.0 * np.sin(7.0 * t), -0.5 * np.cos(3.0 * t) + 0.1 * dq[0]])

        return simulate(true, ctrl, 0.3, physics_dt=2.5e-4, disturbance=dist, q0=traj(0.0)[0] + [0.01, -0.02])
    if case == "asmc_sensor":
        ctrl = make_controller("ASMC", nominal, traj)
        sensor = Sensor(position_noise_std=1e-5, velocity_noise_std=1e-3, seed=3)
        return simulate(true, ctrl, 0.3, sensor=sensor, coulomb_smoothing=0.01)
    if case == "dcrc_saturation":
        ctrl = make_controller("DCRC(NI)", nominal, traj)
        true.model.effortLimit[:] = [40.0, 6.0]
        return simulate(true, ctrl, 0.2, physics_dt=5e-4, q0=traj(0.0)[0] + [1.0, -1.5], friction=False)
    raise KeyError(case)


ARRAYS = ("t", "q", "dq", "q_meas", "dq_meas", "qd", "dqd", "u", "u_cmd", "theta_hat")


def arrays(case: str) -> dict[str, np.ndarray]:
    """The recorded arrays (and internal states, prefixed ``internal__``) of one case."""
    r = run(case)
    out = {k: np.asarray(getattr(r, k)) for k in ARRAYS}
    out.update({"internal__" + k: np.asarray(v) for k, v in r.internal.items()})
    return out


if __name__ == "__main__":
    import sys

    path = Path(__file__).with_name("simulate_reference.npz")
    cases = sys.argv[1:] or list(CASES)
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        raise SystemExit(f"unknown cases {unknown}; expected some of {CASES}")
    data = {}
    if sys.argv[1:]:  # keep the other cases' arrays as they are
        with np.load(path, allow_pickle=False) as old:
            data = {k: old[k] for k in old.files if k.split("/", 1)[0] not in cases}
    data.update({f"{c}/{k}": v for c in cases for k, v in arrays(c).items()})
    np.savez_compressed(path, **data)
    print(f"wrote {len(data)} arrays ({', '.join(cases)} computed now)")
