"""Chapter 2: DRC with dynamic sliding mode, AC and ARC of the first-order system."""

import numpy as np
import pytest

from arc_pin.control.robust import KAPPA
from arc_pin.errors import (
    BoundsError,
    DivergenceError,
    GainError,
    NonFiniteError,
    ShapeError,
    SystemDefinitionError,
)
from arc_pin.simulation import simulate
from arc_pin.theory.first_order import (
    FirstOrderController,
    FirstOrderSystem,
    corollary1_initial_state,
    remark4_epsilon,
    theorem2_bound,
)

THETA = np.array([1.0, -0.5])


def phi(x, t):
    return np.array([x * x, np.sin(t)])


def system(delta=0.8):
    return FirstOrderSystem(phi, [0.0, -1.0], [2.0, 1.0], delta=delta)


def desired(t):
    return np.sin(t), np.cos(t)


def disturbance(x, t):
    return 0.5 * np.sin(5 * t) + 0.3 * np.cos(x)  # |Delta| <= 0.8


def run(ctrl, x0, t_final, d=disturbance, sysm=None):
    s = sysm or ctrl.system
    return simulate(s.as_plant(THETA, d), ctrl, t_final, x0=[x0], physics_dt=ctrl.dt / 2)


@pytest.mark.parametrize("mode", ["ARC", "DRC"])
@pytest.mark.parametrize("robust", ["sm", "cm"])
def test_theorem_2_4_bound_2_19_under_disturbance(mode, robust):
    k, eps, dt = 4.0, 0.05, 2e-4
    c = FirstOrderController(
        system(),
        desired,
        mode=mode,
        k=k,
        eps=eps,
        gamma=[20.0, 20.0],
        theta_hat0=[2.0, 1.0],
        robust=robust,
        eps_theta=0.2,
        dt=dt,
    )
    r = run(c, 0.6, 2.0)
    Vs = 0.5 * r.z[:, 0] ** 2
    bound = theorem2_bound(r.t, Vs[0], k, r.signals["eps"][:, 0])
    assert Vs[0] > 0.01  # a real transient, not z(0) = 0
    # continuous-time bound, up to the sampling error of a 0.2 ms zero-order hold
    assert np.all(Vs <= bound * (1 + 1e-2) + 1e-6)
    # and the final accuracy |z| <= sqrt(eps_max/k)
    assert np.max(np.abs(r.z[r.t > 1.5, 0])) <= np.sqrt(eps / k)


def test_theorem_bound_with_time_varying_eps_remark_4():
    k, ka, dt = 3.0, 60.0, 2e-4
    s = system()
    eps_t = remark4_epsilon(lambda t: float(np.array([2.2, 2.2]) @ np.abs(phi(np.sin(t), t)) + 0.8), k, ka)
    c = FirstOrderController(
        s, desired, mode="ARC", k=k, eps=eps_t, gamma=10.0, theta_hat0=[0.0, 0.0], eps_theta=0.2, dt=dt
    )
    r = run(c, -0.5, 1.5)
    Vs = 0.5 * r.z[:, 0] ** 2
    bound = theorem2_bound(r.t, Vs[0], k, r.signals["eps"][:, 0])
    assert np.all(Vs <= bound * (1 + 1e-2) + 1e-6)
    assert not np.allclose(r.signals["eps"], r.signals["eps"][0])  # eps really varies


def test_remark_4_effective_gain():
    """With eps(t) = kappa h(x_d)^2/(k_a - k), du/dx at x = x_d equals -(k_a) plus the phi terms."""
    k, ka, t = 2.0, 40.0, 0.7
    s = FirstOrderSystem(lambda x, t: np.array([np.cos(t)]), [-1.0], [1.0], delta=0.5)  # phi indep. of x
    h = lambda tt: 2.1 * abs(np.cos(tt)) + 0.5  # noqa: E731  theta_M = 2 + 0.1
    c = FirstOrderController(s, desired, mode="ARC", k=k, eps=remark4_epsilon(h, k, ka), eps_theta=0.1)
    c.reset(0.0, [0.0])
    xd = np.sin(t)
    du = (c.control(t, xd + 1e-7)[0] - c.control(t, xd - 1e-7)[0]) / 2e-7
    assert du == pytest.approx(-ka, rel=1e-5)
    with pytest.raises(GainError):
        remark4_epsilon(h, 5.0, 5.0)


def test_theorem_4b_asymptotic_tracking_and_lyapunov_decrease_without_disturbance():
    dt = 5e-4
    c = FirstOrderController(
        system(delta=0.0),
        desired,
        mode="ARC",
        k=3.0,
        eps=0.05,
        gamma=[30.0, 30.0],
        theta_hat0=[2.0, 1.0],
        eps_theta=0.2,
        dt=dt,
    )
    r = run(c, 0.3, 6.0, d=None)
    z = r.z[:, 0]
    Vt = np.array(
        [0.5 * zz**2 + c.lyapunov_parameter_term(th, THETA) for zz, th in zip(z, r.theta_hat, strict=True)]
    )
    # V_t nonincreasing (2.39), up to the sampling error: no step increases it by more than 1e-6 of V_t(0)
    assert np.max(np.diff(Vt)) <= 1e-6 * Vt[0]
    assert Vt[-1] < 0.5 * Vt[0]
    assert np.max(np.abs(z[r.t > 5.0])) < 0.1 * np.max(np.abs(z))


def test_ac_tracks_without_disturbance():
    c = FirstOrderController(system(), desired, mode="AC", k=3.0, gamma=[30.0, 30.0], theta_hat0=[0.0, 0.0])
    r = run(c, 0.3, 6.0, d=None)
    assert np.all(r.signals["h"] == 0.0)
    assert np.max(np.abs(r.z[r.t > 5.0, 0])) < 0.05 * 0.3


