"""table-7.1: the section 7.4.2 configuration, and the quick reproduction's structure (not its numbers)."""

import json

import numpy as np
import pytest

from arc_pin.control.presets import PRESET_NAMES
from arc_pin.control.robust import ModifiedBoundaryLayer, NoRobust
from arc_pin.experiments import get
from arc_pin.experiments import table_7_1 as T
from arc_pin.io import write_json


def test_registered():
    assert get("table-7.1") is T and T.NAME == "table-7.1" and T.DESCRIPTION


def test_desired_trajectory_starts_at_rest():
    qd, dqd, ddqd = T.desired_trajectory()(0.0)
    np.testing.assert_allclose(qd, 0.0, atol=3e-4)
    np.testing.assert_allclose(dqd, 0.0, atol=2e-3)
    np.testing.assert_allclose(ddqd, 0.0, atol=1e-2)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_controllers_configured_as_section_7_4_2(name):
    c = T.controller(name)
    assert c.name == name and c.control_dt == 1e-3
    np.testing.assert_array_equal(c.torque_limit, [245.0, 39.2])
    if c.compensation != "none":
        np.testing.assert_array_equal(c.theta_hat, [9.0])
        np.testing.assert_array_equal(c.lower, [-1e-5])
        np.testing.assert_array_equal(c.upper, [10.0 + 1e-5])
    integ = name in ("ASMC", "DCARC", "DCRC(I)", "NPID(I)", "PIDAC", "ARCAG")
    assert c.compensator.nc == (2 if integ else 0)
    if integ:  # Remark 21, kp = 40, ki = 400 (corner 20 rad/s)
        np.testing.assert_array_equal(c.compensator.Dz, 40.0 * np.eye(2))
        np.testing.assert_array_equal(c.compensator.Cz @ c.compensator.Bz, 400.0 * np.eye(2))
    else:
        np.testing.assert_array_equal(c.compensator.Dz, 20.0 * np.eye(2))
    if name in ("ASMC", "DCARC", "DCRC(I)", "DCRC(NI)", "ARCAG"):
        assert isinstance(c.robust, ModifiedBoundaryLayer)
        np.testing.assert_array_equal(c.robust.Ks, np.diag([60.0, 4.0]))
        assert (c.robust.eps1, c.robust.eps2) == (1.0, 0.5)
        assert c.robust.delta == (300.0 if name == "ASMC" else 200.0)
        assert c.h_f == 9.0
    else:
        assert isinstance(c.robust, NoRobust)
    fixed = {
        "ASMC": [40, 5],
        "SLAC": [180, 15],
        "DCARC": [100, 8],
        "DCAL": [170, 14],
        "DCRC(I)": [100, 8],
        "DCRC(NI)": [100, 8],
        "NPID(I)": [160, 12],
        "NPID(NI)": [160, 12],
    }
    if name in fixed:
        np.testing.assert_array_equal(c.K_sigma, np.diag(fixed[name]))
    if name in ("DCARC", "DCRC(I)", "NPID(I)", "PIDAC", "ARCAG"):
        np.testing.assert_array_equal(c.K_x, [[120, 0, 1250, 0], [0, 12, 0, 125]])
    if name in ("DCAL", "DCRC(NI)", "NPID(NI)"):
        np.testing.assert_array_equal(c.K_x, np.diag([2500.0, 250.0]))
    if c.adaptation != "off":
        np.testing.assert_array_equal(c.Gamma, [10.0])
    if name == "PIDAC":
        ga = c.gain_adaptation
        np.testing.assert_array_equal(ga.K0, [10, 1])
        np.testing.assert_array_equal(ga.leak_K, [0.0002, 0.02])
        assert (ga.gamma5_0, ga.rate_gamma5, ga.leak_gamma5) == (1000.0, 1e4, 2e-5) and ga.adapt_fc
    if name == "ARCAG":
        ga = c.gain_adaptation
        np.testing.assert_array_equal(ga.K0, [20, 3])
        assert (ga.gamma5_0, ga.leak_gamma5) == (500.0, 1e-4) and not ga.adapt_fc


def test_nominal_model_has_no_payload_and_no_friction():
    space = T.parameter_space()
    rob = T.nominal_robot()
    q, v, a = np.array([0.3, 1.1]), np.array([0.7, -0.4]), np.array([0.2, 0.5])
    f0, Y = space.regressor(rob.model, rob.model.createData(), q, v, v, a)
    import pinocchio as pin

    plant = T.plant_robot(1.0)
    data = plant.model.createData()
    tau_true = pin.rnea(plant.model, data, q, v, a)  # rigid body + payload, no friction
    np.testing.assert_allclose(f0 + Y[:, 0] * 1.0, tau_true, atol=1e-9)
    assert np.all(plant.viscous > 0) and np.all(plant.coulomb > 0)  # the plant does have friction
    # ||f|| <= h_f = 9 N.m at the trajectory's peak speeds
    t = np.linspace(0, 10, 2001)
    dq = np.array([T.desired_trajectory()(x)[1] for x in t])
    f = plant.coulomb * np.sign(dq) + plant.viscous * dq
    assert np.linalg.norm(f, axis=1).max() <= 9.0


def test_quick_reproduction(tmp_path):
    rep = T.reproduce(tmp_path, quick=True, progress=False)
    assert rep.name == "table-7.1"
    for n in PRESET_NAMES:
        e = rep.data[n]
        assert set(e) >= {"eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu"}
        assert all(np.isfinite(e[k]) for k in ("eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu"))
        assert ("payload_final" in e) == (n in T.ADAPTIVE)
        if n in T.ADAPTIVE:
            assert -1e-5 <= e["payload_final"] <= 10.0 + 1e-5 or n in ("SLAC", "DCAL")
        assert rep.results[n].t[-1] == pytest.approx(T.T_QUICK)
        assert n in rep.text
    checks = rep.data["_conclusions"]
    assert len(checks) >= 10 and all({"claim", "pass", "detail"} <= set(c) for c in checks)
    assert "PASS" in rep.text or "FAIL" in rep.text
    assert len(rep.figures) == 9 and all(p.exists() and p.stat().st_size > 1000 for p in rep.figures)
    out = tmp_path / "t.json"
    write_json(out, rep.data)
    assert set(json.loads(out.read_text())) >= set(PRESET_NAMES)
