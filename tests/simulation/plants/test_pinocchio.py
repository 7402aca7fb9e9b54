"""The true plant: energy, aba∘rnea identity with armature, friction, saturation, integrators."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.errors import NonFiniteError, ShapeError, SimulationError
from arc_pin.simulation import PinocchioPlant as Plant
from arc_pin.simulation.integrators import rk4, rk4_second_order


def _energy_drift(model, integrator, q0, dt=1e-3, T=2.0):
    plant = Plant(model, friction=False, saturate=False, integrator=integrator)
    q, v = q0.copy(), np.zeros(model.nv)
    e0 = plant.energy(q, v)
    tau = np.zeros(model.nv)
    drift = 0.0
    for k in range(int(round(T / dt))):
        q, v = plant.advance(k * dt, q, v, tau, dt)
        drift = max(drift, abs(plant.energy(q, v) - e0))
    return drift, e0


def test_energy_of_unactuated_frictionless_arm(two_link):
    # a double pendulum (joints about y, gravity acts) with rotor inertia, friction present but disabled
    model = two_link(armature=(0.267, 0.0077), damping=(1.0, 1.0), friction=(3.0, 1.0), vertical_axes=False)
    q0 = np.array([1.2, -0.8])
    d_rk4, e0 = _energy_drift(model, "rk4", q0)
    d_si, _ = _energy_drift(model, "semi_implicit", q0)
    d_eu, _ = _energy_drift(model, "euler", q0)
    assert d_rk4 < d_si < d_eu
    scale = abs(e0) + 1.0
    assert d_rk4 / scale < 1e-6


def test_energy_drift_ordering_on_ur5():
    example_robot_data = pytest.importorskip("example_robot_data")
    model = example_robot_data.load("ur5").model
    model.armature[:] = 0.05
    q0 = np.array([0.3, -1.0, 0.8, -0.5, 0.7, 0.1])
    drifts = [_energy_drift(model, name, q0, T=0.5)[0] for name in ("rk4", "semi_implicit", "euler")]
    assert drifts[0] < drifts[1] < drifts[2]


def test_aba_of_rnea_is_identity_through_the_plant(two_link):
    rng = np.random.default_rng(7)
    model = two_link(armature=(0.267, 0.0077), damping=(1.2, 0.3), friction=(3.0, 1.0), vertical_axes=False)
    for coulomb_smoothing in (None, 0.05):
        plant = Plant(model, coulomb_smoothing=coulomb_smoothing)
        for _ in range(10):
            q, v, a = rng.normal(size=(3, 2))
            tau = plant.inverse_dynamics(q, v, a)
            np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), a, atol=1e-10)
    # independent construction of the torque: rigid-body rnea without armature + J_a a + friction
    rigid = model.copy()
    rigid.armature[:] = 0.0
    data = rigid.createData()
    plant = Plant(model)
    q, v, a = rng.normal(size=(3, 2))
    tau = pin.rnea(rigid, data, q, v, a) + model.armature * a
    tau += model.damping * v + model.friction * np.sign(v)
    np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), a, atol=1e-10)


def test_aba_rnea_identity_on_robots():
    import arc_pin

    rng = np.random.default_rng(11)
    for name in ("ucb_nsk_scara", "ur5", "panda"):
        robot = arc_pin.load_robot(name)
        model = robot.model.copy()
        model.armature[:] = rng.uniform(0.0, 0.3, model.nv)
        plant = Plant(model)
        q = pin.randomConfiguration(model)
        v, a = rng.normal(size=(2, model.nv))
        tau = plant.inverse_dynamics(q, v, a)
        np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), a, atol=1e-8)


def test_friction_sign_and_smoothing(two_link):
    model = two_link(damping=(2.0, 0.5), friction=(3.0, 1.0))
    exact = Plant(model)
    np.testing.assert_allclose(
        exact.friction_torque(np.array([0.1, -0.2])), [2.0 * 0.1 + 3.0, -0.5 * 0.2 - 1.0]
    )
    np.testing.assert_array_equal(exact.friction_torque(np.zeros(2)), [0.0, 0.0])  # sgn(0) = 0
    vs = 0.01
    smooth = Plant(model, coulomb_smoothing=vs)
    v = np.array([vs, -2.65 * vs])
    np.testing.assert_allclose(
        smooth.friction_torque(v), [2.0 * vs + 3.0 * np.tanh(1.0), -0.5 * 2.65 * vs - 1.0 * np.tanh(2.65)]
    )
    assert abs(np.tanh(2.65) - 1.0) < 0.01  # the documented "within 1 % beyond 2.65 v_s"
    off = Plant(model, friction=False)
    np.testing.assert_array_equal(off.friction_torque(np.array([1.0, -1.0])), [0.0, 0.0])
    # friction opposes motion: a free horizontal arm coasting with friction slows down
    q, vel = np.zeros(2), np.array([1.0, 0.0])
    for k in range(100):
        q, vel = exact.advance(k * 1e-3, q, vel, np.zeros(2), 1e-3)
    assert 0.0 < exact.energy(q, vel) < exact.energy(np.zeros(2), np.array([1.0, 0.0]))
    with pytest.raises(SimulationError):
        Plant(model, coulomb_smoothing=0.0)


def test_saturation(two_link):
    model = two_link(effort=(245.0, 39.2))
    plant = Plant(model)
    np.testing.assert_array_equal(plant.saturate(np.array([300.0, -50.0])), [245.0, -39.2])
    np.testing.assert_array_equal(plant.saturate(np.array([100.0, -10.0])), [100.0, -10.0])
    assert plant.saturate(np.array([1e9, 1e9])) is not None
    u = np.array([100.0, -10.0])
    assert plant.saturate(u) is not u  # a new array: the loop records it beside u_cmd
    np.testing.assert_array_equal(plant.saturate([300, -50]), [245.0, -39.2])  # a list of ints
    np.testing.assert_array_equal(Plant(model, saturate=False).saturate(np.array([300.0, 0.0])), [300.0, 0.0])
    # a zero/absent effort limit means "no limit" for that joint
    model.effortLimit[:] = [0.0, 39.2]
    np.testing.assert_array_equal(Plant(model).saturate(np.array([1e4, 1e4])), [1e4, 39.2])


def test_integrator_orders(two_link):
    model = two_link(vertical_axes=False)
    q0, v0, tau = np.array([1.0, 0.5]), np.zeros(2), np.zeros(2)

    def run(integrator, dt, T=0.4):
        p = Plant(model, integrator=integrator)
        q, v = q0.copy(), v0.copy()
        for k in range(int(round(T / dt))):
            q, v = p.advance(k * dt, q, v, tau, dt)
        return q

    ref = run("rk4", 1e-4)
    for name, order in (("rk4", 4), ("semi_implicit", 1), ("euler", 1)):
        e1 = np.abs(run(name, 4e-3) - ref).max()
        e2 = np.abs(run(name, 2e-3) - ref).max()
        assert 2**order * 0.7 < e1 / e2 < 2**order * 1.4, (name, e1 / e2)


def test_vector_space_fast_path_equals_pin_integrate(two_link):
    """The plant's RK4 (q + dq on a vector space) equals RK4 with ``pin.integrate`` as the ⊕."""
    model = two_link(armature=(0.1, 0.01), vertical_axes=False)
    fast = Plant(model)
    assert fast.vector_space

    def add(x, dx):
        return np.concatenate((pin.integrate(model, x[:2], dx[:2]), x[2:] + dx[2:]))

    q, v, tau = np.array([0.3, -0.2]), np.array([0.5, 1.0]), np.array([1.0, -0.5])
    x = np.concatenate((q, v))
    for k in range(50):
        qa, va = fast.advance(k * 1e-3, q, v, tau, 1e-3)
        x = rk4(
            lambda t, y: np.concatenate((y[2:], fast.acceleration(t, y[:2], y[2:], tau))),
            k * 1e-3,
            x,
            1e-3,
            add,
        )
        np.testing.assert_allclose(qa, x[:2], atol=1e-15)
        np.testing.assert_allclose(va, x[2:], atol=1e-15)
        q, v = qa, va


