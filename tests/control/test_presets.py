"""The ten presets on the bundled SCARA and the example-robot-data arms: contract suite and bad input."""

import numpy as np
import pytest

import arc_pin
from arc_pin.control.controller import ARCController
from arc_pin.control.presets import PARTS, PRESET_NAMES, make_controller
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import (
    ArcPinError,
    BoundsError,
    GainError,
    NonFiniteError,
    TrajectoryError,
    UnknownControllerError,
)
from arc_pin.simulation import simulate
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


@pytest.fixture(scope="module")
def scara():
    """The chapter-7 nominal SCARA (friction lumped into f~, as §7.4 does).

    With the bundled friction model the chapter-7 trajectory needs 40.0 N·m on joint 2 at the 10 kg
    bound against a 39.2 N·m limit, so make_controller refuses it (tested in test_feasibility.py).
    """
    return arc_pin.load_robot("ucb_nsk_scara", viscous=0, coulomb=0)


def _traj(robot, uncertain="payload"):
    if robot.name == "ucb_nsk_scara":
        return chapter7_trajectory()
    return exciting_trajectory(
        robot, space=uncertain, n_harmonics=3, base_freq_hz=0.3, position_fraction=0.4, seed=2
    )


@pytest.mark.parametrize("arm,uncertain", [("scara", "payload"), ("ur5", "payload"), ("panda", "links")])
@pytest.mark.parametrize("name", PRESET_NAMES)
def test_contract_every_preset_every_arm(request, arm, uncertain, name):
    robot = request.getfixturevalue(arm)
    plant = robot.with_payload_mass(1.5)
    traj = _traj(robot, uncertain)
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


def test_default_gains_keep_every_closed_loop_rate_below_the_sampling_limit(ur5):
    # independent of the rule's own sampling: M(q_d(t)) from crba on a finer grid than the rule uses
    import pinocchio as pin
    from scipy.linalg import solve_continuous_lyapunov

    traj = _traj(ur5)
    c = make_controller("DCARC", ur5, traj, "payload")
    hold = make_controller("DCRC(I)", ur5, traj, "payload")  # holds the box without adapting
    data = ur5.model.createData()
    fastest = {"DCARC": 0.0, "DCRC(I)": 0.0}
    for t in np.linspace(0.0, 10.0, 157):
        M = pin.crba(ur5.model, data, traj(t)[0])
        M = np.triu(M) + np.triu(M, 1).T
        for name, ctrl in (("DCARC", c), ("DCRC(I)", hold)):
            K = ctrl.K_sigma + ctrl.robust.Ks
            fastest[name] = max(fastest[name], np.linalg.eigvals(np.linalg.solve(M, K)).real.max())
    assert fastest["DCARC"] <= 0.2 / 1e-3 * 1.02  # 200 1/s at 1 ms (2 % for the finer grid)
    assert fastest["DCRC(I)"] <= 2 * np.pi / 20e-3 * 1.02  # omega_s / 20 = 314 1/s, the hold design's
    # K_sigma and K_s share one s.p.d. shape (100 : 60 on the SCARA's §7.4.2 ratio)
    np.testing.assert_allclose(60.0 * c.K_sigma, 100.0 * c.robust.Ks, rtol=1e-12)
    assert np.linalg.eigvalsh(c.K_sigma).min() > 0
    # K_x = B^T P with A^T P + P A = -Q solved by SciPy (not by the compensator's own method)
    Mg = c.K_sigma * 3.508 / 100.0
    Q = 1e5 / 3.508 * np.kron(np.eye(2), Mg)
    A = c.compensator.A_sigma
    P = solve_continuous_lyapunov(A.T, -Q)
    np.testing.assert_allclose(c.K_x, c.compensator.B_sigma.T @ P, rtol=1e-7, atol=1e-9)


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
        (dict(bogus=1.0), GainError, "unknown option.*valid options: omega_sigma"),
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


def test_velocity_cutoff_caps_the_default_rates(ur5):
    # the option used to be accepted and ignored; the rule must keep k λmax(M⁻¹ M_g) ≤ 2π f_c / 5
    import pinocchio as pin

    from arc_pin._checks import symmetric
    from arc_pin.experiments.run_arm import arm_trajectory

    traj = arm_trajectory(ur5)
    cap = 2 * np.pi * 5.0 / 5.0
    data = ur5.model.createData()

    def fastest(c):  # ASMC: K_sigma = 40 M_g / 3.508, the rule's rate k = 100 / 3.508 (robust term on)
        return max(
            2.5
            * np.linalg.eigvals(
                np.linalg.solve(symmetric(pin.crba(ur5.model, data, traj(t)[0])), c.K_sigma)
            ).real.max()
            for t in np.linspace(0.0, 10.0, 41)
        )

    assert fastest(make_controller("ASMC", ur5, traj)) > 2 * cap  # the cap binds on this arm
    assert fastest(make_controller("ASMC", ur5, traj, velocity_cutoff_hz=5.0)) <= cap * (1 + 1e-6)
