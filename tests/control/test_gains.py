r"""Gain adaptation (7.55)/(7.66) against hand-derived solutions of its ODE and of its Euler steps.

With :math:`\sigma` and :math:`x_\sigma` held constant each law is a scalar linear ODE
:math:`\dot x = \Gamma'[b - \Gamma''(x - x_0)]` per component, whose solution is
:math:`x(t) = x_0 + (b/\Gamma'')(1 - e^{-\Gamma'\Gamma'' t})`; forward Euler with step :math:`\Delta T`
gives exactly :math:`x_k = x_0 + (b/\Gamma'')(1 - (1 - \Delta T\,\Gamma'\Gamma'')^k)`.
"""

import numpy as np
import pytest

from arc_pin.control.controller import ARCController
from arc_pin.control.gains import GainAdaptation
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import GainError

N_STEPS, DT = 400, 1e-3
K0, RK, LK = np.array([10.0, 1.0]), np.array([2.0, 5.0]), np.array([3.0, 0.5])
G50, RG, LG = 0.5, 4.0, 2.0
FC0, RF, LF = np.array([0.2, -0.1]), np.array([6.0, 1.5]), np.array([4.0, 2.0])


def _euler(x0, b, rate, leak, k):
    return x0 + (b / leak) * (1.0 - (1.0 - DT * rate * leak) ** k)


def _ode(x0, b, rate, leak, t):
    return x0 + (b / leak) * (1.0 - np.exp(-rate * leak * t))


def _law(**kw):
    return GainAdaptation(2, K0, RK, LK, G50, RG, LG, fc0=FC0, rate_fc=RF, leak_fc=LF, **kw)


def test_7_55_euler_steps_equal_their_closed_form_and_approach_the_ode():
    ga = _law()
    sigma, xs2 = np.array([0.3, -0.7]), 0.09
    for _ in range(N_STEPS):
        ga.update(sigma, xs2, DT)
    t = N_STEPS * DT
    b_K, b_g, b_f = sigma**2, xs2 * float(sigma @ sigma), -sigma  # the forcing terms of (7.55)
    np.testing.assert_allclose(ga.K_hat, _euler(K0, b_K, RK, LK, N_STEPS), rtol=1e-12)
    np.testing.assert_allclose(ga.gamma5_hat, _euler(G50, b_g, RG, LG, N_STEPS), rtol=1e-12)
    np.testing.assert_allclose(ga.fc_hat, _euler(FC0, b_f, RF, LF, N_STEPS), rtol=1e-12)
    # the Euler solution is within O(dt) of the ODE's (error <= t dt (rate leak)^2 |b|/leak / 2 + ...)
    np.testing.assert_allclose(ga.K_hat, _ode(K0, b_K, RK, LK, t), rtol=2e-3)
    np.testing.assert_allclose(ga.fc_hat, _ode(FC0, b_f, RF, LF, t), atol=2e-3 * np.abs(b_f / LF).max())


def test_7_66_has_no_fc_and_its_gains_never_go_negative():
    ga = GainAdaptation(2, K0, RK, LK, G50, RG, LG)
    assert ga.fc_hat is None and not ga.adapt_fc
    for _ in range(2000):  # sigma = 0: pure leakage toward K0 > 0 from above, never below 0
        ga.update(np.zeros(2), 0.0, DT)
    assert np.all(ga.K_hat > 0) and ga.gamma5_hat > 0
    np.testing.assert_allclose(ga.K_hat, K0)  # started at K0 with no forcing: stays there
    with pytest.raises(GainError):
        ga.fc_hat = np.zeros(2)


def test_shaped_gain_is_t_diag_t_with_t_the_square_root_of_the_shape():
    S = np.array([[2.0, 0.5], [0.5, 1.0]])
    ga = _law(shape=S)
    np.testing.assert_allclose(ga.T @ ga.T, S, atol=1e-14)
    sigma = np.array([0.4, -0.2])
    np.testing.assert_allclose(ga.feedback(sigma), ga.K_matrix() @ sigma, rtol=1e-14)
    # the forcing of theta_K is (T sigma)^2 (7.54) in the shaped coordinates
    ga.update(sigma, 0.0, DT)
    ts = ga.T @ sigma
    np.testing.assert_allclose(ga.K_hat, K0 + DT * RK * ts**2, rtol=1e-14)


def test_too_fast_leakage_is_refused():
    ga = GainAdaptation(2, K0, 1e3, 2.0, G50, RG, LG)
    with pytest.raises(GainError, match="too fast"):
        ga.check_step(1e-3)  # dt Gamma' Gamma'' = 2 >= 1
    with pytest.raises(GainError, match="> 0"):
        GainAdaptation(2, [1.0, -1.0], 1.0, 1.0, G50, RG, LG)


def test_controller_gain_estimates_follow_7_55_for_a_constant_sigma():
    """A plain sliding mode on a zero trajectory with q, q' held: sigma = q' + Dz q, x_sigma = e."""
    zero = np.zeros(2)
    comp = DynamicCompensator.plain(2, 5.0)
    ctrl = ARCController(
        2,
        lambda t: (zero, zero, zero),
        comp,
        None,
        gain_adaptation=_law(),
        control_dt=DT,
    )
    q, dq = np.array([0.01, -0.02]), np.array([0.1, 0.05])
    ctrl.reset(0.0, q, dq)
    for k in range(N_STEPS):
        ctrl.step(k * DT, q, dq)
    sigma = dq + 5.0 * q
    xs2 = float(q @ q)
    g = ctrl.gain_hat
    np.testing.assert_allclose(g["K_hat"], _euler(K0, sigma**2, RK, LK, N_STEPS), rtol=1e-12)
    np.testing.assert_allclose(
        g["gamma5_hat"][0], _euler(G50, xs2 * sigma @ sigma, RG, LG, N_STEPS), rtol=1e-12
    )
    np.testing.assert_allclose(g["fc_hat"], _euler(FC0, -sigma, RF, LF, N_STEPS), rtol=1e-12)
    # and the torque of the last step is -K_hat sigma - gamma5_hat ||x||^2 sigma + fc_hat at step N-1
    K1 = _euler(K0, sigma**2, RK, LK, N_STEPS - 1)
    g1 = _euler(G50, xs2 * sigma @ sigma, RG, LG, N_STEPS - 1)
    f1 = _euler(FC0, -sigma, RF, LF, N_STEPS - 1)
    ctrl2 = ARCController(2, lambda t: (zero, zero, zero), comp, None, gain_adaptation=_law(), control_dt=DT)
    ctrl2.reset(0.0, q, dq)
    for k in range(N_STEPS):
        u = ctrl2.step(k * DT, q, dq)
    np.testing.assert_allclose(u, -K1 * sigma - g1 * xs2 * sigma + f1, rtol=1e-12)
