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

C780 = np.array([0.194, 0.0644, 0.0864])  # payload coefficients of (7.80)
PA = np.array([3.1623, 0.1062, 0.17285])  # robot parameters of (7.80)
LO, UP = -1e-5, 10.0 + 1e-5


def scara_W(q, dq, dqr, ddqr):
    """M(q) qr'' + C(q, q') qr' = W [p1, p2, p3] for (7.80)."""
    c, s = np.cos(q[1]), np.sin(q[1])
    return np.array(
        [
            [ddqr[0], ddqr[1], c * (2 * ddqr[0] + ddqr[1]) - s * (dq[1] * dqr[0] + (dq[0] + dq[1]) * dqr[1])],
            [0.0, ddqr[0] + ddqr[1], c * ddqr[0] + s * dq[0] * dqr[0]],
        ]
    )


def scara_regressor(q, dq, dqr, ddqr):
    W = scara_W(q, dq, dqr, ddqr)
    return W @ PA, (W @ C780).reshape(2, 1)


def scara_M(q2, mp=1.0):
    p1, p2, p3 = PA + C780 * mp
    c = np.cos(q2)
    return np.array([[p1 + 2 * p3 * c, p2 + p3 * c], [p2 + p3 * c, p2]])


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


def _law(kind="desired", adaptation="projection", robust=True, integrator=True, theta0=9.0, **kw):
    traj = kw.pop("trajectory", chapter7_trajectory())
    comp = DynamicCompensator.integrator(2, 40.0, 400.0) if integrator else DynamicCompensator.plain(2, 20.0)
    args = dict(
        compensation=kind,
        regressor=scara_regressor,
        theta0=[theta0],
        lower=[LO],
        upper=[UP],
        adaptation=adaptation,
        Gamma=10.0,
        h_f=9.0,
        robust=ModifiedBoundaryLayer(np.diag([60.0, 4.0]), 200.0, 1.0, 0.5) if robust else None,
    )
    if kind == "desired":
        args.update(
            K_x=comp.kx_from_lyapunov(np.r_[1e5, 1e4, 1e5, 1e4] if integrator else np.r_[1e5, 1e4]),
            gamma5=1000.0,
        )
    if "robust_term" in kw:
        args["robust"] = kw.pop("robust_term")
    args.update(kw)
    return ARCController(2, traj, comp, np.diag([100.0, 8.0]), **args)


