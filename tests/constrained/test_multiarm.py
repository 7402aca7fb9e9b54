"""§8.2: the multi-arm model (8.73)-(8.85): grasp matrices, kinematics, dynamics, the regressor."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.multiarm import MultiArmSystem, grasp_matrices
from arc_pin.errors import ParameterError, ShapeError
from arc_pin.experiments import sec_8_2

from ._two_arms import M0, TH1, TH2, consistent_state, two_arm_system


@pytest.fixture(scope="module")
def system():
    return two_arm_system()


@pytest.mark.parametrize("k", [2, 3])
def test_grasp_matrices(k):
    A, Ap, W = grasp_matrices(k, 2)
    np.testing.assert_allclose(Ap @ A, np.eye(2), atol=1e-14)  # A^+ A = I (8.70)
    np.testing.assert_allclose(A.T @ W, 0.0, atol=1e-14)  # A^T W = 0 (8.72)
    np.testing.assert_allclose(W.T @ W, np.eye(2 * (k - 1)), atol=1e-14)


def test_regressor_is_exact_and_skew(system):
    q, dq, s = consistent_state(system)
    rng = np.random.default_rng(1)
    dqr, ddqr = rng.normal(size=4), rng.normal(size=4)
    f0, Y = system.joint_regressor(s, dqr, ddqr)
    M, C, G = system.dynamics(s)
    theta = np.concatenate((TH1, TH2, [M0]))
    np.testing.assert_allclose(f0 + Y @ theta, M @ ddqr + C @ dqr + G, atol=1e-10)
    # Property 5 (8.77): M' - 2C skew, M' by a central difference along dq
    h = 1e-6
    Mp = system.dynamics(system.evaluate(q + h * dq, dq))[0]
    Mm = system.dynamics(system.evaluate(q - h * dq, dq))[0]
    N = (Mp - Mm) / (2 * h) - 2 * C
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7)


def test_reproduce_quick(tmp_path):
    rep = sec_8_2.reproduce(tmp_path, quick=True, progress=False)
    assert rep.name == "sec-8.2" and set(rep.results) == {"ARC", "DRC"}
    assert set(rep.data["checks"]) == {
        "torque_finite",
        "arc_internal_force_error_decays",
        "arc_final_errors_below_drc",
    }
    assert rep.data["checks"]["torque_finite"] is True
    # the decay of the initial 14 N internal-force error is judged on the short run ...
    assert rep.data["checks"]["arc_internal_force_error_decays"] is True
    # ... the final-accuracy comparison with DRC is not (it needs the 4 s horizon)
    assert rep.data["checks"]["arc_final_errors_below_drc"] is None
    assert rep.data["check_status"] == {
        "torque_finite": "pass",
        "arc_internal_force_error_decays": "pass",
        "arc_final_errors_below_drc": "n/a",
    }
    assert "arc_final_errors_below_drc=n/a" in rep.text and "claim needs the full horizon 4 s" in rep.text
    assert len(rep.figures) == 2 and all(p.exists() for p in rep.figures)


def test_bad_bases_and_masses_are_named(system):
    with pytest.raises(ShapeError):
        MultiArmSystem(system.robots, [[0.0, 0.0]], 1.0)
    with pytest.raises(ParameterError):
        MultiArmSystem(system.robots, sec_8_2.BASES, -1.0)
    with pytest.raises(ShapeError):
        grasp_matrices(1, 2)


def test_arm_slices_split_a_stacked_vector(system):
    v = np.arange(4.0)
    assert [v[system.arm_slice(i)].tolist() for i in range(2)] == [[0.0, 1.0], [2.0, 3.0]]
    assert [b.tolist() for b in system.split(v)] == [[0.0, 1.0], [2.0, 3.0]]
