"""§8.2: the multi-arm model (8.73)-(8.85), the grasp plant and the coordinated ARC law."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.coordinated import CoordinatedARC
from arc_pin.constrained.model import robot_with_parameters
from arc_pin.constrained.multiarm import MultiArmSystem, grasp_matrices
from arc_pin.constrained.multiarm_plant import MultiArmPlant
from arc_pin.errors import GainError, NonFiniteError, NotResetError, ShapeError
from arc_pin.experiments import sec_8_2
from arc_pin.parameters import make_parameter_space
from arc_pin.protocols import Measurement
from arc_pin.robot import load_robot

TH1, TH2, M0 = np.array(sec_8_2.THETA_ARM1), np.array(sec_8_2.THETA_ARM2), 2.0


@pytest.fixture(scope="module")
def system():
    robot = load_robot("ucb_nsk_scara")
    sp = make_parameter_space(robot, "scara_p", include_friction=False)
    arms = [robot_with_parameters(robot, sp, TH1), robot_with_parameters(robot, sp, TH2)]
    return MultiArmSystem(arms, sec_8_2.BASES, M0, [sp, sp])


def consistent_state(sy, rate=(0.1, -0.2)):
    q = sy.configuration(np.array([0.41, 0.29]), np.array(sec_8_2.Q_GUESS))
    s = sy.evaluate(q, np.zeros(sy.ns))
    dq = s.Jq_inv @ np.concatenate((np.zeros(sy.m), rate))  # D dq = 0: grasps move together
    return q, dq, sy.evaluate(q, dq)


@pytest.mark.parametrize("k", [2, 3])
def test_grasp_matrices(k):
    A, Ap, W = grasp_matrices(k, 2)
    np.testing.assert_allclose(Ap @ A, np.eye(2), atol=1e-14)  # A^+ A = I (8.70)
    np.testing.assert_allclose(A.T @ W, 0.0, atol=1e-14)  # A^T W = 0 (8.72)
    np.testing.assert_allclose(W.T @ W, np.eye(2 * (k - 1)), atol=1e-14)


def test_plant_satisfies_transformed_model(system):
    """KKT plant (separate object) vs the joint-space model (8.76): M q'' + C q' + G + D^T f_int = u."""
    q, dq, s = consistent_state(system)
    np.testing.assert_allclose(s.D @ dq, 0.0, atol=1e-14)
    plant = MultiArmPlant(system)
    u = np.array([1.0, -0.5, 2.0, 0.3])
    ev = plant.evaluate(q, dq, system.A_pinv @ s.x_e, s.J @ dq, u)
    M, C, G = system.dynamics(s)
    f_int = system.W.T @ ev["f_e"]
    np.testing.assert_allclose(M @ ev["ddq"] + C @ dq + G + s.D.T @ f_int, u, atol=1e-10)
    # the object obeys Newton: m0 x'' = f_e1 + f_e2 (no gravity in the horizontal plane)
    np.testing.assert_allclose(M0 * ev["ddx"], system.A.T @ ev["f_e"], atol=1e-10)
    # and f_e = A^{+T} F + W f_int (8.71)
    F = system.A.T @ ev["f_e"]
    np.testing.assert_allclose(system.A_pinv.T @ F + system.W @ f_int, ev["f_e"], atol=1e-10)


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


def test_grasps_stay_closed_and_errors_decrease():
    res = sec_8_2.run("ARC", 0.5)
    assert res.internal["grasp_gap"].max() < 1e-6
    e_p = np.linalg.norm(res.internal["e_p"], axis=1)
    e_f = np.linalg.norm(res.internal["e_f"], axis=1)
    assert e_p[-50:].max() < 0.05 * e_p[0]
    assert e_f[-50:].max() < 0.1 * e_f[0]
    assert np.all(np.isfinite(res.u))


def test_named_errors(system):
    plant, ctrl, q0 = sec_8_2.setup("ARC")
    kw = dict(compensator=ctrl.comp, theta0=sec_8_2.THETA0, lower=sec_8_2.LOWER, upper=sec_8_2.UPPER)
    with pytest.raises(GainError):
        CoordinatedARC(ctrl.system, ctrl.trajectory, **kw, C_f=0.5)  # C_f A_f + D_f != K_f
    with pytest.raises(ShapeError):
        CoordinatedARC(ctrl.system, ctrl.trajectory, **{**kw, "lower": (0.0,) * 6, "upper": (1.0,) * 6})
    with pytest.raises(NotResetError):
        ctrl.step(0.0, Measurement(q0, np.zeros(4), np.zeros(2)))
    ctrl.reset(0.0, Measurement(q0, np.zeros(4), np.zeros(2)))
    with pytest.raises(NonFiniteError):
        ctrl.step(0.0, Measurement(q0, np.zeros(4), np.array([np.nan, 0.0])))
    with pytest.raises(ShapeError):
        MultiArmSystem(system.robots, [[0.0, 0.0]], 1.0)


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
