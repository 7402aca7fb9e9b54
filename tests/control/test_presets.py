"""The ten presets on the bundled SCARA and the example-robot-data arms: contract suite and bad input."""

import numpy as np
import pytest

import arc_pin
from arc_pin.control.controller import ARCController
from arc_pin.control.presets import PARTS, PRESET_NAMES, inertia_scale, make_controller
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import (
    ArcPinError,
    BoundsError,
    GainError,
    NonFiniteError,
    TrajectoryError,
    UnknownControllerError,
)
from arc_pin.simulation.simulation import simulate
from arc_pin.trajectories import chapter7_trajectory, exciting_trajectory

PROJECTED = [n for n in PRESET_NAMES if PARTS[n]["adaptation"] == "projection"]


def test_preset_names_exactly():
    assert PRESET_NAMES == (
        "ASMC",
        "SLAC",
        "DCARC",
        "DCAL",
        "DCRC(I)",
        "DCRC(NI)",
        "NPID(I)",
        "NPID(NI)",
        "PIDAC",
        "ARCAG",
    )
    assert arc_pin.make_controller is make_controller


def _traj(robot):
    if robot.name == "ucb_nsk_scara":
        return chapter7_trajectory()
    return exciting_trajectory(robot, n_harmonics=3, base_freq_hz=0.3, position_fraction=0.4, seed=2)


@pytest.mark.parametrize("arm,uncertain", [("scara", "payload"), ("ur5", "payload"), ("panda", "links")])
@pytest.mark.parametrize("name", PRESET_NAMES)
def test_contract_every_preset_every_arm(request, arm, uncertain, name):
    robot = request.getfixturevalue(arm)
    plant = robot.with_payload_mass(1.5)
    traj = _traj(robot)
    ctrl = make_controller(name, robot, traj, uncertain)
    assert isinstance(ctrl, ARCController) and ctrl.nv == robot.nv
    r = simulate(plant, ctrl, 0.25, disturbance=lambda t, q, dq: 0.5 * np.sin(20 * t) * np.ones(robot.nv))
    assert r.u.shape == (251, robot.nv) and np.all(np.isfinite(r.u))
    cmd = r.u_cmd if r.u_cmd is not None else r.u
    assert np.all(np.abs(cmd) <= robot.effort_limit + 1e-9)  # the controller's own limit
    assert r.theta_hat.shape == (251, ctrl.p)
    if name in PROJECTED:
        assert np.all(r.theta_hat >= ctrl.lower - 1e-12) and np.all(r.theta_hat <= ctrl.upper + 1e-12)
    if PARTS[name].get("gain_law"):
        assert np.all(np.isfinite(r.internal["K_hat"])) and np.all(r.internal["K_hat"] > 0)
    assert np.abs(r.q - r.qd).max() < 0.2  # it tracks over the short run
    tau = ctrl.step(0.25, r.q[-1], r.dq[-1])
    assert tau.shape == (robot.nv,) and tau.dtype == np.float64


def test_gains_settable_per_joint(scara):
    traj = chapter7_trajectory()
    c = make_controller(
        "DCARC",
        scara,
        traj,
        K_sigma=[100.0, 8.0],
        Ks=[60.0, 4.0],
        delta=200.0,
        h_f=9.0,
        Gamma=10.0,
        theta0=[9.0],
        Q_sigma=[1e5, 1e4, 1e5, 1e4],
        gamma5=1000.0,
    )
    np.testing.assert_array_equal(c.K_sigma, np.diag([100.0, 8.0]))
    np.testing.assert_allclose(c.K_x, [[125.0, 0, 1253.125, 0], [0, 12.5, 0, 125.3125]], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(c.theta_hat, [9.0])
    c2 = make_controller("SLAC", scara, traj, compensator=DynamicCompensator.plain(2, [20.0, 10.0]))
    np.testing.assert_array_equal(np.diag(c2.compensator.Dz), [20.0, 10.0])


def test_default_gains_follow_the_arm_inertia(panda):
    traj = _traj(panda)
    Mbar = inertia_scale(panda, traj)
    c = make_controller("DCRC(I)", panda, traj, "payload")
    np.testing.assert_allclose(c.K_sigma, 100.0 / 3.508 * Mbar)
    # in every direction the linear part M sigma' = -(K_sigma + K_s) sigma has the same rate at Mbar
    rates = np.linalg.eigvals(np.linalg.solve(Mbar, c.K_sigma + c.robust.Ks)).real
    np.testing.assert_allclose(rates, 160.0 / 3.508, rtol=1e-9)
    # the Lyapunov identity (7.11) behind the default K_x
    P = c.compensator.lyapunov(1e5 / 3.508 * np.kron(np.eye(2), Mbar))
    np.testing.assert_allclose(c.K_x, c.compensator.B_sigma.T @ P)


def test_unknown_name_lists_the_valid_ones(scara):
    with pytest.raises(UnknownControllerError) as ei:
        make_controller("PID", scara, chapter7_trajectory())
    for n in PRESET_NAMES:
        assert n in str(ei.value)
    assert isinstance(ei.value, ArcPinError)


@pytest.mark.parametrize(
    "kw,err,match",
    [
        (dict(K_sigma=[1.0, 2.0, 3.0]), GainError, "shape"),
        (dict(K_sigma=[[1.0, 2.0], [2.0, 1.0]]), GainError, "positive definite"),
        (dict(K_sigma=[[1.0, 0.5], [0.0, 1.0]]), GainError, "symmetric"),
        (dict(Ks=[-1.0, 1.0]), GainError, "positive definite"),
        (dict(K_x=np.ones((2, 2))), GainError, "shape"),
        (dict(Gamma=[0.0]), GainError, "Gamma"),
        (dict(lower=[5.0], upper=[5.0]), BoundsError, "theta_min < theta_max"),
        (dict(lower=[6.0], upper=[2.0]), BoundsError, "theta_min < theta_max"),
        (dict(theta0=[20.0]), BoundsError, "Omega_theta"),
        (dict(bogus=1.0), GainError, "unknown gain keyword"),
        (dict(omega_sigma=-1.0), GainError, "omega_sigma"),
    ],
)
def test_bad_gains_raise_named_errors(scara, kw, err, match):
    with pytest.raises(err, match=match):
        make_controller("DCARC", scara, chapter7_trajectory(), **kw)


def test_parts_not_in_a_preset_are_refused(scara):
    traj = chapter7_trajectory()
    with pytest.raises(GainError, match="no robust term"):
        make_controller("SLAC", scara, traj, Ks=[1.0, 1.0])
    with pytest.raises(GainError, match="uses no model"):
        make_controller("NPID(I)", scara, traj, Gamma=1.0)
    with pytest.raises(GainError, match="K_x"):
        make_controller("ASMC", scara, traj, K_x=np.zeros((2, 4)))


def test_bad_trajectory_and_state(scara):
    def wrong(t):
        return np.zeros(3), np.zeros(3), np.zeros(3)

    with pytest.raises(TrajectoryError):
        make_controller("DCARC", scara, wrong)
    c = make_controller("DCARC", scara, chapter7_trajectory())
    c.reset(0.0, np.zeros(2), np.zeros(2))
    with pytest.raises(NonFiniteError):
        c.step(0.001, np.array([np.nan, 0.0]), np.zeros(2))
