r"""Regressor benchmark: µs per Slotine–Li / parameter-space regressor call vs one standard call.

For each robot (the bundled SCARA, the UR5, the 7-DoF Panda) this times, in the same run and
interleaved batch by batch (so that machine load hits every candidate alike):

* one ``pin.computeJointTorqueRegressor`` call (the reference, ``ratio`` = 1);
* :func:`arc_pin.dynamics.slotine_li_regressor` (hot path ``check=False``, and with input checks);
* :func:`arc_pin.dynamics.full_regressor` (armature and friction columns);
* :meth:`arc_pin.parameters.ParameterSpace.regressor` of the ``"payload"`` and ``"links"`` spaces
  (``check=False``, as controllers call it every control period).

``ratio`` is the median over batches of (time of the candidate) / (time of the standard call in the
neighbouring batch). Goal (issue 2): Slotine–Li on the Panda ≤ 2.5× one standard call. Nothing here
is asserted in tests. The polarization :math:`u = (\dot q + \dot q_r)/2, w = u - \dot q_r` is one call of
:func:`arc_pin.dynamics.polarize` (compiled by numba when installed) into buffers kept on the caller's
``pin.Data``.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from arc_pin.progress import track

ROBOTS = ("ucb_nsk_scara", "ur5", "panda")
SL_GOAL = 2.5


def _batch_us(fn, states, batch: int) -> float:
    n = len(states)
    t0 = time.perf_counter()
    for i in range(batch):
        fn(*states[i % n])
    return (time.perf_counter() - t0) / batch * 1e6


def _candidates(robot) -> dict:
    from arc_pin.dynamics import full_regressor, slotine_li_regressor
    from arc_pin.parameters import make_parameter_space

    model = robot.model
    data = model.createData()
    payload = make_parameter_space(robot, "payload")
    links = make_parameter_space(robot, "links")
    out = np.zeros((model.nv, 10 * (model.njoints - 1) + 3 * model.nv))

    def std(q, dq, dqr, ddqr):
        return pin.computeJointTorqueRegressor(model, data, q, dq, ddqr)

    return {
        "pin.computeJointTorqueRegressor": std,
        "slotine_li_regressor": lambda q, dq, dqr, ddqr: slotine_li_regressor(
            model, data, q, dq, dqr, ddqr, check=False
        ),
        "slotine_li_regressor (checked)": lambda q, dq, dqr, ddqr: slotine_li_regressor(
            model, data, q, dq, dqr, ddqr
        ),
        "full_regressor": lambda q, dq, dqr, ddqr: full_regressor(
            model, data, q, dq, dqr, ddqr, out=out, check=False
        ),
        "ParameterSpace.regressor payload": lambda q, dq, dqr, ddqr: payload.regressor(
            model, data, q, dq, dqr, ddqr, check=False
        ),
        f"ParameterSpace.regressor links (p={links.p})": lambda q, dq, dqr, ddqr: links.regressor(
            model, data, q, dq, dqr, ddqr, check=False
        ),
    }


def run(quick: bool = False, progress: bool = True) -> list[dict]:
    """Benchmark rows (``name, robot, us_p50, us_p99, ratio`` + ``goal``, ``note``)."""
    from arc_pin.robots import load_robot

    batch, repeats = (100, 30) if quick else (500, 100)
    rows: list[dict] = []
    for name in track(ROBOTS, "bench dynamics", progress=None if progress else False):
        try:
            robot = load_robot(name, geometry=False, payload_mass=0.5)
        except Exception as exc:  # a missing robot is reported, not fatal
            rows.append(
                {
                    "name": "dynamics",
                    "robot": name,
                    "us_p50": float("nan"),
                    "us_p99": float("nan"),
                    "ratio": float("nan"),
                    "note": f"skipped: {exc}",
                }
            )
            continue
        model = robot.model
        rng = np.random.default_rng(0)
        states = [(pin.randomConfiguration(model), *rng.standard_normal((3, model.nv))) for _ in range(16)]
        cands = _candidates(robot)
        std = cands["pin.computeJointTorqueRegressor"]
        times = {k: np.empty(repeats) for k in cands}
        ratios = {k: np.empty(repeats) for k in cands}
        for fn in cands.values():  # warm up
            _batch_us(fn, states, 50)
        for r in range(repeats):
            for k, fn in cands.items():
                t_ref = _batch_us(std, states, batch)
                times[k][r] = _batch_us(fn, states, batch)
                ratios[k][r] = times[k][r] / t_ref
        for k in cands:
            row = {
                "name": k,
                "robot": f"{name} ({model.nv})",
                "us_p50": float(np.percentile(times[k], 50)),
                "us_p99": float(np.percentile(times[k], 99)),
                "ratio": float(np.median(ratios[k])),
                "note": "",
            }
            if k == "slotine_li_regressor":
                row["goal"] = SL_GOAL
                if name == "panda":
                    row["note"] = f"goal <= {SL_GOAL}x: {'met' if row['ratio'] <= SL_GOAL else 'NOT met'}"
            rows.append(row)
    return rows
