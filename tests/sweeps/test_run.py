import numpy as np
import pytest

from arc_pin.errors import SweepSpecError
from arc_pin.experiments import table_7_1 as T
from arc_pin.sweeps.run import INDEX_KEYS, disturbance, run
from arc_pin.sweeps.spec import RunSpec

from .conftest import timeless

T_SHORT = 0.2


def test_unperturbed_run_is_the_table_7_1_run():
    # the sweep's run of the table-7.1 set-up and table_7_1.run_all's simulation are the same run
    summary, arrays = run(RunSpec(controller="DCARC", t_final=T_SHORT, keep_every=1))
    ref = T.run_all(["DCARC"], T_SHORT, workers=1, progress=False)["DCARC"]
    ix = T.indexes(ref, T_SHORT)
    assert summary["status"] == "ok"
    for k in INDEX_KEYS:
        assert summary[k] == ix[k], k
    assert summary["payload_final"] == ref.theta_hat[-1, 0]
    assert np.array_equal(arrays["e"], ref.q - ref.qd) and np.array_equal(arrays["u"], ref.u)
    # the table's friction-scale option is the sweep's friction_scale
    scaled = run(RunSpec(controller="DCARC", t_final=T_SHORT, friction_scale=1.4, keep_every=1))[0]
    ref2 = T.run_all(["DCARC"], T_SHORT, workers=1, progress=False, plant_options={"friction_scale": 1.4})
    assert scaled["eM"] == T.indexes(ref2["DCARC"], T_SHORT)["eM"] != summary["eM"]


def test_perturbations_change_the_run_and_are_deterministic():
    base = RunSpec(controller="NPID(I)", t_final=T_SHORT)
    noisy = RunSpec(controller="NPID(I)", t_final=T_SHORT, position_noise_std=1e-4, disturbance=5.0, seed=2)
    s0, a0 = run(base)
    s1, a1 = run(noisy)
    s2, a2 = run(noisy)
    assert s1["eM"] != s0["eM"]
    assert timeless(s1) == timeless(s2)
    assert all(np.array_equal(a1[k], a2[k]) for k in a1)
    assert a0["t"].shape == (int(round(T_SHORT / 1e-3)) // 10 + 1,)  # every 10th sample by default
    assert s0["K_final"] is None and s0["payload_final"] is None  # NPID: fixed gains, no estimate


def test_disturbance():
    d = disturbance(3.0, 2.0, 2, seed=5)
    ts = np.linspace(0, 1, 2001)
    v = np.array([d(t, None, None) for t in ts])
    assert v.shape == (2001, 2) and np.allclose(np.abs(v).max(axis=0), 3.0, rtol=1e-4)
    assert np.allclose(v[0], disturbance(3.0, 2.0, 2, seed=5)(0.0, None, None))
    assert not np.allclose(v[0], disturbance(3.0, 2.0, 2, seed=6)(0.0, None, None))
    assert disturbance(0.0, 1.0, 2, 0) is None


def test_a_refused_controller_is_a_stored_error_not_a_crash():
    summary, arrays = run(RunSpec(controller="DCARC", t_final=T_SHORT, gains={"K_sigma": -1.0}))
    assert summary["status"] == "error" and "GainError" in summary["message"] and arrays == {}
    assert "eM" not in summary
    with pytest.raises(SweepSpecError, match="ucb_nsk_scara"):
        run(RunSpec(robot="ur5", t_final=T_SHORT))


def test_arm_setup_is_the_run_of_arc_pin_run():
    from arc_pin.experiments import run_arm

    summary, _ = run(RunSpec(setup="arm", robot="ur5", controller="DCARC", t_final=0.05))
    data = run_arm.run(robot="ur5", controller="DCARC", t_final=0.05, progress=False).data
    assert summary["status"] == "ok"
    for k in ("eM", "eF", "Lef", "L2e", "cu", "payload_final"):
        assert summary[k] == data[k], k
    unloaded = run(RunSpec(setup="arm", robot="ur5", controller="DCARC", t_final=0.05, payload_kg=0.0))[0]
    assert unloaded["eM"] != summary["eM"]
