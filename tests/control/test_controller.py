"""The one composable law: theory as tests (Property 2, projection invariance, Theorem 11, convergence,
SLAC = Slotine-Li) and bad input. The model is the SCARA of (7.80) with its analytic payload regressor
(independent of arc_pin.parameters), the plant is Pinocchio's (arc_pin.simulation)."""

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.control.controller import ARCController
from arc_pin.control.gains import GainAdaptation
from arc_pin.control.robust import BoundaryLayer, ModifiedBoundaryLayer, TanhRobust
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import BoundsError, GainError, NonFiniteError, NotResetError, ShapeError, TrajectoryError
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate
from arc_pin.simulation.sensors import Sensor
from arc_pin.trajectories import chapter7_trajectory

from ._scara import C780, LO, PA, UP, scara_law, scara_M, scara_regressor, scara_W


@pytest.fixture(scope="module")
def plant():
    return load_robot("ucb_nsk_scara", payload_mass=1.0)


def test_standin_regressor_matches_pinocchio(plant):
    rng = np.random.default_rng(1)
    data = plant.model.createData()
    for _ in range(5):
        q, v, a = rng.normal(size=(3, 2))
        f0, Y = scara_regressor(q, v, v, a)
        np.testing.assert_allclose(f0 + Y[:, 0] * 1.0, pin.rnea(plant.model, data, q, v, a), atol=1e-9)


# --- Property 2 at work ---------------------------------------------------------------------------
def test_lyapunov_rate_equals_minus_sigma_k_sigma_with_true_parameters(plant):
    """d/dt(1/2 sigma^T M sigma) = -sigma^T K_sigma sigma (7.25) with theta_hat = theta, no disturbance."""
    traj = chapter7_trajectory()
    ctrl = scara_law(
        "actual",
        adaptation="off",
        robust=False,
        integrator=False,
        theta0=1.0,
        trajectory=traj,
        control_dt=1e-4,
    )
    Ks = ctrl.K_sigma
    qd0, dqd0, _ = traj(0.0)
    r = simulate(
        plant,
        ctrl,
        0.4,
        control_dt=1e-4,
        q0=qd0 + [0.05, -0.04],
        dq0=dqd0 + [0.2, 0.3],
        friction=False,
        saturate=False,
    )
    e, de = r.q - r.qd, r.dq - r.dqd
    sigma = de + 20.0 * e
    V = np.array([0.5 * s @ scara_M(q[1]) @ s for s, q in zip(sigma, r.q, strict=True)])
    W = np.einsum("ki,ij,kj->k", sigma, Ks, sigma)
    dV = np.gradient(V, r.t)
    sl = slice(5, -5)
    assert V[0] > 1e-3 and V[-1] < 0.05 * V[0]  # it really decays
    np.testing.assert_allclose(dV[sl], -W[sl], rtol=0.02, atol=1e-3 * W.max())


# --- projection keeps the estimate in Omega_theta ----------------------------------------------------
@pytest.mark.parametrize("kind", ["desired", "actual"])
def test_estimate_stays_in_bounds_under_disturbance_noise_and_bad_start(plant, kind):
    ctrl = scara_law(kind, theta0=UP, Gamma=500.0)
    sensor = Sensor(153600, cutoff_hz=100.0, position_noise_std=2e-4, seed=4)

    def disturbance(t, q, dq):
        return np.array([60.0 * np.sin(7 * t) + 30.0 * np.sign(np.sin(3 * t)), 15.0 * np.cos(5 * t)])

    r = simulate(plant, ctrl, 1.5, sensor=sensor, disturbance=disturbance)
    assert np.all(r.theta_hat >= LO) and np.all(r.theta_hat <= UP)
    assert np.all(np.isfinite(r.u))
    assert r.theta_hat.min() <= LO + 1e-12 or r.theta_hat.max() >= UP - 1e-12  # the bound was active


