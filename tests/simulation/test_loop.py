"""The one sampled-data loop: timing rules, ZOH, records, divergence guard, any Plant, progress."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.errors import DivergenceError, ShapeError, SimulationError, TimingError
from arc_pin.protocols import Measurement
from arc_pin.simulation import PinocchioPlant as Plant
from arc_pin.simulation import Sensor, StateSpacePlant, simulate
from arc_pin.simulation.integrators import rk4
from arc_pin.simulation.loop import progress_bar, substeps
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
        simulate(model, ctrl, 0.01, control_dt=1e-3)
    # without control_dt= the loop runs at the controller's period
    assert simulate(model, ctrl, 0.01).control_dt == 2e-3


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
            q, v = plant.advance(k * 1e-3 + s * 2.5e-4, q, v, res.u[k], 2.5e-4)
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
    """Returns a huge constant torque after 4 ms; or NaN after some time when nan_at is set."""

    def __init__(self, nv, traj, nan_at=None, torque=1e9):
        self.torque = torque
        self.nv, self.trajectory, self.control_dt, self.nan_at = nv, traj, 1e-3, nan_at

    def reset(self, t0, q, dq):
        pass

    def step(self, t, q, dq):
        if self.nan_at is not None and t >= self.nan_at:
            return np.array([np.nan, 0.0])
        return np.array([self.torque, 0.0]) if t > 0.004 else np.zeros(2)


def test_divergence_guard_names_time_and_signal(two_link):
    model = two_link()
    traj = PointToPoint([0.0, 0.0], [0.0, 0.0], 1.0)
    with pytest.raises(DivergenceError) as exc:
        simulate(model, _Exploding(2, traj, nan_at=0.0125), 0.05)
    assert exc.value.signal == "u" and exc.value.t == pytest.approx(0.013)
    assert "u" in str(exc.value) and "0.013" in str(exc.value)
    # 1e9 N·m (below the guard) accelerates the arm until |q| or |dq| passes 1e10
    with pytest.raises(DivergenceError) as exc:
        simulate(model, _Exploding(2, traj), 5.0, saturate=False)
    assert exc.value.signal in ("q", "dq") and 0.004 < exc.value.t < 5.0
    assert exc.value.signal in str(exc.value) and "> 1e+10" in str(exc.value)
    # a torque above the guard is itself a divergence of "u", at the first sample it appears
    with pytest.raises(DivergenceError) as exc:
        simulate(model, _Exploding(2, traj, torque=1e12), 1.0, saturate=False)
    assert exc.value.signal == "u" and exc.value.t == pytest.approx(0.005)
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
        q, v = plant.advance(k * 1e-3, q, v, np.zeros(6), 1e-3)
    assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12


def test_progress_bar_does_not_change_results(two_link, pd_controller, capsys):
    model = two_link()
    a = simulate(model, pd_controller(model, chapter7_trajectory()), 0.6, progress=True)
    b = simulate(model, pd_controller(model, chapter7_trajectory()), 0.6, progress=False)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.u, b.u)


def test_bundled_scara_with_its_encoder(pd_controller):
    import arc_pin

    robot = arc_pin.load_robot("ucb_nsk_scara", payload_mass=1.0)
    sensor = Sensor.from_robot(robot)
    res = simulate(robot, pd_controller(robot.model, chapter7_trajectory()), 0.3, sensor=sensor)
    quantum = 2 * np.pi / 153_600
    assert np.abs(res.q_meas - res.q).max() <= quantum / 2 + 1e-12
    assert np.abs(res.e).max() < 0.01


# --- a Part I state-space plant through the same loop -------------------------------------------
class Ramp:
    """u_k = k (a Controller): piecewise-constant input; records its own sample count."""

    def __init__(self, control_dt=0.01):
        self.control_dt = control_dt

    def reset(self, t0, y):
        self.k = 0

    def step(self, t, y):
        self.k += 1
        self._s = {"k": np.array([self.k - 1.0])}
        return np.array([self.k - 1.0])

    def signals(self):
        return self._s


def test_zero_order_hold_is_exact_for_an_integrator():
    r = simulate(StateSpacePlant(lambda t, x, u: u.copy(), 1), Ramp(0.01), 1.0, x0=[0.0])
    k = np.arange(r.t.size)
    # x(t_k) = dt * sum_{j<k} j exactly (u held on each period)
    np.testing.assert_allclose(r.x[:, 0], 0.01 * k * (k - 1) / 2, rtol=0, atol=1e-12)
    assert np.array_equal(r.u[:, 0], k.astype(float)) and r.t.size == 101
    assert np.array_equal(r.signals["k"][:, 0], k.astype(float))
    assert r.dq.shape == (101, 0) and np.isnan(r.qd).all() and r.theta_hat.shape == (101, 0)


def test_rk4_substeps_accuracy():
    r = simulate(StateSpacePlant(lambda t, x, u: -x, 1), Ramp(0.01), 2.0, x0=[1.0], physics_dt=0.0025)
    np.testing.assert_allclose(r.x[:, 0], np.exp(-r.t), rtol=1e-9)


def test_until_equals_a_shorter_run():
    plant = StateSpacePlant(lambda t, x, u: -x + 0.001 * u, 1)
    a = simulate(plant, Ramp(0.01), 2.0, x0=[1.0])
    b = simulate(plant, Ramp(0.01), 1.0, x0=[1.0])
    c = a.until(1.0)
    assert np.array_equal(c.t, b.t) and np.array_equal(c.x, b.x) and np.array_equal(c.u, b.u)


def test_state_space_guard_and_errors():
    blowup = StateSpacePlant(lambda t, x, u: x * x, 1)  # finite escape at t = 1 from x(0) = 1
    with pytest.raises(DivergenceError) as ei:
        simulate(blowup, Ramp(0.01), 2.0, x0=[1.0], divergence_limit=1e3)
    assert ei.value.signal == "x" and 0.9 < ei.value.t < 1.05
    r = simulate(blowup, Ramp(0.01), 2.0, x0=[1.0], divergence_limit=1e3, stop_on_divergence=False)
    assert r.diverged_at == pytest.approx(ei.value.t) and r.diverged_signal == "x"
    assert np.all(np.abs(r.x) <= 1e3) and r.t[-1] < r.diverged_at
    with pytest.raises(TimingError):
        simulate(StateSpacePlant(lambda t, x, u: -x, 1), Ramp(0.0), 1.0, x0=[1.0])
    with pytest.raises(SimulationError, match="encoders"):
        simulate(StateSpacePlant(lambda t, x, u: -x, 1), Ramp(0.01), 1.0, x0=[1.0], sensor=Sensor(1000))
    with pytest.raises(SimulationError, match="constructor"):
        simulate(StateSpacePlant(lambda t, x, u: -x, 1), Ramp(0.01), 1.0, x0=[1.0], friction=False)


def test_a_controller_signal_above_the_guard_stops_the_run():
    class Loud(Ramp):
        def step(self, t, y):
            u = super().step(t, y)
            self._s = {"gain": np.array([10.0**self.k])}
            return u

    with pytest.raises(DivergenceError) as ei:
        simulate(StateSpacePlant(lambda t, x, u: -x, 1), Loud(0.01), 1.0, x0=[1.0], divergence_limit=1e5)
    assert ei.value.signal == "gain" and ei.value.t == pytest.approx(0.05)


def test_a_controller_that_changes_its_signals_is_refused():
    class Fickle(Ramp):
        def step(self, t, y):
            u = super().step(t, y)
            self._s = {"k": u} if self.k < 3 else {}
            return u

    with pytest.raises(SimulationError, match="changed its keys"):
        simulate(StateSpacePlant(lambda t, x, u: -x, 1), Fickle(0.01), 1.0, x0=[1.0])


def test_a_controller_signal_vector_is_what_the_loop_records_and_guards():
    """signal_vector(), when a controller has it, replaces signals() after k = 0; it must pack them."""

    class Packs(Ramp):  # signals() packed: recorded as the signals
        def signal_vector(self):
            return np.concatenate(list(self._s.values()))

    plant = lambda: StateSpacePlant(lambda t, x, u: -x, 1)  # noqa: E731
    r = simulate(plant(), Packs(0.01), 1.0, x0=[1.0])
    assert np.array_equal(r.signals["k"][:, 0], np.arange(101.0))

    class Listed(Ramp):  # a list is packed too
        def signal_vector(self):
            return [float(self._s["k"][0])]

    r = simulate(plant(), Listed(0.01), 1.0, x0=[1.0])
    assert np.array_equal(r.signals["k"][:, 0], np.arange(101.0))

    class Lies(Ramp):  # the vector is not the signals
        def signal_vector(self):
            return np.array([self.k + 1.0])

    with pytest.raises(SimulationError, match="signal_vector"):
        simulate(plant(), Lies(0.01), 1.0, x0=[1.0])

    class Grows(Packs):  # a vector that changes its size later
        def signal_vector(self):
            return np.zeros(1 if self.k < 5 else 2)

    with pytest.raises(SimulationError, match="signal_vector"):
        simulate(plant(), Grows(0.01), 1.0, x0=[1.0])

    class Loud(Packs):  # the guard reads the vector, and names the signal from signals()
        def step(self, t, y):
            u = super().step(t, y)
            self._s = {"k": np.array([10.0**self.k])}
            return u

    with pytest.raises(DivergenceError) as ei:
        simulate(plant(), Loud(0.01), 1.0, x0=[1.0], divergence_limit=1e5)
    assert ei.value.signal == "k" and ei.value.t == pytest.approx(0.05)

    class LoudLater(Packs):  # a vector that leaves its signals later: the vector is named
        def signal_vector(self):
            return super().signal_vector() * (1.0 if self.k < 5 else 1e9)

    with pytest.raises(DivergenceError) as ei:
        simulate(plant(), LoudLater(0.01), 1.0, x0=[1.0], divergence_limit=1e5)
    assert ei.value.signal == "controller.signal_vector()"


# --- any Plant: forces and the plant's own records ------------------------------------------------
class _Spring:
    """A unit mass on a spring against a wall: measures its contact force, records its penetration."""

    nu = 1

    def __init__(self):
        self.reset(0.0)

    def reset(self, t0, state0=None):
        self.x = np.array([0.1, 0.0]) if state0 is None else np.asarray(state0, dtype=float)

    def saturate(self, u):
        return np.clip(u, -1.0, 1.0)

    def step(self, t, u, dt):
        f = lambda t, x: np.array([x[1], -100.0 * x[0] + u[0]])  # noqa: E731
        self.x = rk4(f, t, self.x, dt)

    def measure(self):
        return Measurement(self.x[:1].copy(), self.x[1:].copy(), np.array([-100.0 * self.x[0]]))

    @property
    def state(self):
        return self.x.copy()

    def record(self, t, y, reference):
        return {"penetration": [max(0.0, -y.q[0])], "force_error": y.force - reference(t)}

    def describe(self):
        return {"stiffness": 100.0}


class _Push:
    control_dt = 1e-3

    def reset(self, t0, y):
        self.f0 = y.force.copy()

    def step(self, t, y):
        return np.array([5.0 * np.sin(10 * t)])

    def signals(self):
        return {"theta_hat": np.array([1.0, 2.0])}


def test_any_plant_records_forces_and_its_own_signals():
    ref = lambda t: np.array([0.5 * t])  # noqa: E731
    r = simulate(_Spring(), _Push(), 0.5, trajectory=ref)
    assert r.force.shape == (501, 1) and r.q.shape == (501, 1) and r.dq.shape == (501, 1)
    np.testing.assert_allclose(r.force[:, 0], -100.0 * r.q[:, 0])
    np.testing.assert_allclose(r.internal["force_error"][:, 0], r.force[:, 0] - 0.5 * r.t)
    np.testing.assert_allclose(r.internal["penetration"][:, 0], np.maximum(0.0, -r.q[:, 0]))
    np.testing.assert_array_equal(r.theta_hat, np.tile([1.0, 2.0], (501, 1)))
    # the command 5 sin(10 t) is clipped to ±1 by the plant; both are recorded
    np.testing.assert_allclose(r.u_cmd[:, 0], 5.0 * np.sin(10 * r.t))
    np.testing.assert_allclose(r.u, np.clip(r.u_cmd, -1.0, 1.0))
    assert r.meta["n_saturated_samples"] == int((np.abs(r.u_cmd) > 1.0).sum())
    assert r.meta["plant"] == "_Spring" and r.meta["stiffness"] == 100.0
    assert np.isnan(r.qd).all()  # a plant with record() has no joint reference


def test_a_plant_whose_records_or_force_change_is_refused():
    """A record mapping that changes its keys or sizes, or a force that comes or goes, is an error."""
    ref = lambda t: np.array([0.5 * t])  # noqa: E731

    class Forgetful(_Spring):
        n = 0

        def measure(self):
            self.n += 1
            y = super().measure()
            return Measurement(y.q, y.dq, y.force if self.n < 5 else None)

    with pytest.raises(SimulationError, match="force entry"):
        simulate(Forgetful(), _Push(), 0.5, trajectory=ref)

    class Growing(_Spring):
        n = 0

        def record(self, t, y, reference):
            self.n += 1
            out = super().record(t, y, reference)
            out["penetration"] = [0.0] * (1 if self.n < 5 else 2)
            return out

    with pytest.raises(SimulationError, match="changed its keys or sizes"):
        simulate(Growing(), _Push(), 0.5, trajectory=ref)


def test_a_controller_in_protocol_form_gives_the_legacy_form_result(two_link, pd_controller):
    """PDGravity (step(t, q, dq)) through the adapter = the same law written as a Controller."""
    model = two_link(damping=(1.0, 0.2))
    traj = chapter7_trajectory()
    legacy = pd_controller(model, traj)

    class Native:
        control_dt, trajectory = 1e-3, traj

        def __init__(self):
            self.law = pd_controller(model, traj)

        def reset(self, t0, y):
            self.law.reset(t0, y.q, y.dq)

        def step(self, t, y):
            return self.law.step(t, y.q, y.dq)

        def signals(self):
            return {"theta_hat": self.law.theta_hat, **self.law.state()}

    a, b = simulate(model, legacy, 0.1), simulate(model, Native(), 0.1)
    for name in ("q", "dq", "u", "theta_hat"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert sorted(a.internal) == sorted(b.internal) == ["calls", "last_error"]


def test_progress_bar_only_when_asked_or_on_a_terminal(monkeypatch):
    assert progress_bar(10, "x", False) is None
    monkeypatch.setattr("sys.stderr.isatty", lambda: False, raising=False)
    assert progress_bar(10, "x", None) is None
    bar = progress_bar(10, "x", True)
    assert bar is not None and bar.total == 10
    bar.close()


def test_record_every_keeps_every_kth_sample_of_the_same_run(two_link, pd_controller):
    """The controller and the plant still run every period: the decimated records are the full ones."""
    model = two_link()
    full = simulate(model, pd_controller(model, chapter7_trajectory()), 0.2)
    dec = simulate(model, pd_controller(model, chapter7_trajectory()), 0.2, record_every=7)
    assert dec.n_samples == (full.n_samples - 1) // 7 + 1 and dec.meta["record_every"] == 7
    np.testing.assert_array_equal(dec.t, full.t[::7])
    for name in ("q", "dq", "q_meas", "qd", "u", "u_cmd", "theta_hat"):
        np.testing.assert_array_equal(getattr(dec, name), getattr(full, name)[::7])
    for bad in (0, 1.5, True):
        with pytest.raises(SimulationError, match="record_every must be an integer"):
            simulate(model, pd_controller(model, chapter7_trajectory()), 0.01, record_every=bad)


def test_records_above_the_bound_are_refused_before_they_are_allocated(two_link, pd_controller):
    """t_final = 1e7 s at 1 ms (10^10 samples): a SimulationError naming record_every, with a tiny peak."""
    import tracemalloc

    model = two_link()
    tracemalloc.start()
    with pytest.raises(SimulationError, match="record_every=k"):
        simulate(model, pd_controller(model, chapter7_trajectory()), 1e7)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50_000_000


def test_a_disturbance_that_changes_its_shape_is_a_shape_error(two_link, pd_controller):
    model = two_link()
    calls = []

    def disturbance(t, q, dq):
        calls.append(t)
        return np.zeros(2 if len(calls) < 5 else 3)

    with pytest.raises(ShapeError, match=r"disturbance\(t=.*must return shape \(2,\)"):
        simulate(model, pd_controller(model, chapter7_trajectory()), 0.01, disturbance=disturbance)


def test_a_run_holds_its_records_about_once():
    """tracemalloc peak of a 30 s SCARA run (30 001 samples): the records, the reference grid and the
    controller's cache, plus at most half the records (the packed signals are copied out at the end)
    and 2 MB. The 600 s soak bounds the same with 64 MB of slack, which hides a doubled record at 60 s."""
    import tracemalloc

    from arc_pin import load_robot
    from arc_pin.control import make_controller

    robot, traj = load_robot("ucb_nsk_scara"), chapter7_trajectory()

    def run(tf):
        ctrl = make_controller("DCARC", robot, traj, force=True)
        ctrl.cache_mb = 1.0
        tracemalloc.start()
        res = simulate(robot, ctrl, tf, progress=False)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return res, peak

    run(0.05)  # compiled code and caches first
    res, peak = run(30.0)
    records = res.theta_hat.nbytes + sum(v.nbytes for v in res.internal.values())
    records += sum(
        a.nbytes for a in (res.t, res.q, res.dq, res.q_meas, res.dq_meas, res.qd, res.dqd, res.u, res.u_cmd)
    )
    grid = 3 * res.qd.nbytes  # qd, dqd, ddqd on the control grid
    assert peak <= 1.5 * records + grid + 1e6 + 2e6, (peak / 1e6, records / 1e6)