def test_disturbance_checks(two_link):
    model = two_link()
    plant = Plant(model, disturbance=lambda t, q, dq: np.array([t, 0.0]))
    a0 = Plant(model).acceleration(0.0, np.zeros(2), np.zeros(2), np.array([2.0, 0.0]))
    np.testing.assert_allclose(plant.acceleration(2.0, np.zeros(2), np.zeros(2), np.zeros(2)), a0)
    with pytest.raises(ShapeError, match=r"\(2,\)"):
        Plant(model, disturbance=lambda t, q, dq: np.zeros(3)).acceleration(
            0.0, np.zeros(2), np.zeros(2), np.zeros(2)
        )
    with pytest.raises(NonFiniteError):
        Plant(model, disturbance=lambda t, q, dq: np.array([np.inf, 0.0])).acceleration(
            0.0, np.zeros(2), np.zeros(2), np.zeros(2)
        )
    with pytest.raises(SimulationError):
        Plant("not a model")
    with pytest.raises(SimulationError):
        Plant(model, integrator="verlet")
    bad = model.copy()
    bad.damping[:] = [-1.0, 0.0]
    with pytest.raises(SimulationError, match="damping"):
        Plant(bad)


@pytest.mark.parametrize("friction", [(3.0, 1.0), (0.0, 0.0)])
@pytest.mark.parametrize("free", [False, True])
def test_fused_rk4_friction_equals_acceleration_bit_for_bit(two_link, friction, free):
    """advance's fused RK4 (each stage's friction in its compiled call) is rk4_second_order on acceleration.

    Coulomb + viscous (``_stage_friction``) and viscous only (``_stage_viscous``), on a vector space
    and through ``pin.integrate`` (a free-flyer humanoid).
    """
    if free:
        model = pin.buildSampleModelHumanoidRandom()
        model.damping[:] = 0.7
        model.friction[:] = friction[0]
        q = pin.randomConfiguration(model)
    else:
        model = two_link(armature=(0.1, 0.01), damping=(1.0, 0.3), friction=friction, vertical_axes=False)
        q = np.array([0.3, -0.2])
    plant = Plant(model, saturate=False)
    assert plant._has_viscous and plant._has_coulomb == (friction[0] > 0) and plant._fused_rk4
    stepped = Plant(model, saturate=False)  # step(): in place on a vector space
    rng = np.random.default_rng(3)
    v, tau = rng.normal(size=model.nv) * 0.01, rng.normal(size=model.nv)
    stepped.reset(0.0, (q, v))
    add = None if plant.vector_space else (lambda a, b: pin.integrate(model, a, b))
    for k in range(30):
        q_in, v_in = q.copy(), v.copy()
        qa, va = plant.advance(k * 1e-3, q, v, tau, 1e-3)
        np.testing.assert_array_equal(q, q_in)  # advance is pure
        np.testing.assert_array_equal(v, v_in)
        qb, vb = rk4_second_order(
            lambda t, qq, vv: plant.acceleration(t, qq, vv, tau), k * 1e-3, q, v, 1e-3, add
        )
        np.testing.assert_array_equal(qa, qb)
        np.testing.assert_array_equal(va, vb)
        stepped.step(k * 1e-3, tau, 1e-3)
        y = stepped.measure()
        np.testing.assert_array_equal(y.q, qa)
        np.testing.assert_array_equal(y.dq, va)
        q, v = qa, va