def test_dynamic_sliding_mode_corollary_1():
    """Ideal SMC (2.8) with compensator (2.4): z(0) = 0 by (2.14) and then e is the free response of
    1/G_z(s): here Ac - Bc Cc = -5, so e(t) = e(0) exp(-5 t)."""
    Ac, Bc, Cc = np.array([[-2.0]]), np.array([1.0]), np.array([3.0])
    xc0 = corollary1_initial_state(Cc, 0.4)
    assert float(Cc @ xc0) == pytest.approx(-0.4)
    dt = 1e-4
    c = FirstOrderController(
        system(),
        desired,
        mode="DRC",
        k=2.0,
        robust="sgn",
        theta_hat0=[1.0, 0.0],
        compensator=(Ac, Bc, Cc),
        dt=dt,
    )
    r = run(c, 0.4, 1.0)
    assert r.z[0, 0] == pytest.approx(0.0, abs=1e-12)
    hmax = np.max(r.signals["h"])
    assert np.max(np.abs(r.z[:, 0])) < 3 * hmax * dt  # sliding up to the sampling chatter
    e = r.signals["e"][:, 0]
    assert np.allclose(e, 0.4 * np.exp(-5.0 * r.t), atol=3 * hmax * dt * 10)


def test_box_projection_keeps_estimate_in_bounds():
    c = FirstOrderController(
        system(),
        desired,
        mode="ARC",
        k=3.0,
        eps=0.05,
        gamma=[500.0, 500.0],
        theta_hat0=[2.0, 1.0],
        projection="box",
    )
    r = run(c, 0.3, 2.0)
    assert np.all(r.theta_hat >= np.array([0.0, -1.0])) and np.all(r.theta_hat <= np.array([2.0, 1.0]))
    assert np.array_equal(r.signals["theta_hat_pi"], r.theta_hat)


def test_bad_input():
    with pytest.raises(ShapeError):
        FirstOrderSystem(lambda x, t: np.array([x, x, x]), [0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ShapeError):
        FirstOrderSystem(phi, [0.0, 0.0, 0.0], [1.0, 1.0])
    with pytest.raises(BoundsError):
        FirstOrderSystem(phi, [0.0, 1.0], [1.0, 1.0])
    with pytest.raises(SystemDefinitionError):
        FirstOrderSystem("not callable", [0.0], [1.0])
    with pytest.raises(BoundsError):
        FirstOrderController(system(), desired, projection="box", theta_hat0=[3.0, 0.0])
    with pytest.raises(BoundsError):
        FirstOrderController(system(), desired, mode="DRC", theta_hat0=[3.0, 0.0])
    with pytest.raises(ShapeError):
        FirstOrderController(system(), desired, theta_hat0=[0.0])
    with pytest.raises(GainError):
        FirstOrderController(system(), desired, k=0.0)
    with pytest.raises(SystemDefinitionError):
        FirstOrderController(system(), desired, mode="PID")
    c = FirstOrderController(system(), desired)
    c.reset(0.0, [0.0])
    with pytest.raises(NonFiniteError):
        c.step(0.0, [np.nan])


def test_divergence_is_reported_with_time_and_signal():
    # destabilizing plant far beyond the assumed bounds: theta = 50 on x^2 drives finite escape
    s = system()
    c = FirstOrderController(s, desired, mode="AC", k=1.0, gamma=1e-9, theta_hat0=[0.0, 0.0])
    plant = s.as_plant([50.0, 0.0])
    with pytest.raises(DivergenceError) as ei:
        simulate(plant, c, 5.0, physics_dt=c.dt / 4, x0=[2.0], divergence_limit=1e6)
    assert ei.value.signal in ("x", "u", "z", "h", "e") and 0.0 < ei.value.t < 5.0
    r = simulate(plant, c, 5.0, physics_dt=c.dt / 4, x0=[2.0], divergence_limit=1e6, stop_on_divergence=False)
    assert r.diverged_at == pytest.approx(ei.value.t) and np.all(np.isfinite(r.x))


def test_kappa_matches_robust_module():
    assert KAPPA == pytest.approx(0.2785)


def test_controller_protocol_takes_a_measurement_or_the_state():
    """step(t, Measurement(x)) and step(t, x) are the same law; as_plant is ẋ = f(t, x, u)."""
    from arc_pin.protocols import Controller, Measurement

    s = system()
    a = FirstOrderController(
        s, desired, mode="ARC", k=3.0, gamma=[20.0, 20.0], eps=0.05, eps_theta=0.2, dt=1e-3
    )
    b = FirstOrderController(
        s, desired, mode="ARC", k=3.0, gamma=[20.0, 20.0], eps=0.05, eps_theta=0.2, dt=1e-3
    )
    assert isinstance(a, Controller) and a.control_dt == 1e-3
    a.reset(0.0, Measurement(np.array([0.6])))
    b.reset(0.0, np.array([0.6]))
    for k in range(5):
        x = np.array([0.6 + 0.01 * k])
        np.testing.assert_array_equal(a.step(k * 1e-3, Measurement(x)), b.step(k * 1e-3, x))
    np.testing.assert_array_equal(a.theta_hat, b.theta_hat)
    plant = s.as_plant(THETA, disturbance)
    assert (plant.n, plant.nu) == (1, 1)
    x, u, t = np.array([0.3]), np.array([0.2]), 0.7
    np.testing.assert_allclose(plant.f(t, x, u), THETA @ phi(0.3, t) + disturbance(0.3, t) + 0.2, rtol=1e-15)
