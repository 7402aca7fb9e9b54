"""Transformed constrained model (8.8)-(8.13): Properties 4-6 and the joint-space identity."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.constrained.model import ConstrainedModel, TaskSpace, friction_direction, robot_with_parameters
from arc_pin.constrained.surface import Circle, Plane
from arc_pin.errors import GainError, ShapeError
from arc_pin.parameters import make_parameter_space
from arc_pin.robots import load_robot

THETA = np.array([3.694, 0.353, 0.363])


@pytest.fixture(scope="module")
def scara():
    robot = load_robot("ucb_nsk_scara")
    space = make_parameter_space(robot, "scara_p", include_friction=False)
    return robot, space, robot_with_parameters(robot, space, THETA)


def _states(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = np.array([rng.uniform(-1.0, 1.0), rng.uniform(0.4, 2.6)])  # away from q2 = 0, pi
        yield rng, q, rng.normal(size=2)


@pytest.mark.parametrize("surface", [Circle([0.5, 0.0], 0.2), Plane([0.4, 0.1], [0.3, 1.0])])
def test_surface_derivatives_by_central_differences(surface):
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        x = surface.point(rng.uniform(-0.1, 0.1, size=1)) + rng.normal(scale=0.02, size=2)
        phi, D, Dh = surface.phi_terms(x)
        psi, Jp, Jph = surface.psi_terms(x)
        for i in range(2):
            e = np.zeros(2)
            e[i] = h
            p1, D1, _ = surface.phi_terms(x + e)
            p0, D0, _ = surface.phi_terms(x - e)
            assert (p1 - p0) / (2 * h) == pytest.approx(D[i], abs=1e-7)
            np.testing.assert_allclose((D1 - D0) / (2 * h), Dh[:, i], atol=1e-6)
            s1, J1, _ = surface.psi_terms(x + e)
            s0, J0, _ = surface.psi_terms(x - e)
            np.testing.assert_allclose((s1 - s0) / (2 * h), Jp[:, i], atol=1e-7)
            np.testing.assert_allclose((J1 - J0) / (2 * h), Jph[:, :, i], atol=1e-5)
        # r_p orthogonal to r_f (8.56) and the surface is a signed distance
        assert abs(D @ Jp[0]) < 1e-12
        assert np.linalg.norm(D) == pytest.approx(1.0)
    x = surface.point([0.05])
    assert surface.phi(x) == pytest.approx(0.0, abs=1e-14)
    assert surface.coordinates(x)[1] == pytest.approx(0.05)


def test_task_jacobian_time_derivative(scara):
    _, _, true = scara
    kin = TaskSpace(true, Circle([0.5, 0.0], 0.2))
    h = 1e-6
    for _, q, dq in _states(5):
        s = kin.evaluate(q, dq)
        Jq_p = kin.evaluate(q + h * dq, dq).Jq
        Jq_m = kin.evaluate(q - h * dq, dq).Jq
        np.testing.assert_allclose((Jq_p - Jq_m) / (2 * h), s.dJq, atol=1e-6)
        np.testing.assert_allclose(s.dr, s.Jq @ dq)


def test_property4_H_spd_for_small_Kf(scara):
    _, space, true = scara
    surf = Circle([0.5, 0.0], 0.2)
    for _, q, dq in _states(20, seed=2):
        Mr = ConstrainedModel(true, surf, space).task_dynamics(q, dq)[0]
        ev = np.linalg.eigvalsh(Mr)
        # App. 2: with lambda_max(K_f) <= 1/lambda_max(M_r) the first block (1 + G_f)/K_f dominates M11,
        # so H >= M_r > 0 (k'_r I <= H), for any G_f >= 0
        for G_f in (0.0, 0.5):
            cm = ConstrainedModel(true, surf, space, K_f=0.99 / ev.max(), G_f=G_f)
            H = cm.transformed(q, dq)[0]
            np.testing.assert_allclose(H, H.T, atol=1e-10)
            assert np.linalg.eigvalsh(H).min() >= ev.min() * (1 - 1e-9)
        # the section-8.1.3 value K_f = 0.02 also gives an s.p.d. H on this workspace
        H_sim = ConstrainedModel(true, surf, space, K_f=0.02).transformed(q, dq)[0]
        assert np.linalg.eigvalsh(H_sim).min() > 0


def test_property5_Hdot_minus_2Ch_skew(scara):
    _, space, true = scara
    cm = ConstrainedModel(true, Circle([0.5, 0.0], 0.2), space, K_f=0.02, G_f=0.3)
    h = 1e-6
    for _, q, dq in _states(10, seed=3):
        Ch = cm.transformed(q, dq)[1]
        dH = (cm.transformed(q + h * dq, dq)[0] - cm.transformed(q - h * dq, dq)[0]) / (2 * h)
        N = dH - 2 * Ch
        scale = max(1.0, np.abs(dH).max())
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6 * scale)


def test_transform_reproduces_joint_dynamics(scara):
    _, space, true = scara
    cm = ConstrainedModel(true, Circle([0.5, 0.0], 0.2), space)
    m, d = true.model, true.model.createData()
    for rng, q, dq in _states(10, seed=4):
        ddq = rng.normal(size=2)
        s = cm.kin.evaluate(q, dq)
        Mr, Cr, Gr = cm.task_dynamics(q, dq)
        ddr = s.Jq @ ddq + s.dJq @ dq
        lhs = s.Jq.T @ (Mr @ ddr + Cr @ s.dr + Gr)
        np.testing.assert_allclose(lhs, pin.rnea(m, d, q, dq, ddq), atol=1e-9)


@pytest.mark.parametrize("surface", [Circle([0.5, 0.0], 0.2), Plane([0.4, 0.2], [0.2, 1.0])])
def test_property6_regressor_identity(scara, surface):
    _, space, true = scara
    G_f, K_f, mu = 0.4, 0.05, 0.25
    cm_true = ConstrainedModel(true, surface, space, K_f=K_f, G_f=G_f)
    robot = scara[0]
    cm_nom = ConstrainedModel(robot, surface, space, K_f=K_f, G_f=G_f)  # other inertias, same kinematics
    for rng, q, dq in _states(10, seed=5):
        z_r, z_v, lam = rng.normal(size=2), rng.normal(size=2), np.array([rng.uniform(-30, 0)])
        s = cm_true.kin.evaluate(q, dq)
        H, Ch, G, _, Bpm = cm_true.transformed(q, dq)
        B = mu * cm_true.friction_column(s)
        lhs = H @ z_v + Ch @ z_r + G + (B + Bpm) @ lam
        fc, Yc = cm_nom.regressor(q, dq, z_r, z_v, lam)
        np.testing.assert_allclose(fc + Yc @ np.r_[THETA, mu], lhs, rtol=1e-10, atol=1e-10)


def test_friction_direction():
    v = np.array([0.3, -0.4])
    np.testing.assert_allclose(friction_direction(v), v / 0.5)
    np.testing.assert_allclose(friction_direction(np.zeros(2)), 0.0)
    assert np.linalg.norm(friction_direction(v, 1e-3)) == pytest.approx(1.0)
    assert np.linalg.norm(friction_direction(1e-5 * v, 1e-3)) < 0.01


def test_named_errors(scara):
    robot, space, _ = scara
    with pytest.raises(GainError):
        ConstrainedModel(robot, Circle([0.5, 0.0], 0.2), space, K_f=0.0)
    with pytest.raises(GainError):
        ConstrainedModel(robot, Circle([0.5, 0.0], 0.2), space, G_f=-1.0)
    with pytest.raises(ShapeError):
        TaskSpace(robot, Plane([0, 0, 0], [0, 0, 1]))  # 3-D surface for a 2-DOF arm
