"""The default-gain rule (gain inertia): each of its four requirements, checked by an independent oracle."""

import numpy as np
import pinocchio as pin
import pytest

import arc_pin
from arc_pin.control.defaults import gain_inertia, mean_inertia
from arc_pin.experiments.run_arm import arm_setup
from arc_pin.parameters import make_parameter_space

RATE, KP = 160.0 / 3.508, 40.0  # DCARC: (K_sigma + K_s) per unit inertia [1/s]; k_p = 2 omega_sigma


@pytest.fixture(scope="module")
def ur3_case():
    robot = arc_pin.load_robot("ur3")
    traj, bound = arm_setup(robot)
    space = make_parameter_space(robot, "payload", lower=0.0, upper=bound, nominal=0.0)
    return robot, traj, space


def _mass_matrix_by_rnea(model, q):
    """M(q) column by column from inverse dynamics (not crba): M e_j = rnea(q, 0, e_j) - rnea(q, 0, 0)."""
    data = model.createData()
    z = np.zeros(model.nv)
    g = pin.rnea(model, data, q, z, z)
    return np.stack([pin.rnea(model, data, q, z, np.eye(model.nv)[j]) - g for j in range(model.nv)], axis=1)


def test_mean_inertia_is_the_mean_of_the_mass_matrix_along_the_trajectory(ur3_case):
    robot, traj, _ = ur3_case
    ts = np.linspace(0.0, 10.0, 41)
    oracle = np.mean([_mass_matrix_by_rnea(robot.model, traj(t)[0]) for t in ts], axis=0)
    np.testing.assert_allclose(mean_inertia(robot, traj), oracle, rtol=1e-9, atol=1e-12)


def test_light_wrists_get_the_stiffness_the_payload_mismatch_asks_within_the_sampling_limit(ur3_case):
    robot, traj, space = ur3_case
    gi = gain_inertia(robot, traj, space, rate=RATE, kp=KP)
    heavy = robot.with_payload_mass(float(space.upper[0]))
    # mismatch stiffness by central differences of rnea at the heavy vertex (not the analytic derivatives)
    data, h, s = heavy.model.createData(), 1e-6, np.zeros(robot.nv)
    for t in np.linspace(0.0, 10.0, 41):
        q, dq, ddq = traj(t)
        cols = [
            (
                pin.rnea(heavy.model, data, q + h * e, dq, ddq)
                - pin.rnea(heavy.model, data, q - h * e, dq, ddq)
            )
            / (2 * h)
            for e in np.eye(robot.nv)
        ]
        s = np.maximum(s, np.abs(np.stack(cols, axis=1)).sum(axis=1))
    np.testing.assert_allclose(gi.stiffness_needed, 2.0 * s, rtol=1e-5)
    wrists = [3, 4]  # wrist 1 and 2 (wrist 3 turns about the tool axis: little payload torque)
    assert np.all(gi.delta[wrists] > 0)  # the mean inertia alone is too light for the payload
    assert np.all(gi.stiffness >= 0.999 * gi.stiffness_needed) or gi.notes
    # sampling: the fastest rate on a finer grid than the rule's own, by eigenvalues of M^-1 K
    data0 = robot.model.createData()
    fastest = 0.0
    for t in np.linspace(0.0, 10.0, 157):
        M = pin.crba(robot.model, data0, traj(t)[0])
        M = np.triu(M) + np.triu(M, 1).T
        fastest = max(fastest, RATE * np.linalg.eigvals(np.linalg.solve(M, gi.M)).real.max())
    assert fastest <= 200.0 * 1.02


def test_velocity_filter_and_effort_headroom_cap_the_rule(ur3_case):
    robot, traj, space = ur3_case
    slow = gain_inertia(robot, traj, space, rate=RATE, kp=KP, velocity_cutoff_hz=10.0)
    assert slow.rate_limit == pytest.approx(2 * np.pi * 10.0 / 5.0)
    assert slow.fastest_rate <= slow.rate_limit * (1 + 1e-9) and slow.notes
    tight = gain_inertia(robot, traj, space, rate=RATE, kp=KP, headroom=np.full(robot.nv, 1e-6))
    np.testing.assert_array_equal(tight.delta, 0.0)  # no headroom: nothing added to the mean inertia
    assert any("effort headroom" in n for n in tight.notes)


# --- the non-adaptive laws (DCRC(I)): hold_design -----------------------------------------------------
@pytest.fixture(scope="module")
def ur3_hold(ur3_case):
    from arc_pin.control.defaults import hold_design

    robot, traj, space = ur3_case
    design, gi = hold_design(
        robot,
        traj,
        space,
        lambda kp: gain_inertia(robot, traj, space, rate=RATE, kp=kp),
        rate=RATE,
        theta_tilde=[float(space.upper[0])],
    )
    return design, gi


def test_hold_residual_equals_an_independent_quasi_static_oracle(ur3_case, ur3_hold):
    # e = K_I^-1 d'(t): K_I from SciPy's Lyapunov solver on a hand-built A_sigma, d' from rnea differences
    from scipy.linalg import solve_continuous_lyapunov

    robot, traj, space = ur3_case
    design, gi = ur3_hold
    n, w, Mg = robot.nv, design.omega, design.M
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(w**2), -np.diag(2 * w)]])
    P = solve_continuous_lyapunov(A.T, -(1e5 / 3.508) * np.kron(np.eye(2), Mg))
    KI = RATE * Mg @ np.diag(w**2) + P[n:, :n]
    heavy = robot.with_payload_mass(1.0)
    d0, d1 = robot.model.createData(), heavy.model.createData()

    def d(t):
        return pin.rnea(heavy.model, d1, *traj(t)) - pin.rnea(robot.model, d0, *traj(t))

    h = 1e-3
    dd = np.array([(d(t + h) - d(t - h)) / (2 * h) for t in np.linspace(h, 10.0 - h, 201)])
    oracle = np.abs(np.linalg.solve(KI, dd.T)).max(axis=1) * float(space.upper[0])
    np.testing.assert_allclose(design.residual, oracle, rtol=1e-6, atol=1e-12)


