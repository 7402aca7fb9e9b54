"""The one RK4 step and the ⊕ of arm states: order, exactness, manifold addition."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.simulation.integrators import arm_state_add, euler, is_vector_space, rk4, rk4_second_order


def test_rk4_is_exact_for_quartic_solutions():
    # x' = 4 t^3 + 3 t^2 has x(t) = t^4 + t^3: RK4 (Simpson's rule for f(t)) integrates it exactly
    f = lambda t, x: np.array([4 * t**3 + 3 * t**2])  # noqa: E731
    x, t, h = np.zeros(1), 0.0, 0.25
    for _ in range(8):
        x, t = rk4(f, t, x, h), t + h
    np.testing.assert_allclose(x, [t**4 + t**3], rtol=1e-14)


def test_rk4_is_fourth_order_and_euler_first_order():
    """Global error of x' = -x + sin(t) on [0, 1] shrinks by 2^4 (RK4) and 2^1 (Euler) per halving."""
    f = lambda t, x: -x + np.sin(t)  # noqa: E731
    exact = lambda t: 0.5 * (np.sin(t) - np.cos(t)) + 1.5 * np.exp(-t)  # x(0) = 1  # noqa: E731

    def error(method, n):
        x, h = np.array([1.0]), 1.0 / n
        for k in range(n):
            x = method(f, k * h, x, h)
        return abs(x[0] - exact(1.0))

    for method, order in ((rk4, 4), (euler, 1)):
        ratio = error(method, 20) / error(method, 40)
        assert 2**order * 0.8 < ratio < 2**order * 1.25, (method.__name__, ratio)


def test_rk4_uses_the_given_addition():
    """On the circle x ⊕ δ = (x + δ) mod 2π, RK4 of x' = 1 wraps exactly where plain RK4 does not."""
    wrap = lambda x, d: np.mod(x + d, 2 * np.pi)  # noqa: E731
    x = rk4(lambda t, x: np.ones(1), 0.0, np.array([6.0]), 1.0, wrap)
    np.testing.assert_allclose(x, [7.0 - 2 * np.pi], rtol=1e-15)


def _free_flyer_arm():
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    j2 = model.addJoint(j, pin.JointModelRZ(), pin.SE3.Random(), "elbow")
    model.appendBodyToJoint(j2, pin.Inertia.Random(), pin.SE3.Identity())
    return model


def test_arm_state_add_on_a_vector_space_is_plain_addition():
    model = pin.buildSampleModelManipulator()
    assert is_vector_space(model)
    add = arm_state_add(model)
    rng = np.random.default_rng(0)
    x, d = rng.normal(size=2 * model.nv), rng.normal(size=2 * model.nv)
    np.testing.assert_array_equal(add(x, d), x + d)
    np.testing.assert_allclose(
        pin.integrate(model, x[: model.nq], d[: model.nv]), x[: model.nq] + d[: model.nv]
    )


def test_arm_state_add_on_a_manifold_is_pin_integrate():
    model = _free_flyer_arm()
    assert not is_vector_space(model)
    add = arm_state_add(model)
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    rng = np.random.default_rng(1)
    v, dq, dv = rng.normal(size=model.nv), rng.normal(size=model.nv), rng.normal(size=model.nv)
    y = add(np.concatenate((q, v)), np.concatenate((dq, dv)))
    np.testing.assert_allclose(y[: model.nq], pin.integrate(model, q, dq), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(y[model.nq :], v + dv)
    # the quaternion stays a unit quaternion
    assert abs(np.linalg.norm(y[3:7]) - 1.0) < 1e-12


def test_arm_state_add_stacks_arms_and_extra_coordinates():
    """[q_a; q_b; p; v_a; v_b; ṗ] with one manifold arm, one vector-space arm and 2 extra coordinates."""
    a, b = _free_flyer_arm(), pin.buildSampleModelManipulator()
    add = arm_state_add([a, b], n_extra=2)
    qa = pin.randomConfiguration(a, -np.ones(a.nq), np.ones(a.nq))
    rng = np.random.default_rng(2)
    qb, p = rng.normal(size=b.nq), rng.normal(size=2)
    nv = a.nv + b.nv + 2
    v, d = rng.normal(size=nv), rng.normal(size=2 * nv)
    y = add(np.concatenate((qa, qb, p, v)), d)
    np.testing.assert_allclose(y[: a.nq], pin.integrate(a, qa, d[: a.nv]), atol=1e-15)
    np.testing.assert_array_equal(y[a.nq : a.nq + b.nq], qb + d[a.nv : a.nv + b.nv])
    np.testing.assert_array_equal(y[a.nq + b.nq : a.nq + b.nq + 2], p + d[a.nv + b.nv : nv])
    np.testing.assert_array_equal(y[a.nq + b.nq + 2 :], v + d[nv:])


@pytest.mark.parametrize("free", [False, True])
def test_rk4_second_order_is_rk4_on_the_stacked_state(free):
    """rk4_second_order on (q, v) is rk4 on x = [q; v] bit for bit, on R^n and through pin.integrate."""
    model = pin.buildSampleModelHumanoidRandom() if free else pin.buildSampleModelManipulator()
    data = model.createData()
    rng = np.random.default_rng(7)
    q, v, tau = pin.randomConfiguration(model), rng.normal(size=model.nv), rng.normal(size=model.nv)

    def acc(t, qq, vv):
        return pin.aba(model, data, qq, vv, tau * np.cos(t))

    nq = model.nq

    def f(t, x):
        return np.concatenate((x[nq:], acc(t, x[:nq], x[nq:])))

    x = rk4(f, 0.3, np.concatenate((q, v)), 1e-3, arm_state_add(model))
    add = None if is_vector_space(model) else (lambda a, b: pin.integrate(model, a, b))
    q1, v1 = rk4_second_order(acc, 0.3, q, v, 1e-3, add)
    assert is_vector_space(model) is not free
    np.testing.assert_array_equal(q1, x[:nq])
    np.testing.assert_array_equal(v1, x[nq:])
