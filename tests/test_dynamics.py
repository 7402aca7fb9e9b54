"""Regressor identities: Slotine–Li form vs crba + computeCoriolisMatrix + gravity, rnea, skew-symmetry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.dynamics import (
    SlotineLiRegressor,
    clear_cache,
    coriolis_matrix,
    dynamic_parameters,
    full_regressor,
    gravity,
    mass_matrix,
    n_phi,
    slotine_li_regressor,
)

ROBOTS = ("scara", "ur5", "panda")


@pytest.fixture(params=ROBOTS)
def arm(request):
    """Each reference robot with a payload, armature and friction (so every term is exercised)."""
    base = request.getfixturevalue(request.param)
    robot = base.with_payload_mass(0.7)
    m = robot.model
    rng = np.random.default_rng(3)
    m.armature[:] = rng.uniform(0.01, 0.3, m.nv) if request.param != "scara" else m.armature
    m.damping[:] = rng.uniform(0.1, 1.0, m.nv)
    m.friction[:] = rng.uniform(0.1, 2.0, m.nv)
    return robot


def _state(model, rng):
    q = pin.randomConfiguration(model)
    dq, dqr, ddqr = rng.standard_normal((3, model.nv))
    return q, dq, dqr, ddqr


def _rb_phi(model):
    return dynamic_parameters(model)[: 10 * (model.njoints - 1)]


def test_standard_regressor_identity_against_rnea(arm, rng):
    m = arm.model
    d = m.createData()
    pi = _rb_phi(m)
    for _ in range(5):
        q, dq, _, ddq = _state(m, rng)
        Y = pin.computeJointTorqueRegressor(m, d, q, dq, ddq)
        # Pinocchio's rnea adds armature * a, its regressor does not
        np.testing.assert_allclose(Y @ pi + m.armature * ddq, pin.rnea(m, d, q, dq, ddq), atol=1e-10)


def test_slotine_li_against_crba_coriolis_gravity(arm, rng):
    m = arm.model
    d = m.createData()
    pi = _rb_phi(m)
    for _ in range(8):
        q, dq, dqr, ddqr = _state(m, rng)
        M = mass_matrix(m, d, q) - np.diag(m.armature)  # crba includes the armature
        C = coriolis_matrix(m, d, q, dq)
        G = gravity(m, d, q)
        Y = slotine_li_regressor(m, d, q, dq, dqr, ddqr)
        assert Y.shape == (m.nv, 10 * (m.njoints - 1))
        np.testing.assert_allclose(Y @ pi, M @ ddqr + C @ dqr + G, atol=1e-10)


def test_slotine_li_reduces_to_standard_regressor_when_reference_is_actual(arm, rng):
    m = arm.model
    d = m.createData()
    for _ in range(5):
        q, dq, _, ddq = _state(m, rng)
        Ysl = slotine_li_regressor(m, d, q, dq, dq, ddq)
        Y = pin.computeJointTorqueRegressor(m, d, q, dq, ddq)
        np.testing.assert_allclose(Ysl, Y, atol=1e-11)
        # dqr given as the same object takes the one-call path: equal bit for bit to the polarization
        two_calls = slotine_li_regressor(m, d, q, dq, dq.copy(), ddq).copy()
        np.testing.assert_array_equal(slotine_li_regressor(m, d, q, dq, dq, ddq), two_calls)
        np.testing.assert_array_equal(SlotineLiRegressor(m)(q, dq, dq, ddq), two_calls)


def test_pinocchio_coriolis_bilinear_map_is_symmetric(arm, rng):
    """The identity the two-call derivation rests on: C(q, v) w = C(q, w) v (Christoffel form)."""
    m = arm.model
    d = m.createData()
    for _ in range(5):
        q, v, w, _ = _state(m, rng)
        np.testing.assert_allclose(
            coriolis_matrix(m, d, q, v) @ w, coriolis_matrix(m, d, q, w) @ v, atol=1e-10
        )


def test_mdot_minus_2c_is_skew_by_central_differences(arm, rng):
    m = arm.model
    d = m.createData()
    h = 1e-6
    for _ in range(3):
        q, dq, _, _ = _state(m, rng)
        Mp = mass_matrix(m, d, pin.integrate(m, q, h * dq))
        Mm = mass_matrix(m, d, pin.integrate(m, q, -h * dq))
        Mdot = (Mp - Mm) / (2 * h)
        N = Mdot - 2 * coriolis_matrix(m, d, q, dq)
        scale = max(1.0, np.abs(Mdot).max())
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6 * scale)
        # and the Christoffel property Mdot = C + C^T
        C = coriolis_matrix(m, d, q, dq)
        np.testing.assert_allclose(Mdot, C + C.T, atol=1e-6 * scale)


def test_full_regressor_armature_and_friction_columns(arm, rng):
    m = arm.model
    d = m.createData()
    phi = dynamic_parameters(m)
    assert phi.shape == (n_phi(m),)
    k = 10 * (m.njoints - 1)
    nv = m.nv
    for _ in range(4):
        q, dq, dqr, ddqr = _state(m, rng)
        W = full_regressor(m, d, q, dq, dqr, ddqr)
        np.testing.assert_array_equal(W[:, k : k + nv], np.diag(ddqr))
        # friction at the reference velocity (the law's model, parameters.map_columns)
        np.testing.assert_array_equal(W[:, k + nv : k + 2 * nv], np.diag(dqr))
        np.testing.assert_array_equal(W[:, k + 2 * nv :], np.diag(np.sign(dqr)))
        M = mass_matrix(m, d, q)  # armature included
        expected = (
            M @ ddqr
            + coriolis_matrix(m, d, q, dq) @ dqr
            + gravity(m, d, q)
            + m.damping * dqr
            + m.friction * np.sign(dqr)
        )
        np.testing.assert_allclose(W @ phi, expected, atol=1e-10)
        # with the actual velocity as reference, W phi is rnea (armature included) + friction
        W2 = full_regressor(m, d, q, dq, dq, ddqr, out=W)
        assert W2 is W
        np.testing.assert_allclose(
            W @ phi, pin.rnea(m, d, q, dq, ddqr) + m.damping * dq + m.friction * np.sign(dq), atol=1e-10
        )


def test_scara_coriolis_matches_7_80(scara, rng):
    """C(q, dq) of (7.80): [[-p3 dq2 s2, -p3 (dq1 + dq2) s2], [p3 dq1 s2, 0]], G = 0."""
    for mp in (0.0, 1.0, 9.0):
        m = scara.with_payload_mass(mp).model
        d = m.createData()
        p3 = 0.17285 + 0.0864 * mp
        for _ in range(4):
            q, dq, _, _ = _state(m, rng)
            s2 = np.sin(q[1])
            C = np.array([[-p3 * dq[1] * s2, -p3 * (dq[0] + dq[1]) * s2], [p3 * dq[0] * s2, 0.0]])
            np.testing.assert_allclose(coriolis_matrix(m, d, q, dq), C, atol=1e-12)
            np.testing.assert_allclose(gravity(m, d, q), 0.0, atol=1e-12)


def test_regressor_leaves_model_untouched_and_cache_follows_kinematics(ur5, rng):
    robot = ur5.copy()
    m = robot.model
    d = m.createData()
    g0 = np.array(m.gravity.vector)
    q, dq, dqr, ddqr = _state(m, rng)
    slotine_li_regressor(m, d, q, dq, dqr, ddqr)
    np.testing.assert_array_equal(m.gravity.vector, g0)
    # edit the kinematics in place: after clear_cache the regressor follows
    m.jointPlacements[3] = pin.SE3(np.eye(3), np.array([0.1, 0.2, 0.3]))
    clear_cache(m)
    pi = _rb_phi(m)
    M = mass_matrix(m, d, q) - np.diag(m.armature)
    expected = M @ ddqr + coriolis_matrix(m, d, q, dq) @ dqr + gravity(m, d, q)
    np.testing.assert_allclose(slotine_li_regressor(m, d, q, dq, dqr, ddqr) @ pi, expected, atol=1e-10)


def test_unchecked_path_equals_checked(panda, rng):
    m = panda.model
    d = m.createData()
    q, dq, dqr, ddqr = _state(m, rng)
    np.testing.assert_array_equal(
        slotine_li_regressor(m, d, q, dq, dqr, ddqr, check=False),
        slotine_li_regressor(m, d, list(q), list(dq), list(dqr), list(ddqr)),
    )


def test_benchmark_rows_have_the_registry_keys():
    from arc_pin.benchmarks.dynamics import run

    rows = run(quick=True, progress=False)
    names = {r["name"] for r in rows}
    assert {"pin.computeJointTorqueRegressor", "slotine_li_regressor"} <= names
    for r in rows:
        assert {"name", "robot", "us_p50", "us_p99", "ratio"} <= set(r)
        if not r.get("note", "").startswith("skipped"):
            assert np.isfinite(r["us_p50"]) and r["us_p50"] > 0