def test_rk4_runs_through_an_overridden_acceleration(two_link):
    """A subclass's acceleration() is what advance integrates (the fused path is the base class's own)."""
    model = two_link(damping=(1.0, 0.3), friction=(3.0, 1.0), vertical_axes=False)

    class Pushed(Plant):
        def acceleration(self, t, q, dq, tau):
            return super().acceleration(t, q, dq, tau + 1.0)

    q, v, tau = np.array([0.3, -0.2]), np.array([0.5, -1.0]), np.array([1.0, -0.5])
    pushed = Pushed(model, saturate=False)
    qa, va = pushed.advance(0.0, q, v, tau, 1e-3)
    qb, vb = rk4_second_order(lambda t, qq, vv: pushed.acceleration(t, qq, vv, tau), 0.0, q, v, 1e-3)
    np.testing.assert_array_equal(qa, qb)
    np.testing.assert_array_equal(va, vb)
    assert not np.array_equal(va, Plant(model, saturate=False).advance(0.0, q, v, tau, 1e-3)[1])


def test_friction_changed_in_place_is_what_every_path_integrates(two_link):
    """viscous/coulomb are the work matrix's rows: a change in place reaches the fused step too."""
    model = two_link(damping=(1.0, 0.3), friction=(3.0, 1.0), vertical_axes=False)
    plant = Plant(model, saturate=False)
    plant.viscous[:] = [4.0, 2.0]
    plant.coulomb[:] = [0.5, 0.25]
    q, v, tau = np.array([0.3, -0.2]), np.array([0.5, -1.0]), np.array([1.0, -0.5])
    qa, va = plant.advance(0.0, q, v, tau, 1e-3)
    qb, vb = rk4_second_order(lambda t, qq, vv: plant.acceleration(t, qq, vv, tau), 0.0, q, v, 1e-3)
    np.testing.assert_array_equal(qa, qb)
    np.testing.assert_array_equal(va, vb)
    assert not np.array_equal(va, Plant(model, saturate=False).advance(0.0, q, v, tau, 1e-3)[1])