def test_hold_design_lowers_the_residual_within_the_sampling_and_damping_limits(ur3_case, ur3_hold):
    robot, traj, _ = ur3_case
    design, gi = ur3_hold
    assert design.rate_limit == pytest.approx(2 * np.pi / 20e-3)  # omega_s / 20 at 1 kHz: 314 1/s
    assert design.residual.sum() < 0.5 * design.residual_default  # the UR3 needs it: 0.106 rad at 5 kg
    assert design.scale >= 1.0 and np.all(design.omega >= 20.0)
    assert np.all(design.omega <= design.rate_limit / 4)
    assert design.damping >= design.damping_floor - 1e-3
    # step 3 only raises diagonal entries of c M_g: the off-diagonal couplings stay, M_g stays s.p.d.
    off = ~np.eye(robot.nv, dtype=bool)
    np.testing.assert_array_equal(design.M[off], (design.scale * gi.M)[off])
    assert np.all(np.diag(design.M) >= np.diag(design.scale * gi.M)) and np.linalg.eigvalsh(design.M)[0] > 0
    # sampling: k max_t lambda_max(M^-1 M_g) on a finer grid than the rule's own
    data0 = robot.model.createData()
    fastest = 0.0
    for t in np.linspace(0.0, 10.0, 157):
        M = pin.crba(robot.model, data0, traj(t)[0])
        M = np.triu(M) + np.triu(M, 1).T
        fastest = max(fastest, RATE * np.linalg.eigvals(np.linalg.solve(M, design.M)).real.max())
    assert fastest <= design.rate_limit * 1.02


def test_sampled_loop_poles_equal_scipys_zoh_discretization():
    # the sampled loop of a 2-joint plant, discretized by scipy.signal.cont2discrete (an independent ZOH)
    from scipy.signal import cont2discrete

    from arc_pin.control.defaults import integrator_loop, sampled_loop_poles, zoh_samples

    rng = np.random.default_rng(3)
    A0 = rng.normal(size=(2, 2))
    M = A0 @ A0.T + np.eye(2)
    S, D = np.array([[-3.0, 1.0], [0.5, 2.0]]), np.diag([0.4, 0.1])
    K, KP, KI = integrator_loop(M, 45.6, np.array([20.0, 35.0]), 1e5 / 3.508)
    dt = 1e-3
    Mi, Z, eye = np.linalg.inv(M), np.zeros((2, 2)), np.eye(2)
    A = np.block([[Z, eye, Z], [Z, Z, eye], [Z, -Mi @ S, -Mi @ D]])
    Phi, Gam, *_ = cont2discrete((A, np.vstack([Z, Z, Mi]), np.eye(6), np.zeros((6, 2))), dt, method="zoh")
    s = np.log(np.linalg.eigvals(Phi - Gam @ np.hstack([KI, KP, K])).astype(complex)) / dt
    zeta, fast = sampled_loop_poles(zoh_samples([(M, S, D)], dt), K, KP, KI, dt)
    assert zeta == pytest.approx(float((-s.real / np.abs(s)).min()), rel=1e-9)
    assert fast == pytest.approx(float(np.abs(s).max()), rel=1e-9)
    # and the sampled loop tends to the continuous one, M ë + (K + D) ė + (K_P + S) e + K_I ∫e = 0
    Ac = np.block([[Z, eye, Z], [Z, Z, eye], [-Mi @ KI, -Mi @ (KP + S), -Mi @ (K + D)]])
    ev = np.linalg.eigvals(Ac)
    zc, fc = float((-ev.real / np.abs(ev)).min()), float(np.abs(ev).max())
    z6, f6 = sampled_loop_poles(zoh_samples([(M, S, D)], 1e-6), K, KP, KI, 1e-6)
    assert z6 == pytest.approx(zc, abs=1e-4) and f6 == pytest.approx(fc, rel=1e-4)
    assert fast > fc  # half a period of ZOH lag makes the sampled loop's fastest pole faster


def test_dcrc_i_takes_the_hold_design_and_explicit_gains_switch_it_off(ur3_case):
    from arc_pin.control.presets import make_controller

    robot, traj, space = ur3_case
    c = make_controller("DCRC(I)", robot, traj, space)
    kp, ki = np.diag(c.compensator.Dz), np.diag(c.compensator.Cz)
    np.testing.assert_allclose(ki, (kp / 2) ** 2, rtol=1e-12)  # critically damped corner per joint
    assert kp.max() > 40.0  # some corner raised above the 20 rad/s default
    a = make_controller("DCARC", robot, traj, space)  # adaptive: the common default corner
    np.testing.assert_array_equal(np.diag(a.compensator.Dz), 40.0)
    u = make_controller("DCRC(I)", robot, traj, space, omega_sigma=20.0)
    np.testing.assert_array_equal(np.diag(u.compensator.Dz), 40.0)
