"""The sampled-data loop: timing rules, ZOH, records, divergence guard."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.errors import DivergenceError, ShapeError, SimulationError, TimingError
from arc_pin.simulation import Plant, Sensor, simulate
from arc_pin.simulation.simulation import substeps
from arc_pin.trajectories import PointToPoint, chapter7_trajectory


def test_physics_dt_must_divide_control_dt():
    assert substeps(1e-3, None) == 1
    assert substeps(1e-3, 1e-3) == 1
    assert substeps(1e-3, 1e-4) == 10  # 1e-3/1e-4 = 9.999999999999998 in floating point
    assert substeps(1e-3, 2.5e-4) == 4
    for bad in (3e-4, 7e-4, 2e-3, 0.0, -1e-4, float("nan")):
        with pytest.raises(TimingError):
            substeps(1e-3, bad)
    with pytest.raises(TimingError, match="must divide"):
        substeps(1e-3, 3e-4)
    with pytest.raises(TimingError):
        substeps(0.0, None)


def test_simulate_rejects_bad_timing(two_link, pd_controller):
    model = two_link()
    ctrl = pd_controller(model, chapter7_trajectory())
    with pytest.raises(TimingError, match="must divide"):
        simulate(model, ctrl, 0.01, physics_dt=3e-4)
    with pytest.raises(TimingError, match="multiple of control_dt"):
        simulate(model, ctrl, 0.0105)
    ctrl.control_dt = 2e-3
    with pytest.raises(TimingError, match="differs"):
        simulate(model, ctrl, 0.01)


def test_records_grid_zoh_and_controller_outputs(two_link, pd_controller):
    model = two_link(damping=(1.0, 0.2), friction=(2.0, 0.5))
    traj = chapter7_trajectory()
    ctrl = pd_controller(model, traj)
    res = simulate(model, ctrl, 0.2, physics_dt=2.5e-4)
    N = 201
    assert res.t.shape == (N,) and res.q.shape == (N, 2) and res.u.shape == (N, 2)
    np.testing.assert_allclose(res.t, np.arange(N) * 1e-3, rtol=0, atol=1e-15)
    # zero initial tracking error by default and qd recorded from the trajectory
    np.testing.assert_array_equal(res.q[0], traj(0.0)[0])
    qd, dqd, _ = traj.sample(res.t)
    np.testing.assert_allclose(res.qd, qd, atol=0)
    np.testing.assert_allclose(res.dqd, dqd, atol=0)
    # ideal sensor: the controller saw the true state
    np.testing.assert_array_equal(res.q_meas, res.q)
    np.testing.assert_array_equal(res.dq_meas, res.dq)
    # theta_hat and internal states are stacked per sample
    np.testing.assert_allclose(res.theta_hat[:, 0], res.t)
    np.testing.assert_allclose(res.internal["calls"][:, 0], np.arange(1, N + 1))
    assert res.internal["last_error"].shape == (N, 2, 1)
    assert res.meta["substeps"] == 4 and res.meta["physics_dt"] == pytest.approx(2.5e-4)

    # replay the ZOH with the recorded torques through the plant: bit-identical states
    plant = Plant(model, integrator="rk4")
    q, v = res.q[0].copy(), res.dq[0].copy()
    for k in range(N - 1):
        for s in range(4):
            q, v = plant.step(k * 1e-3 + s * 2.5e-4, q, v, res.u[k], 2.5e-4)
        np.testing.assert_allclose(q, res.q[k + 1], rtol=0, atol=1e-14)
        np.testing.assert_allclose(v, res.dq[k + 1], rtol=0, atol=1e-12)


def test_tracks_with_pd_feedforward_on_true_model(two_link, pd_controller):
    model = two_link(armature=(0.267, 0.0077))
    traj = chapter7_trajectory()
    res = simulate(model, pd_controller(model, traj), 2.0)
    # exact model feed-forward + PD: only the sampling error remains (small)
    assert np.abs(res.e).max() < 5e-3


def test_saturation_applied_and_commanded_recorded(two_link, pd_controller):
    model = two_link(effort=(1.0, 0.5))
    traj = PointToPoint([0.0, 0.0], [1.0, 1.0], 0.2)
    res = simulate(model, pd_controller(model, traj), 0.1)
    assert np.all(np.abs(res.u) <= np.array([1.0, 0.5]) + 1e-15)
    assert np.abs(res.u_cmd).max() > 1.0
    assert res.meta["n_saturated_samples"] > 0
    free = simulate(model, pd_controller(model, traj), 0.1, saturate=False)
    np.testing.assert_array_equal(free.u, free.u_cmd)


def test_sensor_in_the_loop(two_link, pd_controller):
    model = two_link()
    sensor = Sensor(153_600, cutoff_hz=100.0)
    res = simulate(model, pd_controller(model, chapter7_trajectory()), 0.5, sensor=sensor)
    res2 = simulate(model, pd_controller(model, chapter7_trajectory()), 0.5, sensor=sensor)
    np.testing.assert_array_equal(res.q, res2.q)  # deterministic (sensor re-seeded/reset)
    quantum = 2 * np.pi / 153_600
    counts = res.q_meas / quantum
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.abs(res.q_meas - res.q).max() <= quantum / 2 + 1e-12
    assert res.meta["sensor"]["counts_per_rev"] == 153_600.0


class _Exploding:
    """Returns a finite, growing torque; or NaN after some time when nan_at is set."""

    def __init__(self, nv, traj, nan_at=None):
        self.nv, self.trajectory, self.control_dt, self.nan_at = nv, traj, 1e-3, nan_at

    def reset(self, t0, q, dq):
        pass

    def step(self, t, q, dq):
        if self.nan_at is not None and t >= self.nan_at:
            return np.array([np.nan, 0.0])
        return np.array([1e12, 0.0]) if t > 0.004 else np.zeros(2)


def test_divergence_guard_names_time_and_signal(two_link):
    model = two_link()
    traj = PointToPoint([0.0, 0.0], [0.0, 0.0], 1.0)
    with pytest.raises(DivergenceError) as exc:
        simulate(model, _Exploding(2, traj, nan_at=0.0125), 0.05)
    assert exc.value.signal == "u" and exc.value.t == pytest.approx(0.013)
    assert "u" in str(exc.value) and "0.013" in str(exc.value)
    with pytest.raises(DivergenceError) as exc:
        simulate(model, _Exploding(2, traj), 1.0, saturate=False)
    assert exc.value.signal in ("q", "dq") and 0.004 < exc.value.t < 1.0
    assert exc.value.signal in str(exc.value) and "> 1e+10" in str(exc.value)
    # a singular mass matrix (massless last link, no rotor inertia) makes ABA non-finite at once
    broken = two_link()
    broken.inertias[2] = pin.Inertia.Zero()
    with pytest.raises(DivergenceError, match="non-finite") as exc:
        simulate(broken, _Exploding(2, traj, nan_at=10.0), 0.1)
    assert exc.value.t == pytest.approx(1e-3) and exc.value.signal in ("q", "dq")


def test_bad_inputs(two_link, pd_controller):
    model = two_link()
    traj = chapter7_trajectory()
    with pytest.raises(ShapeError):
        simulate(model, pd_controller(model, traj), 0.01, q0=np.zeros(3))
    with pytest.raises(SimulationError):
        simulate(model, pd_controller(model, traj), 0.01, integrator="leapfrog")
    with pytest.raises(SimulationError):
        simulate(model, pd_controller(model, traj), 0.01, sensor="encoder")

    class NoTraj:
        control_dt = 1e-3

        def reset(self, t0, q, dq):
            pass

        def step(self, t, q, dq):
            return np.zeros(3)

    with pytest.raises(SimulationError, match="trajectory"):
        simulate(model, NoTraj(), 0.01)
    with pytest.raises(ShapeError, match=r"\(2,\)"):
        simulate(model, NoTraj(), 0.01, trajectory=traj)
    with pytest.raises(ShapeError, match="disturbance"):
        simulate(model, pd_controller(model, traj), 0.01, disturbance=lambda t, q, dq: np.zeros(3))


def test_disturbance_and_free_flyer_manifold(two_link, pd_controller):
    model = two_link()
    traj = PointToPoint([0.0, 0.0], [0.0, 0.0], 1.0)
    res = simulate(
        model,
        pd_controller(model, traj, kp=0.0, kd=0.0, feedforward=False),
        0.1,
        disturbance=lambda t, q, dq: np.array([1.0, 0.0]),
        friction=False,
    )
    assert res.dq[-1, 0] > 0  # a constant positive torque accelerates joint 1 forward

    # a floating body: pin.integrate keeps the quaternion on the unit sphere
    ff = pin.Model()
    jid = ff.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    ff.appendBodyToJoint(jid, pin.Inertia.FromBox(1.0, 0.3, 0.2, 0.1), pin.SE3.Identity())
    ff.gravity = pin.Motion.Zero()
    plant = Plant(ff)
    assert not plant.vector_space
    q, v = pin.neutral(ff), np.array([0, 0, 0, 1.0, 2.0, 0.5])
    for k in range(1000):
        q, v = plant.step(k * 1e-3, q, v, np.zeros(6), 1e-3)
    assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12


def test_progress_bar_does_not_change_results(two_link, pd_controller, capsys):
    model = two_link()
    a = simulate(model, pd_controller(model, chapter7_trajectory()), 0.6, progress=True)
    b = simulate(model, pd_controller(model, chapter7_trajectory()), 0.6, progress=False)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.u, b.u)


def test_bundled_scara_with_its_encoder(pd_controller):
    import arc_pin

    try:
        robot = arc_pin.load_robot("ucb_nsk_scara", payload_mass=1.0)
    except Exception as exc:  # pragma: no cover - robot.py belongs to another part
        pytest.skip(f"bundled SCARA unavailable: {exc}")
    sensor = Sensor.from_robot(robot)
    res = simulate(robot, pd_controller(robot.model, chapter7_trajectory()), 0.3, sensor=sensor)
    quantum = 2 * np.pi / 153_600
    assert np.abs(res.q_meas - res.q).max() <= quantum / 2 + 1e-12
    assert np.abs(res.e).max() < 0.01
