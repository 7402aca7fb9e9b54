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