def test_gain_adaptation_and_projection_together_stay_bounded(plant):
    ga = GainAdaptation(2, [20.0, 3.0], [1000.0, 10.0], [3e-5, 3e-3], 500.0, 1e4, 1e-4)
    ctrl = scara_law("desired", theta0=LO, gain_adaptation=ga)
    r = simulate(plant, ctrl, 1.0, disturbance=lambda t, q, dq: np.array([40.0, 8.0]) * np.sin(9 * t))
    assert np.all(r.theta_hat >= LO) and np.all(r.theta_hat <= UP)
    K = r.internal["K_hat"]
    assert np.all(np.isfinite(K)) and np.all(K > 0)
    assert np.all(K[-1] > [20.0, 3.0])  # sigma^2 drives the gains up from theta_K0 (7.66)


# --- Theorem 11 ---------------------------------------------------------------------------------
def test_theorem_11_bound_for_asmc_under_a_bounded_disturbance(plant):
    """||sigma(t)||^2 <= (2/k_m) int_0^t exp(-lambda_V (t - v)) eps dv with V(0) = 0 (7.29)."""
    delta, eps2 = 5.0, 0.5
    comp = DynamicCompensator.integrator(2, 40.0, 400.0)
    Ks = np.diag([40.0, 5.0])
    ctrl = ARCController(
        2,
        chapter7_trajectory(),
        comp,
        Ks,
        compensation="actual",
        regressor=scara_regressor,
        theta0=[9.0],
        lower=[LO],
        upper=[UP],
        adaptation="projection",
        Gamma=10.0,
        robust=ModifiedBoundaryLayer(np.diag([60.0, 4.0]), delta, 1.0, eps2),
        h_f=9.0,
        control_dt=2e-4,
    )
    q2 = np.linspace(-np.pi, np.pi, 721)
    ev = np.array([np.linalg.eigvalsh(scara_M(x)) for x in q2])
    km, kM = ev[:, 0].min(), ev[:, 1].max()
    lam_V = 2 * np.linalg.eigvalsh(Ks).min() / kM
    eps = (1 + eps2) * delta  # (7.22) satisfies (7.18) with this epsilon

    def disturbance(t, q, dq):  # ||f~|| <= 6 < h_f = 9 N.m
        return np.array([4.0 * np.sin(11 * t), 4.0 * np.cos(6 * t)])

    r = simulate(plant, ctrl, 2.0, control_dt=2e-4, friction=False, disturbance=disturbance, saturate=False)
    sig = r.internal["sigma"]
    bound = 2.0 / km * eps / lam_V * (1.0 - np.exp(-lam_V * r.t))
    ratio = np.sum(sig**2, axis=1)[1:] / bound[1:]
    print(f"max ||sigma||^2 / bound (7.29) = {ratio.max():.3g}")
    assert np.all(ratio <= 1.0)
    assert np.abs(sig[0]).max() < 1e-12  # (7.12): V(0) = 0


# --- parametric uncertainty only: convergence ------------------------------------------------------
@pytest.mark.parametrize("kind", ["desired", "actual"])
def test_error_decays_and_payload_converges_without_disturbance(plant, kind):
    ctrl = scara_law(kind, theta0=9.0, Gamma=20.0)
    r = simulate(plant, ctrl, 6.0, friction=False)
    e = np.linalg.norm(r.q - r.qd, axis=1)
    first, last = e[(r.t > 0.5) & (r.t < 2.0)].max(), e[r.t > 5.0].max()
    assert last < 0.3 * first
    assert abs(r.theta_hat[-1, 0] - 1.0) < 0.15
    assert (
        abs(r.theta_hat[-1, 0] - 1.0) < 0.2 * abs(r.theta_hat[1000, 0] - 1.0)
        or abs(r.theta_hat[-1, 0] - 1.0) < 0.05
    )


