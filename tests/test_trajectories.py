"""Trajectories: analytic derivatives vs finite differences, chapter-7 start, validation."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.errors import ShapeError, TrajectoryError
from arc_pin.trajectories import (
    FunctionTrajectory,
    MultiSine,
    PointToPoint,
    Sinusoid,
    Trajectory,
    as_trajectory,
    chapter7_trajectory,
    exciting_trajectory,
)

H = 1e-5


def _fd_check(traj: Trajectory, times, rtol=1e-6, atol=1e-6):
    """Central differences of q, dq, ddq against dq, ddq, jerk."""
    for t in times:
        qp, dqp, ddqp = traj(t + H)
        qm, dqm, ddqm = traj(t - H)
        _, dq, ddq = traj(t)
        jerk = traj.jerk(t)
        scale = 1.0 + np.abs(np.concatenate([dq, ddq, jerk])).max()
        np.testing.assert_allclose((qp - qm) / (2 * H), dq, rtol=rtol, atol=atol * scale)
        np.testing.assert_allclose((dqp - dqm) / (2 * H), ddq, rtol=rtol, atol=atol * scale)
        np.testing.assert_allclose((ddqp - ddqm) / (2 * H), jerk, rtol=rtol, atol=atol * scale)


def _examples():
    rng = np.random.default_rng(3)
    yield chapter7_trajectory()
    yield Sinusoid([0.1, -0.2, 0.3], [0.5, 0.2, 0.1], [0.4, 1.1, 0.25], [0.3, 0.0, -1.0])
    yield Sinusoid([0.1, -0.2], [0.5, 0.2], [0.4, 1.1], initial=([0.3, 0.1], [0.2, -0.4], [1.0, 0.5]))
    yield PointToPoint([0.0, 1.0], [1.0, -0.5], 2.0, t0=0.5)
    yield MultiSine([0.1, 0.2], rng.uniform(-1, 1, (2, 4)), rng.uniform(-1, 1, (2, 4)), 0.2)


@pytest.mark.parametrize("traj", list(_examples()), ids=lambda t: type(t).__name__)
def test_derivatives_match_finite_differences(traj):
    _fd_check(traj, [0.05, 0.7, 1.3, 2.2, 3.9])


def test_chapter7_trajectory_formula_and_start_at_rest_at_zero():
    traj = chapter7_trajectory()
    assert traj.nv == 2
    for t in (0.0, 0.3, 4.0):
        qd, _, _ = traj(t)
        q1 = 1.5 * (1.181 - 0.3343 * math.exp(-5 * t) - math.cos(math.pi * t - 0.561))
        q2 = 1.3045 - 0.538 * math.exp(-5 * t) - math.cos(4 * math.pi * t / 3 - 0.697)
        np.testing.assert_allclose(qd, [q1, q2], rtol=0, atol=1e-14)
    qd, dqd, ddqd = traj(0.0)
    # the printed constants are rounded to 3-4 digits: |q(0)| < 3e-4 rad, |dq(0)| ~ 1e-3, |ddq(0)| ~ 4e-3
    assert np.abs(qd).max() < 3e-4
    assert np.abs(dqd).max() < 2e-3
    assert np.abs(ddqd).max() < 5e-3
    # the exactly-consistent member of the family starts exactly at rest at zero
    exact = type(traj).from_frequencies([1.5, 1.0], [math.pi, 4 * math.pi / 3])
    for x in exact(0.0):
        np.testing.assert_allclose(x, 0.0, atol=1e-14)
    np.testing.assert_allclose(exact.phase, [0.561, 0.697], atol=5e-4)
    np.testing.assert_allclose(exact.b * exact.a, [1.5 * 0.3343, 0.538], rtol=2e-3)


def test_sinusoid_smooth_start_hits_initial_state_and_decays():
    init = (np.array([0.2, -0.1]), np.array([0.0, 0.3]), np.array([0.0, 0.0]))
    s = Sinusoid([0.0, 0.5], [0.4, 0.2], [0.5, 1.0], [0.0, 1.0], initial=init, start_rate=8.0)
    for got, want in zip(s(0.0), init, strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)
    plain = Sinusoid([0.0, 0.5], [0.4, 0.2], [0.5, 1.0], [0.0, 1.0])
    for got, want in zip(s(6.0), plain(6.0), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12 + 1e-14)
    rest = Sinusoid([0.0, 0.5], [0.4, 0.2], [0.5, 1.0], initial=[0.1, 0.1])
    q0, dq0, ddq0 = rest(0.0)
    np.testing.assert_allclose(q0, [0.1, 0.1], atol=1e-12)
    np.testing.assert_allclose(dq0, 0.0, atol=1e-12)
    np.testing.assert_allclose(ddq0, 0.0, atol=1e-12)


def test_point_to_point_rest_to_rest():
    p = PointToPoint([0.0, 1.0], [1.0, -0.5], 2.0, t0=0.5)
    q, dq, ddq = p(0.5)
    np.testing.assert_allclose(q, [0.0, 1.0])
    np.testing.assert_allclose(dq, 0.0, atol=1e-15)
    q, dq, ddq = p(2.5)
    np.testing.assert_allclose(q, [1.0, -0.5])
    np.testing.assert_allclose(dq, 0.0, atol=1e-15)
    np.testing.assert_allclose(ddq, 0.0, atol=1e-15)
    q, dq, _ = p(1.5)  # midpoint, peak velocity 15/8 * Δq / T
    np.testing.assert_allclose(q, [0.5, 0.25])
    np.testing.assert_allclose(dq, np.array([1.0, -1.5]) * 15 / 8 / 2.0)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_exciting_trajectory_within_limits(name):
    example_robot_data = pytest.importorskip("example_robot_data")
    model = example_robot_data.load(name).model
    traj = exciting_trajectory(model, n_harmonics=5, base_freq_hz=0.1, seed=1)
    period = 1.0 / traj.base_freq_hz  # raised from 10 s when a short range needs it (the fingers)
    t = np.linspace(0.0, period, 4001)
    q, dq, _ = traj.sample(t)
    assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit)
    assert np.all(np.abs(dq) <= model.velocityLimit)
    # the peak speed is the requested 0.4 of each velocity limit (sampled peak, finer grid here)
    np.testing.assert_allclose(np.abs(dq).max(axis=0), 0.4 * model.velocityLimit, rtol=2e-3)
    # exciting: every joint moves a noticeable part of its range
    rng = np.minimum(model.upperPositionLimit - model.lowerPositionLimit, 2.0)
    assert np.all(np.ptp(q, axis=0) > 0.05 * rng)
    # periodic, same seed same trajectory
    for a, b in zip(traj(0.0), traj(period), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-10)
    slow = exciting_trajectory(model, n_harmonics=5, base_freq_hz=0.1, seed=1, acceleration_limit=0.2)
    _, _, ddq = slow.sample(t)
    assert np.all(np.abs(ddq) <= 0.2 * 1.002)
    again = exciting_trajectory(model, n_harmonics=5, base_freq_hz=0.1, seed=1)
    np.testing.assert_array_equal(again(1.0)[0], traj(1.0)[0])
    assert pin.neutral(model).shape == q[0].shape


@pytest.mark.parametrize("name,bound", [("ur5", 10.0), ("panda", 5.0), ("z1", 2.0)])
def test_exciting_trajectory_is_feasible_at_the_payload_bound_and_a_real_test(name, bound):
    import arc_pin
    from arc_pin.parameters import make_parameter_space
    from arc_pin.robots.feasibility import feasibility_report

    robot = arc_pin.load_robot(name)
    space = make_parameter_space(robot, "payload", lower=0.0, upper=bound, nominal=0.0)
    traj = exciting_trajectory(robot, space=space)
    # checked independently of the construction: 10 s (two periods) on a finer grid
    rep = feasibility_report(robot, traj, space, t_final=10.0, dt=0.002)
    assert rep.feasible and np.nanmax(rep.effort_use) <= 0.6 * 1.01
    vbar = np.nan_to_num(rep.velocity_limit, nan=1.0)
    assert np.all(rep.speed_peak >= vbar / 3.0)  # at least a third of each velocity limit
    assert np.nanmax(rep.effort_use) >= 0.2  # the most loaded joint uses a fifth of its limit


def test_exciting_trajectory_says_why_none_exists():
    import arc_pin
    from arc_pin.errors import InfeasibleError
    from arc_pin.parameters import make_parameter_space

    xarm = arc_pin.load_robot("xarm7")  # 50 N·m shoulder
    space = make_parameter_space(xarm, "payload", lower=0.0, upper=10.0, nominal=0.0)
    with pytest.raises(
        InfeasibleError, match="no feasible exciting trajectory.*joint2.*Lower the parameter bounds"
    ):
        exciting_trajectory(xarm, space=space)


def test_function_trajectory_wraps_and_checks():
    good = FunctionTrajectory(lambda t: (np.array([t, 0.0]), np.array([1.0, 0.0]), np.zeros(2)))
    assert good.nv == 2
    np.testing.assert_allclose(good(2.0)[0], [2.0, 0.0])
    with pytest.raises(TrajectoryError, match="jerk"):
        good.jerk(0.0)
    assert as_trajectory(good) is good
    wrapped = as_trajectory(lambda t: (np.zeros(3), np.zeros(3), np.zeros(3)), nv=3)
    assert wrapped.nv == 3
    with pytest.raises(TrajectoryError, match="nv=3, expected nv=2"):
        as_trajectory(wrapped, nv=2)


@pytest.mark.parametrize(
    "fn, match",
    [
        (lambda t: (np.zeros(2), np.zeros(3), np.zeros(2)), r"dqd.*expected shape \(2,\)"),
        (lambda t: (np.zeros(2), np.zeros(2), np.array([np.nan, 0.0])), "ddqd.*finite"),
        (lambda t: (np.zeros(2), np.zeros(2)), "tuple"),
        (lambda t: None, "tuple"),
    ],
)
def test_bad_trajectory_outputs_raise(fn, match):
    traj = FunctionTrajectory(fn, nv=2)
    with pytest.raises(TrajectoryError, match=match):
        traj(0.5)


def test_bad_trajectory_inputs_raise():
    with pytest.raises(TrajectoryError):
        chapter7_trajectory()(float("nan"))
    with pytest.raises(TrajectoryError):
        chapter7_trajectory()("soon")
    with pytest.raises(TrajectoryError):
        PointToPoint([0.0], [1.0], T=0.0)
    with pytest.raises(ShapeError, match=r"expected shape \(3,\) or a scalar, got shape \(2,\)"):
        Sinusoid([0.0, 0.0], [1.0, 1.0, 1.0], 1.0)
    with pytest.raises(ShapeError):
        MultiSine([0.0], np.ones((1, 3)), np.ones((1, 2)), 1.0)
    with pytest.raises(TrajectoryError):
        FunctionTrajectory("not callable", nv=2)


@pytest.mark.parametrize("kind", ["chapter7", "multisine"])
def test_sample_grid_equals_the_pointwise_evaluation(kind):
    """The vectorized grid of ``sample`` is the pointwise ``__call__`` (to rounding)."""
    if kind == "chapter7":
        traj = chapter7_trajectory()
    else:
        rng = np.random.default_rng(3)
        traj = MultiSine(rng.normal(size=3), rng.normal(size=(3, 4)), rng.normal(size=(3, 4)), 0.2)
    t = np.linspace(0.0, 7.0, 701)
    grid = traj.sample(t)
    assert traj._sample_grid(t) is not None  # the vectorized path ran
    for got, want in zip(grid, zip(*(traj(x) for x in t), strict=True), strict=True):
        want = np.array(want)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * max(1.0, np.abs(want).max()))
    with pytest.raises(TrajectoryError):
        traj.sample(np.array([0.0, np.nan]))
