"""The compliant-environment plant of §8.3: contact force law (8.95), unilateral contact, friction."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.constrained.compliant import CompliantPlant
from arc_pin.constrained.surface import Plane
from arc_pin.errors import NonFiniteError, ParameterError, ShapeError, TimingError
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate

WALL_X = 0.45
K_E = 2.0e4


@pytest.fixture(scope="module")
def robot():
    return load_robot("ucb_nsk_scara")


def make_plant(robot, **kw):
    wall = Plane((WALL_X, 0.0), (-1.0, 0.0))
    return CompliantPlant(robot, wall, stiffness=kw.pop("stiffness", K_E), **kw)


def tip_q(plant, y, penetration):
    """Joint positions with the tip at (WALL_X + penetration, y)."""
    return plant.static_configuration(np.array([y]), -K_E * penetration, np.array([-0.6, 1.6]))


def test_force_law_linear_in_penetration(robot):
    plant = make_plant(robot)
    for pen in (1e-4, 5e-4, 2e-3):
        q = tip_q(plant, 0.0, pen)
        c = plant.contact(0.0, q, np.zeros(2))
        assert c["in_contact"]
        assert c["r_f"] == pytest.approx(-pen, abs=1e-12)
        assert c["f_n"] == pytest.approx(-K_E * pen, rel=1e-9)
        # force on the environment points into the wall (+x) for a pushing contact
        np.testing.assert_allclose(c["F"], [K_E * pen, 0.0], rtol=1e-9, atol=1e-12)


def test_equilibrium_position_shifts_contact(robot):
    plant = make_plant(robot, r_fe=lambda t: -1e-3)  # wall surface 1 mm further away
    q = tip_q(plant, 0.0, 0.0)  # static_configuration places the tip with f_n = 0 at r_fe(0)
    c = plant.contact(0.0, q, np.zeros(2))
    assert c["r_f"] == pytest.approx(-1e-3, abs=1e-12)
    assert c["f_n"] == 0.0


def test_unilateral_contact_zero_force_outside(robot):
    plant = make_plant(robot, mu=0.3)
    q = plant.kin.configuration(np.array([0.0]), np.array([-0.6, 1.6]))
    # move the tip 2 mm away from the wall along -x by a Newton correction
    for _ in range(20):
        pin.framesForwardKinematics(plant.model, plant.data, q)
        x = plant.data.oMf[plant.kin.fid].translation[:2]
        err = x - np.array([WALL_X - 2e-3, 0.0])
        J = pin.computeFrameJacobian(plant.model, plant.data, q, plant.kin.fid, pin.LOCAL_WORLD_ALIGNED)[:2]
        q = q - np.linalg.solve(J, err)
    c = plant.contact(0.0, q, np.array([0.3, -0.2]))
    assert not c["in_contact"]
    assert c["f_n"] == 0.0
    np.testing.assert_array_equal(c["F"], 0.0)
    # free motion: aba with the applied torque only
    u = np.array([1.0, -0.5])
    ddq = plant.acceleration(0.0, q, np.zeros(2), u)
    np.testing.assert_allclose(ddq, pin.aba(plant.model, plant.data, q, np.zeros(2), u), rtol=1e-12)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_friction_opposes_sliding(robot, direction):
    plant = make_plant(robot, mu=0.2, friction_smoothing=1e-4)
    q = tip_q(plant, 0.0, 1e-3)
    J = pin.computeFrameJacobian(plant.model, plant.data, q, plant.kin.fid, pin.LOCAL_WORLD_ALIGNED)[:2]
    dq = np.linalg.solve(J, np.array([0.0, 0.05 * direction]))  # tip slides along +-y at 5 cm/s
    c = plant.contact(0.0, q, dq)
    fric_on_robot = c["friction"]
    assert fric_on_robot @ c["v_t"] < 0.0
    assert np.linalg.norm(fric_on_robot) == pytest.approx(0.2 * abs(c["f_n"]), rel=1e-6)
    # power of the contact force on the robot along the sliding is dissipative
    assert -(c["F"] @ (J @ dq)) < 0.0


def test_contact_force_mapped_by_jacobian(robot):
    plant = make_plant(robot, mu=0.1)
    q = tip_q(plant, 0.02, 1e-3)
    dq = np.array([0.1, -0.2])
    u = np.array([2.0, 1.0])
    c = plant.contact(0.0, q, dq)
    ddq = plant.acceleration(0.0, q, dq, u)
    M = pin.crba(plant.model, plant.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(plant.model, plant.data, q, dq)
    np.testing.assert_allclose(M @ ddq + h + c["J"].T @ c["F"], u, atol=1e-9)


def test_noise_is_seeded(robot):
    a = make_plant(robot, force_noise_std=0.5, seed=3)
    b = make_plant(robot, force_noise_std=0.5, seed=3)
    q = tip_q(a, 0.0, 1e-3)
    fa = [a.measure_force(0.0, q, np.zeros(2)) for _ in range(5)]
    fb = [b.measure_force(0.0, q, np.zeros(2)) for _ in range(5)]
    assert fa == fb
    assert np.std(np.array(fa) + 20.0) > 0


def test_bad_inputs(robot):
    with pytest.raises(ParameterError):
        make_plant(robot, stiffness=-1.0)
    with pytest.raises(ParameterError):
        make_plant(robot, mu=float("nan"))
    plant = make_plant(robot)
    q = tip_q(plant, 0.0, 1e-3)
    with pytest.raises(NonFiniteError):
        plant.advance(0.0, q, np.array([np.nan, 0.0]), np.zeros(2), 1e-4)
    with pytest.raises(ShapeError):
        plant.advance(0.0, q, np.zeros(3), np.zeros(2), 1e-4)


class _Hold:
    """A stand-in controller holding a constant torque (interface of StiffnessARC)."""

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)
        self.theta_hat = np.zeros(0)

        class T:
            @staticmethod
            def motion(t):
                return np.zeros(1), np.zeros(1), np.zeros(1)

            @staticmethod
            def force(t):
                return np.array([-10.0])

        self.trajectory = T()

    control_dt = 1e-3

    def reset(self, t0, y):
        pass

    def step(self, t, y):
        return self.u

    def signals(self):
        return {}


def test_contact_loss_is_reported_not_an_error(robot):
    plant = make_plant(robot)
    q0 = tip_q(plant, 0.0, 1e-3)
    # pulling away from the wall: the joint torque of a -x tip force of 30 N
    J = pin.computeFrameJacobian(plant.model, plant.data, q0, plant.kin.fid, pin.LOCAL_WORLD_ALIGNED)[:2]
    res = simulate(plant, _Hold(J.T @ np.array([-30.0, 0.0])), 0.1, q0=q0, control_dt=1e-3, physics_dt=5e-4)
    assert res.meta["contact_lost_samples"] > 0
    assert res.internal["in_contact"][0, 0] == 1.0
    assert res.internal["in_contact"][-1, 0] == 0.0
    lost = res.internal["in_contact"][:, 0] == 0.0
    np.testing.assert_array_equal(res.internal["f_n_true"][lost, 0], 0.0)
    with pytest.raises(TimingError):
        simulate(plant, _Hold([0.0, 0.0]), 0.01, q0=q0, control_dt=1e-3, physics_dt=3e-4)