# --- SLAC (Remark 22) = Slotine & Li ------------------------------------------------------------------
def test_slac_with_compensator_off_equals_direct_slotine_li():
    traj = chapter7_trajectory()
    lam, K, gamma, dt = 20.0, np.diag([180.0, 15.0]), 10.0, 1e-3
    ctrl = ARCController(
        2,
        traj,
        DynamicCompensator.plain(2, lam),
        K,
        compensation="actual",
        regressor=scara_regressor,
        theta0=[9.0],
        lower=[LO],
        upper=[UP],
        adaptation="gradient",
        Gamma=gamma,
        control_dt=dt,
    )
    rng = np.random.default_rng(7)
    q, dq = rng.normal(size=2) * 0.1, rng.normal(size=2)
    ctrl.reset(0.0, q, dq)
    th = 9.0
    for k in range(200):
        t = k * dt
        q = q + rng.normal(size=2) * 0.01
        dq = dq + rng.normal(size=2) * 0.05
        qd, dqd, ddqd = traj(t)
        e, de = q - qd, dq - dqd
        s = de + lam * e
        dqr, ddqr = dqd - lam * e, ddqd - lam * de
        W = scara_W(q, dq, dqr, ddqr)
        Y = W @ C780
        u_ref = W @ PA + Y * th - K @ s
        np.testing.assert_allclose(ctrl.step(t, q, dq), u_ref, rtol=1e-12, atol=1e-10)
        th = th - dt * gamma * float(Y @ s)
        np.testing.assert_allclose(ctrl.theta_hat, [th], rtol=1e-12)


# --- bad input --------------------------------------------------------------------------------------
def test_named_errors():
    traj = chapter7_trajectory()
    c = scara_law()
    with pytest.raises(NotResetError):
        c.step(0.0, np.zeros(2), np.zeros(2))
    c.reset(0.0, np.zeros(2), np.zeros(2))
    for bad in ([np.nan, 0.0], [0.0, np.inf]):
        with pytest.raises(NonFiniteError):
            c.step(0.001, np.array(bad), np.zeros(2))
        with pytest.raises(NonFiniteError):
            c.step(0.001, np.zeros(2), np.array(bad))
    with pytest.raises(ShapeError, match=r"\(2,\)"):
        c.step(0.001, np.zeros(3), np.zeros(2))
    with pytest.raises(GainError, match="positive definite"):
        ARCController(2, traj, DynamicCompensator.plain(2, 20.0), [1.0, -1.0])
    with pytest.raises(GainError, match="shape"):
        ARCController(2, traj, DynamicCompensator.plain(2, 20.0), np.ones((3, 3)))
    with pytest.raises(GainError, match=r"K_x must have shape \(2, 4\)"):
        scara_law(K_x=np.ones((2, 2)))
    with pytest.raises(BoundsError):
        scara_law(lower=[1.0], upper=[1.0], theta0=1.0)
    with pytest.raises(BoundsError):
        scara_law(theta0=11.0)
    with pytest.raises(GainError, match="Gamma"):
        scara_law(Gamma=[-1.0])

    def bad_traj(t):
        return np.zeros(3), np.zeros(2), np.zeros(2)

    c = scara_law(trajectory=bad_traj)
    with pytest.raises(TrajectoryError, match=r"\(2,\)"):
        c.reset(0.0, np.zeros(2), np.zeros(2))

    def nan_traj(t):
        return np.zeros(2), np.full(2, np.nan), np.zeros(2)

    with pytest.raises(TrajectoryError, match="non-finite"):
        scara_law(trajectory=nan_traj).reset(0.0, np.zeros(2), np.zeros(2))


def test_torque_limit_and_state():
    traj = chapter7_trajectory()
    c = scara_law(torque_limit=[5.0, 1.0])
    c.reset(0.0, np.zeros(2), np.zeros(2))
    u = c.step(0.0, np.array([0.5, -0.5]), np.array([3.0, -3.0]))
    assert np.all(np.abs(u) <= [5.0, 1.0])
    st = c.state()
    assert set(st) >= {"z", "sigma", "h_s"} and st["z"].shape == (2,)
    assert traj is not None


