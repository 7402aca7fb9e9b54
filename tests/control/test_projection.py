"""Smooth projection (3.54) and discontinuous projection (7.28): analytic properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.errors import BoundsError, ShapeError

finite = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
LO, UP, EPS = np.array([-3.0, -4.0, 10.0]), np.array([0.0, 0.0, 15.0]), np.array([1.0, 0.5, 2.0])
PI = SmoothProjection(LO, UP, EPS)


@settings(max_examples=200, deadline=None)
@given(st.lists(finite, min_size=3, max_size=3))
def test_range_and_identity(th):
    th = np.array(th)
    out = PI(th)
    assert np.all(out >= LO - EPS) and np.all(out <= UP + EPS)
    inside = (th >= LO) & (th <= UP)
    assert np.array_equal(out[inside], th[inside])
    # outside, the value moves towards the box but never crosses the nearest bound
    # (1 - exp(-u/eps) loses ~1e-16 absolute for tiny u; expm1 would be exact, see the report)
    tol = 1e-12
    assert np.all(out[th > UP] >= UP[th > UP]) and np.all(out[th > UP] <= th[th > UP] + tol)
    assert np.all(out[th < LO] <= LO[th < LO]) and np.all(out[th < LO] >= th[th < LO] - tol)


@settings(max_examples=200, deadline=None)
@given(finite, finite)
def test_nondecreasing(a, b):
    lo, hi = min(a, b), max(a, b)
    assert np.all(PI(np.full(3, lo)) <= PI(np.full(3, hi)) + 1e-15)


@pytest.mark.parametrize("corner", ["lower", "upper"])
def test_c1_at_corners(corner):
    c = LO if corner == "lower" else UP
    for h in (1e-4, 1e-6):
        left, right = PI(c - h), PI(c + h)
        assert np.allclose(PI(c), c)
        # one-sided difference quotients both tend to the slope 1
        assert np.allclose((PI(c) - left) / h, 1.0, atol=h / EPS.min() + 1e-8)
        assert np.allclose((right - PI(c)) / h, 1.0, atol=h / EPS.min() + 1e-8)
        assert np.allclose(PI.derivative(c - h), 1.0, atol=2 * h / EPS.min())
        assert np.allclose(PI.derivative(c + h), 1.0, atol=2 * h / EPS.min())


@settings(max_examples=100, deadline=None)
@given(st.lists(finite, min_size=3, max_size=3))
def test_derivatives_match_finite_differences(th):
    th = np.array(th)
    h = 1e-6
    # stay away from the corners, where the second derivative jumps
    if np.any(np.abs(th - LO) < 1e-3) or np.any(np.abs(th - UP) < 1e-3):
        return
    fd1 = (PI(th + h) - PI(th - h)) / (2 * h)
    assert np.allclose(PI.derivative(th, 1), fd1, atol=1e-6)
    fd2 = (PI.derivative(th + h) - PI.derivative(th - h)) / (2 * h)
    assert np.allclose(PI.derivative(th, 2), fd2, atol=1e-5)
    with pytest.raises(ValueError):
        PI.derivative(th, 3)


@settings(max_examples=100, deadline=None)
@given(st.lists(finite, min_size=3, max_size=3), st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3))
def test_lyapunov_nonnegative_and_gradient(th_hat, frac):
    th_hat = np.array(th_hat)
    theta = LO + np.array(frac) * (UP - LO)
    gamma = np.array([2.0, 0.5, 10.0])
    V = PI.lyapunov(th_hat, theta, gamma)
    assert V >= -1e-12
    h = 1e-5
    grad = np.array(
        [
            (PI.lyapunov(th_hat + h * e, theta, gamma) - PI.lyapunov(th_hat - h * e, theta, gamma)) / (2 * h)
            for e in np.eye(3)
        ]
    )
    assert np.allclose(grad, (PI(th_hat) - theta) / gamma, rtol=1e-5, atol=1e-5)
    assert PI.lyapunov(theta, theta, gamma) == pytest.approx(0.0, abs=1e-12)


def test_lyapunov_against_quadrature():
    from scipy.integrate import quad

    theta, gamma = np.array([-1.0, -2.0, 12.0]), np.ones(3)
    th_hat = np.array([4.0, -9.0, 13.0])
    exact = sum(
        quad(
            lambda v, i=i: PI(np.where(np.arange(3) == i, v, theta))[i] - theta[i],
            theta[i],
            th_hat[i],
            points=[LO[i], UP[i]],
        )[0]
        for i in range(3)
    )
    assert PI.lyapunov(th_hat, theta, gamma) == pytest.approx(exact, rel=1e-9)


def test_bad_input():
    with pytest.raises(BoundsError):
        SmoothProjection([0.0, 1.0], [0.0, 2.0], 1.0)
    with pytest.raises(ShapeError):
        SmoothProjection([0.0, 1.0], [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(BoundsError):
        SmoothProjection([0.0], [1.0], 0.0)
    with pytest.raises(ShapeError):
        PI(np.zeros(2))
    with pytest.raises(BoundsError):
        BoxProjection([1.0], [1.0])


BOX = BoxProjection(LO, UP)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
    st.lists(st.lists(finite, min_size=3, max_size=3), min_size=1, max_size=30),
    st.floats(1e-4, 1.0),
)
def test_box_never_leaves_closed_set(frac, rates, dt):
    th = LO + np.array(frac) * (UP - LO)
    for r in rates:
        th = BOX.step(th, np.array(r), dt)
        assert BOX.contains(th)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
    st.lists(st.sampled_from([0.0, 1.0, 0.5, 0.2]), min_size=3, max_size=3),
    st.lists(finite, min_size=3, max_size=3),
    st.lists(st.floats(1e-3, 1e3), min_size=3, max_size=3),
)
def test_box_rate_dissipative(frac_true, frac_hat, raw, gamma):
    # theta strictly inside, theta_hat on the closed box (often on a face or a corner)
    theta = LO + (0.01 + 0.98 * np.array(frac_true)) * (UP - LO)
    th_hat = LO + np.array(frac_hat) * (UP - LO)
    gamma = np.array(gamma)
    raw_rate = gamma * np.array(raw)  # raw = -Gamma*tau
    proj = BOX.rate(th_hat, raw_rate)
    # theta_tilde^T Gamma^{-1} (Proj(r) - r) <= 0  (the property behind (4.23))
    assert float((th_hat - theta) @ ((proj - raw_rate) / gamma)) <= 1e-12
    # interior components untouched; zeroed components only where the rate points outward
    interior = (th_hat > LO) & (th_hat < UP)
    assert np.array_equal(proj[interior], raw_rate[interior])
    assert np.all((proj == raw_rate) | (proj == 0.0))


# --- the C^k polynomial projection used by backstepping of relative degree n >= 3 -----------------
from arc_pin.control.projection import SmoothProjectionCk  # noqa: E402

PIK = SmoothProjectionCk(LO, UP, EPS, k=3)


@settings(max_examples=200)
@given(st.lists(finite, min_size=3, max_size=3), finite)
def test_ck_range_identity_and_monotone(th, shift):
    th = np.array(th)
    out = PIK(th)
    assert np.all(out >= LO - EPS) and np.all(out <= UP + EPS)
    inside = (th >= LO) & (th <= UP)
    assert np.array_equal(out[inside], th[inside])
    assert np.all(PIK(th + abs(shift)) >= out - 1e-14)  # nondecreasing
    assert np.all(PIK.derivative(th, 1) >= -1e-14) and np.all(PIK.derivative(th, 1) <= 1 + 1e-14)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_ck_derivatives_match_finite_differences_and_are_continuous_at_the_corners(order):
    h = 1e-6
    lower = PIK.derivative if order > 1 else None
    for x in np.linspace(-6.0, 3.0, 37):
        th = np.full(3, x)
        f = (lambda v: PIK(v)) if order == 1 else (lambda v: lower(v, order - 1))
        fd = (f(th + h) - f(th - h)) / (2 * h)
        np.testing.assert_allclose(fd, PIK.derivative(th, order), atol=2e-4 * 10**order)
    # continuity up to order k + 1 = 4: left and right limits agree at both corners
    for corner in (LO, UP):
        left, right = PIK.derivative(corner - 1e-9, order), PIK.derivative(corner + 1e-9, order)
        np.testing.assert_allclose(left, right, atol=1e-5)


def test_ck_lyapunov_is_the_integral_of_pi_minus_theta():
    from scipy.integrate import quad

    theta = np.array([-1.0, -2.0, 12.0])
    gamma = np.array([2.0, 3.0, 0.5])
    for th in (np.array([1.7, -4.3, 16.5]), np.array([-3.9, 0.4, 9.1]), theta):
        V = PIK.lyapunov(th, theta, gamma)
        ref = sum(
            quad(
                lambda v, i=i: PIK(np.where(np.arange(3) == i, v, LO))[i] - theta[i],
                theta[i],
                th[i],
                limit=200,
            )[0]
            / gamma[i]
            for i in range(3)
        )
        assert V == pytest.approx(ref, rel=1e-9, abs=1e-12)
        assert V >= 0.0


def test_ck_bad_order():
    from arc_pin.errors import ParameterError

    with pytest.raises(ParameterError):
        SmoothProjectionCk(LO, UP, EPS, k=0)
    with pytest.raises(ParameterError):
        PIK.derivative(np.zeros(3), 0)
