"""The force layer of §8.3 (8.116) and the Lyapunov function (8.125)."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.force_layer import force_layer, lyapunov_V

KW = dict(D2=1e-3, theta_fM=4e-4, eps_f=0.1, delta_f=1e-3)


def test_robust_force_term_satisfies_7_18():
    rng = np.random.default_rng(0)
    for _ in range(500):
        eta, sig = rng.normal(0, 50), rng.normal(0, 5)
        fl = force_layer(eta, sig, 1e-4, 1.0, D2=1e-3, theta_fM=4e-4, eps_f=0.1, delta_f=1e-3)
        assert sig * fl["u_fs"] <= 0.0
        assert fl["h_f"] * abs(sig) + sig * fl["u_fs"] <= 0.1 + 1e-12


@pytest.mark.parametrize("eta, sigma", [(30.0, 2.0), (-10.0, 0.5), (0.0, -3.0)])
def test_partial_derivatives_match_central_differences(eta, sigma):
    th, dpi = 2e-4, 0.7
    fl = force_layer(eta, sigma, th, dpi, **KW)

    def u(e, s, t):
        return force_layer(e, s, t, dpi, **KW)["u_f"]

    h = 1e-5
    assert fl["du_deta"] == pytest.approx(
        (u(eta + h, sigma, th) - u(eta - h, sigma, th)) / (2 * h), rel=1e-7, abs=1e-12
    )
    assert fl["du_dsigma"] == pytest.approx(
        (u(eta, sigma + h, th) - u(eta, sigma - h, th)) / (2 * h), rel=1e-7
    )
    # u_f depends on theta_hat_f through pi(theta_hat_f): du/dtheta = pi'(theta) * du/dpi = dpi * eta
    ht = 1e-9
    du_dpi = (u(eta, sigma, th + ht) - u(eta, sigma, th - ht)) / (2 * ht)
    assert fl["du_dtheta"] == pytest.approx(dpi * du_dpi, rel=1e-6, abs=1e-12)


def test_lyapunov_function_is_the_weighted_sum_of_squares():
    P, M = np.diag([2.0, 3.0]), np.array([[4.0, 1.0], [1.0, 5.0]])
    V = lyapunov_V(0.5, [1.0, -1.0], [0.2, 0.1], K_f=1e-4, w_f=1e3, P_sigma_p=P, M_r=M)
    expected = 0.5 * 1e3 * 1e-4 * 0.25 + 0.5 * (2.0 + 3.0) + 0.5 * (4 * 0.04 + 2 * 0.02 + 5 * 0.01)
    assert V == pytest.approx(expected, rel=1e-14)
    assert lyapunov_V(0.0, [0.0, 0.0], [0.0, 0.0], K_f=1e-4, w_f=1e3, P_sigma_p=P, M_r=M) == 0.0