@pytest.mark.parametrize(
    "robust",
    [BoundaryLayer(0.5, 1.0), TanhRobust([0.5, 0.1]), ModifiedBoundaryLayer([60.0, 4.0], 0.5, 1.0, 0.5)],
)
def test_other_robust_terms_dissipate_and_track(plant, robust):
    ctrl = scara_law("desired", robust_term=robust)
    r = simulate(plant, ctrl, 0.5, friction=False)
    assert np.all(np.isfinite(r.u)) and np.abs(r.q - r.qd).max() < 0.05
    sig, hs = r.internal["sigma"], r.internal["h_s"][:, 0]
    assert np.all(hs >= 9.0)  # h_s = h_f + h_theta (7.33)
    for s, h in zip(sig[::25], hs[::25], strict=True):
        assert s @ robust(s, h) <= 1e-12  # condition (i) of (7.18)


def test_smooth_projection_option(plant):
    ctrl = scara_law("actual", adaptation="smooth", theta0=UP, Gamma=500.0)
    r = simulate(plant, ctrl, 0.5, disturbance=lambda t, q, dq: np.array([60.0, 10.0]) * np.sin(5 * t))
    eps = ctrl.eps_theta
    assert np.all(r.theta_hat >= LO - eps) and np.all(r.theta_hat <= UP + eps)  # pi(theta) (3.54)
    assert "theta_raw" in r.internal


def test_a_regressor_returning_nan_is_a_named_error_not_a_nan_torque():
    """Actual-state compensation with a user's regressor that breaks: NonFiniteError, estimates untouched."""
    from arc_pin.control.controller import ARCController
    from arc_pin.control.sliding import DynamicCompensator
    from arc_pin.trajectories import chapter7_trajectory

    calls = {"n": 0}

    def regressor(q, dq, dqr, ddqr):
        calls["n"] += 1
        bad = calls["n"] > 1  # the second step gets NaN
        return np.zeros(2), np.full((2, 1), np.nan if bad else 0.1)

    ctrl = ARCController(
        2,
        chapter7_trajectory(),
        DynamicCompensator.integrator(2, 40.0, 400.0),
        np.diag([40.0, 5.0]),
        compensation="actual",
        regressor=regressor,
        adaptation="projection",
        theta0=[9.0],
        lower=[-1e-5],
        upper=[10.00001],
        Gamma=10.0,
    )
    ctrl.reset(0.0, np.zeros(2), np.zeros(2))
    ctrl.step(0.0, np.zeros(2), np.zeros(2))
    theta_before = ctrl.theta_hat.copy()
    with pytest.raises(NonFiniteError):
        ctrl.step(1e-3, np.full(2, 1e-3), np.full(2, 0.1))
    np.testing.assert_array_equal(ctrl.theta_hat, theta_before)


# --- threading contract (issue 10): controllers own their mutable buffers ---------------------------
def _closed_loop(robot, ctrl, traj, n_steps=300, dt=1e-3):
    """Euler closed loop on Pinocchio's forward dynamics with this loop's own pin.Data."""
    data = robot.model.createData()
    q, dq = (np.asarray(a, dtype=float) + 0.01 for a in traj(0.0)[:2])
    ctrl.reset(0.0, q, dq)
    U = np.empty((n_steps, robot.nv))
    for k in range(n_steps):
        U[k] = ctrl.step(k * dt, q, dq)
        ddq = pin.aba(robot.model, data, q, dq, U[k])
        dq = dq + dt * ddq
        q = q + dt * dq
    return U


def test_controllers_of_one_robot_in_threads_equal_sequential_runs():
    """Two DCARC and two ASMC built from one Robot, run in four threads at once, give exactly the
    torques of the same runs one after the other (the old shared gravity-free Data raced)."""
    import sys
    import threading

    from arc_pin.control.presets import make_controller

    robot = load_robot("ucb_nsk_scara", geometry=False)
    traj = chapter7_trajectory()
    names = ["DCARC", "DCARC", "ASMC", "ASMC"]
    # force: with the bundled friction joint 2 needs 40 N·m > 39.2 N·m at the 10 kg bound (feasibility check)
    seq = [_closed_loop(robot, make_controller(n, robot, traj, "payload", force=True), traj) for n in names]
    ctrls = [make_controller(n, robot, traj, "payload", force=True) for n in names]
    out: list = [None] * len(names)

    def run(i):
        out[i] = _closed_loop(robot, ctrls[i], traj)

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as possible
    try:
        threads = [threading.Thread(target=run, args=(i,)) for i in range(len(names))]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(old)
    for i, name in enumerate(names):
        np.testing.assert_array_equal(out[i], seq[i], err_msg=name)


