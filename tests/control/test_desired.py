"""The desired-trajectory cache of the chapter-7 controller (arc_pin/control/desired.py): the cached
samples equal a direct evaluation, the grid is evaluated once, bad grids are refused, and the cache
honours its memory bound."""

import numpy as np
import pytest

from arc_pin.errors import TrajectoryError
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate
from arc_pin.trajectories import chapter7_trajectory

from ._scara import scara_law, scara_regressor


@pytest.fixture(scope="module")
def plant():
    return load_robot("ucb_nsk_scara", payload_mass=1.0)


def test_desired_compensation_is_cached_and_equals_direct_evaluation():
    """DCRC-like law (no adaptation, no robust term, K_x = gamma5 = 0): u = f0 + Y theta0 - K sigma at qd."""
    traj = chapter7_trajectory()
    K = np.diag([100.0, 8.0])
    ctrl = scara_law("desired", adaptation="off", theta0=1.0, robust=False, K_x=None, gamma5=0.0, h_f=0.0)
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


def test_cache_is_bounded():
    traj = chapter7_trajectory()
    ctrl = scara_law("desired", adaptation="off", theta0=1.0)
    ctrl.cache_mb = 0.01  # tiny: the 1000-entry floor applies
    ctrl.reset(0.0, *traj(0.0)[:2])
    ctrl.precompute(2.5)  # the first 1000 points; the rest derived lazily from the given grid
    assert len(ctrl._cache) == 1000 and max(ctrl._cache) == 999
    big = scara_law("desired", adaptation="off", theta0=1.0)
    big.reset(0.0, *traj(0.0)[:2])
    big.precompute(2.5)
    assert len(big._cache) == 2501
    for k in range(2501):  # the sliding window stays bounded and gives the same torques
        t = k * 1e-3
        np.testing.assert_array_equal(ctrl.step(t, *traj(t)[:2]), big.step(t, *traj(t)[:2]))
    assert len(ctrl._cache) == 1000 and min(ctrl._cache) == 1501


@pytest.mark.parametrize("kind", ["desired", "actual"])
def test_simulate_evaluates_the_trajectory_once_per_period(plant, kind):
    """simulate evaluates the reference grid once for the controller's cache and the records."""
    base = chapter7_trajectory()
    calls = []

    def traj(t):
        calls.append(t)
        return base(t)

    r = simulate(plant, scara_law(kind, trajectory=traj), 0.2)
    n = r.n_samples
    assert len(calls) <= n + 3  # was 2 n (the controller's lazy cache and the records, each once)
    np.testing.assert_array_equal(r.qd, np.array([base(t)[0] for t in r.t]))
    lazy = scara_law(kind, trajectory=traj)  # the online path: no grid given, the same torques
    lazy.reset(0.0, r.q_meas[0], r.dq_meas[0])
    u = np.array([lazy.step(r.t[k], r.q_meas[k], r.dq_meas[k]) for k in range(n)])
    np.testing.assert_array_equal(u, r.u_cmd)


def test_precompute_refuses_bad_samples():
    ctrl = scara_law("desired")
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


@pytest.mark.parametrize(("robot", "uncertain"), [("ucb_nsk_scara", "payload"), ("panda", "links")])
def test_precompute_in_one_pass_equals_the_regressor_point_by_point(robot, uncertain):
    """The whole-grid pass (one Pinocchio call per point, one compiled call for the grid) gives, bit for
    bit, the samples of the space's regressor and ``law.desired_sample`` called point by point, and
    so does the lazy path (no precompute)."""
    from arc_pin.control import law, make_controller
    from arc_pin.experiments.run_arm import arm_trajectory

    arm = load_robot(robot)
    traj = chapter7_trajectory() if robot == "ucb_nsk_scara" else arm_trajectory(arm)
    ctrl = make_controller("DCARC", arm, traj, uncertain, control_dt=1e-3, force=True)
    lazy = make_controller("DCARC", arm, traj, uncertain, control_dt=1e-3, force=True)
    assert ctrl._desired_sl is not None  # the space's regressor: the one-pass path is taken
    qd, dqd, _ = traj(0.0)
    ctrl.reset(0.0, qd, dqd)
    lazy.reset(0.0, qd, dqd)
    N = 60
    grid = tuple(np.array(a) for a in zip(*(traj(k * 1e-3) for k in range(N)), strict=True))
    ctrl.precompute((N - 1) * 1e-3, grid)
    size, dt_gamma, bound = ctrl._desired_constants()
    for k in range(N):
        f0, Y = ctrl.regressor(grid[0][k], grid[1][k], grid[1][k], grid[2][k])
        ref = np.empty(size)
        qd, dqd, ddqd = grid[0][k], grid[1][k], grid[2][k]
        assert law.desired_sample(qd, dqd, ddqd, Y, f0, ctrl.theta_M, dt_gamma, bound, ref)
        np.testing.assert_array_equal(ctrl._cache[k], ref)
        np.testing.assert_array_equal(lazy._at(k * 1e-3), ref)


def test_precompute_names_the_first_point_where_the_regressor_is_not_finite():
    from arc_pin.control import make_controller
    from arc_pin.errors import NonFiniteError

    traj = chapter7_trajectory()
    ctrl = make_controller("DCARC", load_robot("ucb_nsk_scara"), traj, force=True)
    ctrl.reset(0.0, *traj(0.0)[:2])
    grid = tuple(np.array(a) for a in zip(*(traj(k * 1e-3) for k in range(11)), strict=True))
    grid[2][7] = 1e308  # finite, but M(q) q̈ overflows
    with pytest.raises(NonFiniteError, match="t=0.007"):
        ctrl.precompute(0.01, grid)


def test_precompute_scratch_is_bounded_by_blocks():
    """The one-pass precompute works in blocks: on the Panda (7 x 70 regressor floats a point) a 10 s grid
    costs its cache entries plus a few MB, not a whole-grid regressor (39 MB); measured with tracemalloc."""
    import tracemalloc

    from arc_pin.control import make_controller
    from arc_pin.experiments.run_arm import arm_trajectory

    arm = load_robot("panda")
    traj = arm_trajectory(arm)
    ctrl = make_controller("DCARC", arm, traj, "payload", control_dt=1e-3, force=True)
    qd, dqd, _ = traj(0.0)
    ctrl.reset(0.0, qd, dqd)
    grid = tuple(np.ascontiguousarray(a) for a in traj.sample(np.arange(10_001) * 1e-3))
    tracemalloc.start()
    ctrl.precompute(10.0, grid)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    entries = sum(v.nbytes + 256 for v in ctrl._cache.values())  # the cache's own accounting
    assert len(ctrl._cache) == 10_001
    assert peak <= entries + 8e6, (peak / 1e6, entries / 1e6)
