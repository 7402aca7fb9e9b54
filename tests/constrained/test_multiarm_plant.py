"""§8.2: the plant of the arms and the object held by rigid grasps (KKT with Baumgarte)."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.multiarm_plant import MultiArmPlant
from arc_pin.errors import ParameterError, ShapeError
from arc_pin.experiments import sec_8_2
from arc_pin.protocols import Plant

from ._two_arms import M0, consistent_state, two_arm_system


@pytest.fixture(scope="module")
def system():
    return two_arm_system()


def test_plant_satisfies_transformed_model(system):
    """KKT plant (separate object) vs the joint-space model (8.76): M q'' + C q' + G + D^T f_int = u."""
    q, dq, s = consistent_state(system)
    np.testing.assert_allclose(s.D @ dq, 0.0, atol=1e-14)
    plant = MultiArmPlant(system)
    u = np.array([1.0, -0.5, 2.0, 0.3])
    ev = plant.evaluate(q, dq, system.A_pinv @ s.x_e, s.J @ dq, u)
    M, C, G = system.dynamics(s)
    f_int = system.W.T @ ev["f_e"]
    np.testing.assert_allclose(M @ ev["ddq"] + C @ dq + G + s.D.T @ f_int, u, atol=1e-10)
    # the object obeys Newton: m0 x'' = f_e1 + f_e2 (no gravity in the horizontal plane)
    np.testing.assert_allclose(M0 * ev["ddx"], system.A.T @ ev["f_e"], atol=1e-10)
    # and f_e = A^{+T} F + W f_int (8.71)
    F = system.A.T @ ev["f_e"]
    np.testing.assert_allclose(system.A_pinv.T @ F + system.W @ f_int, ev["f_e"], atol=1e-10)


def test_protocol_reset_and_measurement(system):
    """The object starts at the grasp point, moving with the arms; the sensor gives f_int = W^T f_e."""
    q, dq, s = consistent_state(system)
    plant = MultiArmPlant(system)
    assert isinstance(plant, Plant) and plant.nu == system.ns
    plant.reset(0.0, (q, dq))
    x, dx = plant.state[system.ns : system.ns + 2], plant.state[-2:]
    np.testing.assert_allclose(x, system.A_pinv @ s.x_e, atol=1e-15)
    np.testing.assert_allclose(dx, s.J @ dq, atol=1e-15)
    y = plant.measure()
    ev = plant.evaluate(q, dq, x, dx, np.zeros(system.ns))  # zero torque held before t = 0
    np.testing.assert_allclose(y.force, system.W.T @ ev["f_e"], atol=1e-12)
    np.testing.assert_array_equal(y.q, q)
    rec = plant.record(0.0, y, sec_8_2.trajectory())
    assert rec["grasp_gap"][0] < 1e-12
    np.testing.assert_array_equal(rec["f_int"], y.force)


class _Traj:
    @staticmethod
    def motion(t):
        return np.array([0.41, 0.29]), np.zeros(2), np.zeros(2)

    @staticmethod
    def force(t):
        return np.zeros(2)


def test_grasps_hold_under_a_held_torque(system):
    """Open loop, a constant torque for 50 ms: the grasp points stay on the object (Baumgarte)."""
    q, dq, _ = consistent_state(system)
    plant = MultiArmPlant(system)
    plant.reset(0.0, (q, dq))
    u = np.array([0.5, -0.2, -0.4, 0.1])
    for k in range(100):
        plant.step(k * 5e-4, u, 5e-4)
    y = plant.measure()
    assert plant.record(0.05, y, _Traj())["grasp_gap"][0] < 1e-8
    assert np.abs(plant.state[: system.ns] - q).max() > 1e-4  # it did move


def test_force_noise_is_seeded_and_bad_settings_are_named(system):
    q, dq, _ = consistent_state(system)
    a, b = (
        MultiArmPlant(system, force_noise_std=0.5, seed=3),
        MultiArmPlant(system, force_noise_std=0.5, seed=3),
    )
    for p in (a, b):
        p.reset(0.0, (q, dq))
    fa, fb = a.measure().force, b.measure().force
    np.testing.assert_array_equal(fa, fb)
    exact = MultiArmPlant(system)
    exact.reset(0.0, (q, dq))
    assert np.abs(fa - exact.measure().force).max() > 1e-3
    with pytest.raises(ParameterError):
        MultiArmPlant(system, baumgarte=0.0)
    with pytest.raises(ParameterError):
        MultiArmPlant(system, force_noise_std=-1.0)
    with pytest.raises(ShapeError):
        exact.reset(0.0, np.zeros(3))


def test_grasps_stay_closed_and_errors_decrease():
    res = sec_8_2.run("ARC", 0.5)
    assert res.internal["grasp_gap"].max() < 1e-6
    e_p = np.linalg.norm(res.internal["e_p"], axis=1)
    e_f = np.linalg.norm(res.internal["e_f"], axis=1)
    assert e_p[-50:].max() < 0.05 * e_p[0]
    assert e_f[-50:].max() < 0.1 * e_f[0]
    assert np.all(np.isfinite(res.u))