# --- Property 2 at work ---------------------------------------------------------------------------
def test_lyapunov_rate_equals_minus_sigma_k_sigma_with_true_parameters(plant):
    """d/dt(1/2 sigma^T M sigma) = -sigma^T K_sigma sigma (7.25) with theta_hat = theta, no disturbance."""
    traj = chapter7_trajectory()
    ctrl = _law(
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
    ctrl = _law(kind, theta0=UP, Gamma=500.0)
    sensor = Sensor(153600, cutoff_hz=100.0, position_noise_std=2e-4, seed=4)

    def disturbance(t, q, dq):
        return np.array([60.0 * np.sin(7 * t) + 30.0 * np.sign(np.sin(3 * t)), 15.0 * np.cos(5 * t)])

    r = simulate(plant, ctrl, 1.5, sensor=sensor, disturbance=disturbance)
    assert np.all(r.theta_hat >= LO) and np.all(r.theta_hat <= UP)
    assert np.all(np.isfinite(r.u))
    assert r.theta_hat.min() <= LO + 1e-12 or r.theta_hat.max() >= UP - 1e-12  # the bound was active


def test_gain_adaptation_and_projection_together_stay_bounded(plant):
    ga = GainAdaptation(2, [20.0, 3.0], [1000.0, 10.0], [3e-5, 3e-3], 500.0, 1e4, 1e-4)
    ctrl = _law("desired", theta0=LO, gain_adaptation=ga)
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
    ctrl = _law(kind, theta0=9.0, Gamma=20.0)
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


def test_desired_compensation_is_cached_and_equals_direct_evaluation():
    """DCRC-like law (no adaptation, no robust term, K_x = gamma5 = 0): u = f0 + Y theta0 - K sigma at qd."""
    traj = chapter7_trajectory()
    K = np.diag([100.0, 8.0])
    ctrl = _law("desired", adaptation="off", theta0=1.0, robust=False, K_x=None, gamma5=0.0, h_f=0.0)
    qd, dqd, ddqd = traj(0.0)
    ctrl.reset(0.0, qd, dqd)
    ctrl.precompute(0.05)
    for k in (0, 20, 50):  # grid points from the cache (each is computed once)
        t = 0.001 * k
        qd, dqd, ddqd = traj(t)
        q, dq = qd + 0.01, dqd - 0.02
        z = ctrl.z  # before this step's advance
        u = ctrl.step(t, q, dq)
        f0, Y = scara_regressor(qd, dqd, dqd, ddqd)
        sigma = (dq - dqd) + 400.0 * z + 40.0 * (q - qd)  # (7.6) with Cz = ki I, Dz = kp I
        np.testing.assert_allclose(u, f0 + Y[:, 0] * 1.0 - K @ sigma, rtol=1e-12, atol=1e-9)


# --- bad input --------------------------------------------------------------------------------------
def test_named_errors():
    traj = chapter7_trajectory()
    c = _law()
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
        _law(K_x=np.ones((2, 2)))
    with pytest.raises(BoundsError):
        _law(lower=[1.0], upper=[1.0], theta0=1.0)
    with pytest.raises(BoundsError):
        _law(theta0=11.0)
    with pytest.raises(GainError, match="Gamma"):
        _law(Gamma=[-1.0])

    def bad_traj(t):
        return np.zeros(3), np.zeros(2), np.zeros(2)

    c = _law(trajectory=bad_traj)
    with pytest.raises(TrajectoryError, match=r"\(2,\)"):
        c.reset(0.0, np.zeros(2), np.zeros(2))

    def nan_traj(t):
        return np.zeros(2), np.full(2, np.nan), np.zeros(2)

    with pytest.raises(TrajectoryError, match="non-finite"):
        _law(trajectory=nan_traj).reset(0.0, np.zeros(2), np.zeros(2))


def test_torque_limit_and_state():
    traj = chapter7_trajectory()
    c = _law(torque_limit=[5.0, 1.0])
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
    ctrl = _law("desired", robust_term=robust)
    r = simulate(plant, ctrl, 0.5, friction=False)
    assert np.all(np.isfinite(r.u)) and np.abs(r.q - r.qd).max() < 0.05
    sig, hs = r.internal["sigma"], r.internal["h_s"][:, 0]
    assert np.all(hs >= 9.0)  # h_s = h_f + h_theta (7.33)
    for s, h in zip(sig[::25], hs[::25], strict=True):
        assert s @ robust(s, h) <= 1e-12  # condition (i) of (7.18)


def test_smooth_projection_option(plant):
    ctrl = _law("actual", adaptation="smooth", theta0=UP, Gamma=500.0)
    r = simulate(plant, ctrl, 0.5, disturbance=lambda t, q, dq: np.array([60.0, 10.0]) * np.sin(5 * t))
    eps = ctrl.eps_theta
    assert np.all(r.theta_hat >= LO - eps) and np.all(r.theta_hat <= UP + eps)  # pi(theta) (3.54)
    assert "theta_raw" in r.internal


def test_cache_is_bounded():
    traj = chapter7_trajectory()
    ctrl = _law("desired", adaptation="off", theta0=1.0)
    ctrl.cache_mb = 0.01  # tiny: the 1000-entry floor applies
    ctrl.reset(0.0, *traj(0.0)[:2])
    ctrl.precompute(2.5)  # the first 1000 points; the rest derived lazily from the given grid
    assert len(ctrl._cache) == 1000 and max(ctrl._cache) == 999
    big = _law("desired", adaptation="off", theta0=1.0)
    big.reset(0.0, *traj(0.0)[:2])
    big.precompute(2.5)
    assert len(big._cache) == 2501
    for k in range(2501):  # the sliding window stays bounded and gives the same torques
        t = k * 1e-3
        np.testing.assert_array_equal(ctrl.step(t, *traj(t)[:2]), big.step(t, *traj(t)[:2]))
    assert len(ctrl._cache) == 1000 and min(ctrl._cache) == 1501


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


@pytest.mark.parametrize("kind", ["desired", "actual"])
def test_simulate_evaluates_the_trajectory_once_per_period(plant, kind):
    """simulate evaluates the reference grid once for the controller's cache and the records."""
    base = chapter7_trajectory()
    calls = []

    def traj(t):
        calls.append(t)
        return base(t)

    r = simulate(plant, _law(kind, trajectory=traj), 0.2)
    n = r.n_samples
    assert len(calls) <= n + 3  # was 2 n (the controller's lazy cache and the records, each once)
    np.testing.assert_array_equal(r.qd, np.array([base(t)[0] for t in r.t]))
    lazy = _law(kind, trajectory=traj)  # the online path: no grid given, the same torques
    lazy.reset(0.0, r.q_meas[0], r.dq_meas[0])
    u = np.array([lazy.step(r.t[k], r.q_meas[k], r.dq_meas[k]) for k in range(n)])
    np.testing.assert_array_equal(u, r.u_cmd)


def test_precompute_refuses_bad_samples():
    ctrl = _law("desired")
    ctrl.reset(0.0, np.zeros(2), np.zeros(2))
    with pytest.raises(TrajectoryError, match="shape"):
        ctrl.precompute(0.01, (np.zeros((11, 3)),) * 3)
    bad = np.zeros((11, 2))
    bad[4, 1] = np.nan
    with pytest.raises(TrajectoryError, match="finite"):
        ctrl.precompute(0.01, (bad, bad, bad))


@pytest.mark.parametrize("name", ["DCARC", "ASMC", "PIDAC"])  # "desired", "actual", "none" compensation
def test_the_trajectory_cache_honours_its_memory_bound(name):
    """Measured with tracemalloc: a long lazily-filled cache stays within ``cache_mb`` (issue 10)."""
    import tracemalloc

    from arc_pin.control import make_controller
    from arc_pin.trajectories import chapter7_trajectory

    traj = chapter7_trajectory()
    ctrl = make_controller(name, load_robot("ucb_nsk_scara"), traj, force=True)
    ctrl.cache_mb = 1.0
    qd, dqd, _ = traj(0.0)
    ctrl.reset(0.0, qd, dqd)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for k in range(1, 12_000):  # more points than the bound holds
        ctrl.step(k * ctrl.control_dt, qd, dqd)
    used = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    assert used <= ctrl.cache_mb * 1e6
    assert used > 0.5 * ctrl.cache_mb * 1e6  # the cache did fill up to (near) its bound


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
