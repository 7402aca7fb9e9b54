"""Constrained plant: contact kept, friction opposes sliding, energy balance."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.model import robot_with_parameters
from arc_pin.constrained.plant import ConstrainedPlant, static_preload
from arc_pin.constrained.surface import Circle
from arc_pin.errors import NonFiniteError, TimingError
from arc_pin.parameters import make_parameter_space
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate


@pytest.fixture(scope="module")
def robot():
    r = load_robot("ucb_nsk_scara")
    space = make_parameter_space(r, "scara_p", include_friction=False)
    return robot_with_parameters(r, space, [3.694, 0.353, 0.363])


def _start(plant, r_p=-0.1, speed=0.1):
    q = plant.kin.configuration([r_p], np.array([-0.3, 1.8]))
    s = plant.kin.evaluate(q, np.zeros(2))
    dq = s.Jq_inv @ np.array([0.0, speed])  # sliding along the surface, no normal velocity
    return q, dq


def _roll(plant, q, dq, u_of, t_final=0.3, dt=5e-4):
    out = []
    t = 0.0
    for _ in range(int(round(t_final / dt))):
        u = u_of(q, dq)
        ev = plant.evaluate(t, q, dq, u)
        out.append((t, q.copy(), dq.copy(), u, ev))
        q, dq = plant.advance(t, q, dq, u, dt)
        t += dt
    return out, q, dq


def test_contact_is_kept_and_friction_opposes_motion(robot):
    plant = ConstrainedPlant(robot, Circle([0.5, 0.0], 0.2), mu=0.2)
    q, dq = _start(plant)

    def push(q, dq):  # press with about 15 N along the inward normal, no tangential drive
        return static_preload(plant, q, -15.0)

    log, _, _ = _roll(plant, q, dq, push)
    for _, _, _, _, ev in log:
        s = ev["state"]
        assert abs(ev["phi"]) < 1e-9
        assert ev["lam"] < 0  # pushing: lambda = f_n < 0 (8.57)
        if np.linalg.norm(s.v_t) > 1e-2:
            # the force on the robot (-F_t) opposes the sliding velocity, magnitude mu |lambda|
            f_robot = -ev["F_t"]
            assert f_robot @ s.v_t < 0
            assert np.linalg.norm(f_robot) == pytest.approx(0.2 * abs(ev["lam"]), rel=1e-3)
            assert abs(f_robot @ s.D) < 1e-12  # tangential


def test_energy_balance(robot):
    surf = Circle([0.5, 0.0], 0.2)
    # frictionless and unforced: the ideal constraint does no work, energy is conserved
    plant0 = ConstrainedPlant(robot, surf, mu=0.0)
    q, dq = _start(plant0)
    log, q1, dq1 = _roll(plant0, q, dq, lambda q, dq: np.zeros(2), t_final=0.5)
    e0, e1 = plant0.energy(q, dq), plant0.energy(q1, dq1)
    assert abs(e1 - e0) < 1e-7 * e0
    # with friction and a constant push: E(T) - E(0) = work of u + work of friction (trapezoid)
    plant = ConstrainedPlant(robot, surf, mu=0.2)
    u0 = static_preload(plant, q, -15.0)
    dt = 2.5e-4
    log, q1, dq1 = _roll(plant, q, dq, lambda q, dq: u0, t_final=0.3, dt=dt)
    p = np.array(
        [float(u @ v) - float(ev["state"].J.T @ (ev["F_n"] + ev["F_t"]) @ v) for _, _, v, u, ev in log]
    )
    p_end = float(u0 @ dq1) - float(
        plant.evaluate(0.0, q1, dq1, u0)["state"].J.T
        @ sum(plant.evaluate(0.0, q1, dq1, u0)[k] for k in ("F_n", "F_t"))
        @ dq1
    )
    work = dt * (p.sum() - 0.5 * p[0] + 0.5 * p_end)
    dE = plant.energy(q1, dq1) - plant.energy(q, dq)
    assert dE < 0  # friction dissipates
    assert dE == pytest.approx(work, rel=1e-3, abs=1e-6)


class _Hold:
    """A minimal controller: holds a preload torque (no adaptation)."""

    def __init__(self, plant, lam_d):
        from arc_pin.constrained.controller import MotionForceTrajectory

        self.plant, self.lam_d = plant, lam_d
        self.theta_hat = np.zeros(0)
        self.trajectory = MotionForceTrajectory(
            lambda t: (np.array([-0.1]), np.zeros(1), np.zeros(1)), lambda t: np.array([lam_d])
        )

    control_dt = 5e-3

    def reset(self, t0, y):
        pass

    def step(self, t, y):
        return static_preload(self.plant, y.q, self.lam_d)

    def signals(self):
        return {}


def test_the_loop_measures_lambda_under_the_held_torque(robot):
    plant = ConstrainedPlant(robot, Circle([0.5, 0.0], 0.2), mu=0.2)
    q0 = plant.kin.configuration([-0.1], np.array([-0.3, 1.8]))
    res = simulate(
        plant, _Hold(plant, -12.0), 0.05, x0=(q0, None, static_preload(plant, q0, -12.0)), physics_dt=5e-4
    )
    assert res.t.shape == (11,)
    np.testing.assert_allclose(res.internal["lam"][:, 0], -12.0, atol=1e-6)  # at rest, preload only
    assert np.abs(res.internal["phi"]).max() < 1e-9
    with pytest.raises(TimingError):
        simulate(plant, _Hold(plant, -12.0), 0.05, q0=q0, control_dt=5e-3, physics_dt=3e-3)


def test_bad_input(robot):
    plant = ConstrainedPlant(robot, Circle([0.5, 0.0], 0.2), mu=0.2)
    q, dq = _start(plant)
    with pytest.raises(NonFiniteError):
        plant.evaluate(0.0, q, dq, np.array([np.nan, 0.0]))


def test_plant_matches_task_space_model_89(robot):
    """The joint-space plant solves (8.9): [M12, 1 + B1; M22, B2] [ddr_p; lambda] = u_r - C_r dr - G_r."""
    from arc_pin.constrained.model import ConstrainedModel

    surf = Circle([0.5, 0.0], 0.2)
    plant = ConstrainedPlant(robot, surf, mu=0.2, friction_smoothing=0.0)
    model = ConstrainedModel(robot, surf)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, dq = _start(plant, r_p=rng.uniform(-0.2, 0.0), speed=rng.choice([-1, 1]) * rng.uniform(0.05, 0.2))
        u = rng.normal(scale=3.0, size=2)
        ev = plant.evaluate(0.0, q, dq, u)
        s = ev["state"]
        Mr, Cr, Gr = model.task_dynamics(q, dq, s)
        B = 0.2 * model.friction_column(s)[:, 0]
        A = np.column_stack((Mr[:, 1], np.array([1.0, 0.0]) + B))
        sol = np.linalg.solve(A, s.Jq_inv.T @ u - Cr @ s.dr - Gr)
        ddr = s.Jq @ ev["ddq"] + s.dJq @ dq
        assert abs(ddr[0]) < 1e-9  # r_f stays 0 (Phi = dPhi = 0 here)
        assert ddr[1] == pytest.approx(sol[0], rel=1e-9, abs=1e-9)
        assert ev["lam"] == pytest.approx(sol[1], rel=1e-9, abs=1e-9)
