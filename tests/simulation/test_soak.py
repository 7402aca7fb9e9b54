"""Soak (issue 10): 600 s closed-loop runs on the SCARA and the Panda, outside the default suite.

Run with ``pytest -m slow tests/simulation/test_soak.py`` (``.ci/run`` runs every slow test);
``ARC_PIN_SOAK_S=60`` shortens the horizon. Each run checks: no NaN anywhere, θ̂ inside Ωθ at every
recorded sample, stationary tracking-error statistics (the RMS error of the last third within 1.5x
of the middle third's) and bounded memory (tracemalloc peak within the records, the trajectory
cache bound and 64 MB of slack).
"""

from __future__ import annotations

import os
import tracemalloc

import numpy as np
import pytest

from arc_pin import load_robot
from arc_pin.control import make_controller
from arc_pin.simulation import simulate
from arc_pin.trajectories import Sinusoid, chapter7_trajectory

SOAK_S = float(os.environ.get("ARC_PIN_SOAK_S", "600"))


def _soak(robot, traj, every: int):
    ctrl = make_controller("DCARC", robot, traj, force=True)
    tracemalloc.start()
    res = simulate(robot, ctrl, SOAK_S, record_every=every, progress=False)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    records = sum(a.nbytes for a in (res.t, res.q, res.dq, res.q_meas, res.dq_meas, res.qd, res.dqd, res.u))
    records += res.theta_hat.nbytes + res.u_cmd.nbytes + sum(v.nbytes for v in res.internal.values())
    return ctrl, res, peak, records


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["ucb_nsk_scara", "panda"])
def test_soak(arm):
    robot = load_robot(arm)
    if arm == "panda":
        traj, every = Sinusoid(robot.neutral(), 0.2 * np.ones(robot.nv), 0.25), 5
    else:
        traj, every = chapter7_trajectory(), 1
    ctrl, res, peak, records = _soak(robot, traj, every)
    assert res.t[-1] == pytest.approx(SOAK_S - SOAK_S % (every * 1e-3), abs=every * 1e-3)
    for name in ("q", "dq", "u", "theta_hat"):
        assert np.isfinite(getattr(res, name)).all(), name
    th = res.theta_hat
    assert (th >= ctrl.lower - 1e-12).all() and (th <= ctrl.upper + 1e-12).all()  # θ̂ ∈ Ωθ (7.25)
    e = res.e
    n = len(e)
    rms_mid = np.sqrt(np.mean(e[n // 3 : 2 * n // 3] ** 2))
    rms_end = np.sqrt(np.mean(e[2 * n // 3 :] ** 2))
    assert rms_end <= 1.5 * rms_mid + 1e-9, (rms_mid, rms_end)  # no drift
    assert peak <= 2 * records + ctrl.cache_mb * 1e6 + 64e6, (peak, records)