def test_step_refuses_non_numeric_vectors():
    from arc_pin.control import make_controller
    from arc_pin.trajectories import chapter7_trajectory

    traj = chapter7_trajectory()
    ctrl = make_controller("DCARC", load_robot("ucb_nsk_scara"), traj, force=True)
    qd, dqd, _ = traj(0.0)
    ctrl.reset(0.0, qd, dqd)
    for q in ("q", None, [[1, 2], [3]]):
        with pytest.raises(ShapeError, match=r"shape \(2,\)"):
            ctrl.step(0.001, q, dqd)


def _legacy_signals(ctrl):
    """signals() as defined before signal_vector: theta_hat (when p > 0), then state()."""
    out = {"theta_hat": ctrl.theta_hat} if ctrl.p else {}
    out.update(ctrl.state())
    return out


@pytest.mark.parametrize("variant", ["ten", "smooth", "gain_shape", "gains_fc"], ids=lambda v: v)
def test_signals_and_signal_vector_are_the_estimates_and_states(plant, variant):
    """signals() is theta_hat + state() (copies); signal_vector() packs it in key order.

    The gather of signal_vector is used when every signal is a plain copy of the state; a smooth
    projection or a gain shape T computes entries, and the concatenation is used instead.
    """
    from arc_pin.experiments import table_7_1 as T

    ga_args = (2, [20.0, 3.0], [1000.0, 10.0], [3e-5, 3e-3], 500.0, 1e4, 1e-4)
    if variant == "ten":
        nominal, traj = T.nominal_robot(), T.desired_trajectory()
        ctrls = [T.controller(n, robot=nominal, trajectory=traj) for n in T.PRESET_NAMES]
    elif variant == "smooth":
        ctrls = [scara_law("actual", adaptation="smooth", theta0=UP, Gamma=500.0)]
    elif variant == "gain_shape":
        shape = np.array([[2.0, 0.3], [0.3, 1.0]])
        ctrls = [scara_law("desired", gain_adaptation=GainAdaptation(*ga_args, shape=shape))]
    else:
        fc = dict(fc0=[1.0, 0.5], rate_fc=[5.0, 5.0], leak_fc=[1e-3, 1e-3])
        ctrls = [scara_law("desired", gain_adaptation=GainAdaptation(*ga_args, **fc))]
    gathered = 0
    for ctrl in ctrls:
        traj = ctrl.trajectory
        q, dq, _ = traj(0.0)
        ctrl.reset(0.0, q, dq)
        for k in range(40):  # off the desired state, so the estimates and gains move
            ctrl.step(k * 1e-3, q + 0.01 * np.sin(k / 7.0), dq - 0.2)
        sig, ref = ctrl.signals(), _legacy_signals(ctrl)
        assert list(sig) == list(ref), ctrl.name
        for key in ref:
            np.testing.assert_array_equal(sig[key], ref[key], err_msg=f"{ctrl.name} {key}")
        vec = ctrl.signal_vector()
        np.testing.assert_array_equal(vec, np.concatenate([np.ravel(v) for v in ref.values()]))
        for v in (*sig.values(), vec):  # copies: writing them leaves the controller alone
            v[...] = 1e9
        np.testing.assert_array_equal(ctrl.signal_vector(), np.concatenate(list(ref.values())))
        gathered += ctrl._signal_index is not None
    plain = {"ten": len(ctrls), "smooth": 0, "gain_shape": 0, "gains_fc": 1}[variant]
    assert gathered == plain
