"""Chapter 3: backstepping ARC (SymPy-built) — derivatives, Lemma 2, Lyapunov decrease, bad input."""

import numpy as np
import pytest
import sympy as sp

from arc_pin.errors import (
    BoundsError,
    DivergenceError,
    GainError,
    NonFiniteError,
    ShapeError,
    SystemDefinitionError,
)
from arc_pin.simulation import simulate
from arc_pin.theory.backstepping import (
    BacksteppingController,
    SemiStrictFeedbackSystem,
    section_3_5_disturbance,
    section_3_5_system,
    third_order_example,
)

RNG = np.random.default_rng(3)


@pytest.fixture(scope="module")
def ctrl2():
    S = section_3_5_system()
    return BacksteppingController(
        S,
        0.1 * sp.sin(0.5 * sp.pi * S.ts),
        mode="ARC",
        k=[5, 5],
        eps=[0.139, 0.2785],
        w=[1, 0.5],
        gamma=[5e5, 1.5e5],
        theta_hat0=[0, 0],
        eps_theta=1.0,
        filter_beta=[80, 1600],
    )


@pytest.fixture(scope="module")
def ctrl3():
    S = third_order_example()
    return BacksteppingController(
        S,
        0.5 * sp.sin(S.ts),
        mode="ARC",
        k=[2, 2, 2],
        eps=[1.0] * 3,
        w=[1, 2, 0.5],
        gamma=[2, 2],
        theta_hat0=[0.9, 0.9],
        eps_theta=0.2,
        filter_beta=[15, 75, 125],
    )


def _random_point(c, spread=1.0):
    x = RNG.normal(0, spread, c.n)
    th = RNG.normal(0, 1, c.p) * 2.0  # often outside the bounds: exercises pi' and pi''
    R = RNG.normal(0, 1, c.n + 1)
    t = RNG.uniform(0, 5)
    return x, th, R, t


@pytest.mark.parametrize("which", ["ctrl2", "ctrl3"])
def test_partial_derivatives_against_finite_differences(which, request):
    c = request.getfixturevalue(which)
    assert "dtheta" not in c.derivative_functions(c.n) if c.n == 2 else True
    for i in range(1, c.n):  # the law differentiates alpha_1..alpha_{n-1}
        f = c.derivative_functions(i)
        for _ in range(5):
            x, th, R, t = _random_point(c, 0.5)
            # keep finite differences away from the kinks of pi'' at the bounds
            th = np.where(np.abs(th - c.pi.lower) < 1e-3, th + 0.01, th)
            th = np.where(np.abs(th - c.pi.upper) < 1e-3, th + 0.01, th)
            al = f["alpha"]
            h = 1e-6
            fd_x = [
                (float(al(x + h * e, th, R, t)) - float(al(x - h * e, th, R, t))) / (2 * h)
                for e in np.eye(c.n)
            ]
            fd_th = [
                (float(al(x, th + h * e, R, t)) - float(al(x, th - h * e, R, t))) / (2 * h)
                for e in np.eye(c.p)
            ]
            fd_R = [
                (float(al(x, th, R + h * e, t)) - float(al(x, th, R - h * e, t))) / (2 * h)
                for e in np.eye(c.n + 1)
            ]
            fd_t = (float(al(x, th, R, t + h)) - float(al(x, th, R, t - h))) / (2 * h)
            scale = 1.0 + abs(float(al(x, th, R, t)))
            assert np.allclose(f["dx"](x, th, R, t), fd_x, rtol=1e-5, atol=1e-5 * scale)
            assert np.allclose(f["dtheta"](x, th, R, t), fd_th, rtol=1e-5, atol=1e-5 * scale)
            assert np.allclose(f["dR"](x, th, R, t), fd_R, rtol=1e-5, atol=1e-5 * scale)
            assert np.isclose(float(f["dt"](x, th, R, t)), fd_t, rtol=1e-5, atol=1e-5 * scale)


def test_section_3_5_bounding_functions_as_printed(ctrl2):
    """h1 = theta_1M x1^2 + delta_1 = 4 x1^2 + 2 ([L2990]) comes out exactly."""
    x1 = ctrl2.system.xs[0]
    assert sp.simplify(ctrl2._sym["h"][0] - (4 * x1**2 + 2)) == 0


@pytest.mark.parametrize("which", ["ctrl2", "ctrl3"])
@pytest.mark.parametrize("mode", ["ARC", "DRC", "AC"])
def test_lemma_2_initialization_gives_zero_z(which, mode, request):
    base = request.getfixturevalue(which)
    c = (
        base
        if mode == "ARC"
        else BacksteppingController(
            base.system,
            lambda t: np.r_[np.sin(t), np.cos(t), -np.sin(t), -np.cos(t)][: base.n + 1],
            mode=mode,
            k=base.k,
            eps=[1.0] * base.n,
            gamma=base.gamma,
            theta_hat0=np.clip(base.theta_hat0, *(base.system.theta_min, base.system.theta_max)),
            filter_beta=base.filter_beta,
        )
    )
    for _ in range(4):
        x0 = RNG.normal(0, 0.5, c.n)
        c.reset(0.3, x0)
        _, s = c.control(0.3, x0)
        assert np.allclose(s["z"], 0.0, atol=1e-12)
        assert s["x1d"][0] == pytest.approx(x0[0])


def test_lyapunov_decreases_along_sampled_rollout_without_disturbance(ctrl3):
    """V = sum w_i z_i^2 / 2 + V_theta (3.42) is nonincreasing up to the sampling error."""
    theta = np.array([0.5, -0.7])
    c = ctrl3
    c.initialize = False  # start with z(0) != 0 so that both parts of V decrease
    try:
        r = simulate(c.system.as_plant(theta), c, 3.0, x0=[0.2, -0.1, 0.3], physics_dt=c.dt / 2)
    finally:
        c.initialize = True
    V = np.array([c.lyapunov(z, th, theta) for z, th in zip(r.z, r.theta_hat, strict=True)])
    assert np.max(np.abs(r.z[0])) > 0.05
    assert np.max(np.diff(V)) <= 1e-5 * V[0]
    assert V[-1] < 0.9 * V[0]


def test_ac_lyapunov_decreases_and_h_is_zero():
    """AC (h_i = 0, no projection): V = sum w z^2/2 + theta_tilde^T Gamma^-1 theta_tilde/2 nonincreasing."""
    S = third_order_example()
    theta = np.array([0.5, -0.7])
    c = BacksteppingController(
        S,
        0.5 * sp.sin(S.ts),
        mode="AC",
        k=[2, 2, 2],
        gamma=[2, 2],
        theta_hat0=[0.9, 0.9],
        filter_beta=[15, 75, 125],
        initialize=False,
    )
    r = simulate(S.as_plant(theta), c, 3.0, x0=[0.2, -0.1, 0.3], physics_dt=c.dt / 2)
    assert np.all(r.signals["h"] == 0)
    V = np.array([c.lyapunov(z, th, theta) for z, th in zip(r.z, r.theta_hat, strict=True)])
    assert np.max(np.diff(V)) <= 1e-5 * V[0]
    assert V[-1] < 0.9 * V[0]


def test_drc_keeps_estimates_and_bounds_disturbance(ctrl2):
    S = ctrl2.system
    c = BacksteppingController(
        S,
        0.1 * sp.sin(0.5 * sp.pi * S.ts),
        mode="DRC",
        k=[5, 5],
        eps=[0.139, 0.2785],
        w=[1, 0.5],
        gamma=[5e5, 1.5e5],
        theta_hat0=[0, 0],
        filter_beta=[80, 1600],
    )
    r = simulate(S.as_plant([-2, -3], section_3_5_disturbance(2, 2)), c, 2.0, physics_dt=c.dt / 4, x0=[0, 0])
    assert np.all(r.theta_hat == 0)
    # Theorem 6: V_s(t) <= eps_v max/(2 k_v) with z(0) = 0, eps_v = sum w_k eps_k, k_v = min k_i
    Vs = 0.5 * (r.z[:, 0] ** 2 + 0.5 * r.z[:, 1] ** 2)
    assert np.max(Vs) <= (0.139 + 0.5 * 0.2785) / (2 * 5) * 1.05


def test_bad_input():
    x1, x2, t = sp.symbols("x1 x2 t")
    with pytest.raises(ShapeError):
        SemiStrictFeedbackSystem([x1, x2], t, [[x1]], 1, [0.0], [1.0])
    with pytest.raises(ShapeError):
        SemiStrictFeedbackSystem([x1, x2], t, [[x1, 0], [x2, 0]], 1, [0.0], [1.0])
    with pytest.raises(BoundsError):
        SemiStrictFeedbackSystem([x1, x2], t, [[x1], [x2]], 1, [1.0], [1.0])
    with pytest.raises(SystemDefinitionError, match="semi-strict"):
        SemiStrictFeedbackSystem([x1, x2], t, [[x2], [x1]], 1, [0.0], [1.0])
    with pytest.raises(SystemDefinitionError, match="semi-strict"):
        SemiStrictFeedbackSystem([x1, x2], t, [[x1], [x1]], 1, [0.0], [1.0], delta=[x2, 0])
    with pytest.raises(SystemDefinitionError, match="unknown"):
        SemiStrictFeedbackSystem([x1, x2], t, [[sp.Symbol("q")], [x1]], 1, [0.0], [1.0])
    with pytest.raises(SystemDefinitionError):
        SemiStrictFeedbackSystem([x1, x2], t, [[x1], [x1]], 0, [0.0], [1.0])
    # callable form
    S = SemiStrictFeedbackSystem([x1, x2], t, lambda x, tt: [[x[0] ** 2], [sp.sin(tt)]], 1, [0.0], [1.0])
    assert S.regressors([2.0, 0.0], 0.0).shape == (2, 1)
    with pytest.raises(GainError):
        BacksteppingController(S, sp.sin(t), t_symbol=t, k=[1, -1])
    with pytest.raises(GainError):
        BacksteppingController(S, sp.sin(t), t_symbol=t, filter_beta=[-1, 1])
    with pytest.raises(ShapeError):
        BacksteppingController(S, sp.sin(t), t_symbol=t, theta_hat0=[0, 0])
    with pytest.raises(BoundsError):
        BacksteppingController(S, sp.sin(t), t_symbol=t, mode="DRC", theta_hat0=[5.0])
    c = BacksteppingController(S, sp.sin(t), t_symbol=t)
    c.reset(0.0, [0.0, 0.0])
    with pytest.raises(NonFiniteError):
        c.step(0.0, [np.inf, 0.0])


def test_divergence_names_time_and_signal():
    S = section_3_5_system()
    c = BacksteppingController(
        S,
        0.1 * sp.sin(0.5 * sp.pi * S.ts),
        mode="AC",
        k=[5, 5],
        w=[1, 0.5],
        gamma=[5e5, 1.5e5],
        filter_beta=[80, 1600],
    )
    # a true theta far outside the model's reach plus a tiny guard makes the run "diverge"
    with pytest.raises(DivergenceError) as ei:
        simulate(S.as_plant([-2, -3]), c, 2.0, physics_dt=c.dt / 4, x0=[0.5, 0.5], divergence_limit=20.0)
    assert ei.value.signal is not None and ei.value.t is not None and ei.value.t < 2.0


def test_user_time_symbol_is_recognized_without_t_symbol():
    """yd written in the user's own (non-real) t gives the same law as with the internal symbol."""
    x1, x2, t = sp.symbols("x1 x2 t")
    S = SemiStrictFeedbackSystem([x1, x2], t, [[x1**2], [sp.sin(t)]], 1, [-1.0], [1.0], [0.1, 0.1])
    a = BacksteppingController(S, 0.3 * sp.sin(2 * t), eps=[0.2, 0.2 + 0.1 * sp.cos(t)], filter_beta=[10, 25])

    def yd(tt):
        return [0.3 * np.sin(2 * tt), 0.6 * np.cos(2 * tt), -1.2 * np.sin(2 * tt)]

    b = BacksteppingController(S, yd, eps=[0.2, 0.2 + 0.1 * sp.cos(S.ts)], filter_beta=[10, 25])
    for c in (a, b):
        c.reset(0.2, [0.1, -0.1])
    ua, _ = a.control(0.2, [0.15, -0.05])
    ub, _ = b.control(0.2, [0.15, -0.05])
    assert ua == pytest.approx(ub, rel=1e-12)
    with pytest.raises(SystemDefinitionError):
        BacksteppingController(S, sp.sin(sp.Symbol("s")))


def test_n2_law_equals_the_explicit_section_3_5_controller(ctrl2):
    """The generic SymPy build reproduces the explicit n = 2 law of (3.8), (3.17), (3.23), (3.36), (3.55)."""
    c = ctrl2
    k1, k2, e1, e2, w2 = 5.0, 5.0, 0.139, 0.2785, 0.5
    kap = 0.2785
    G = np.array([5e5, 1.5e5])
    alpha2 = c.derivative_functions(2)["alpha"]
    for _ in range(20):
        x = RNG.normal(0, 0.3, 2)
        th = RNG.uniform(-5, 2, 2)
        R = RNG.normal(0, 0.3, 3)
        t = RNG.uniform(0, 4)
        P, dP = c.pi(th), c.pi.derivative(th)
        x1, x2 = x
        xd, dxd, ddxd = R
        z1 = x1 - xd
        h1 = 4 * x1**2 + 2
        s1 = kap * h1 * z1 / e1
        a1 = dxd - P[0] * x1**2 - k1 * z1 - h1 * np.tanh(s1)
        z2 = x2 - a1
        sech2 = 1 - np.tanh(s1) ** 2
        A = -2 * P[0] * x1 - k1 - 8 * x1 * np.tanh(s1) - h1 * sech2 * kap * (8 * x1 * z1 + h1) / e1
        dadt = ddxd + k1 * dxd + h1 * sech2 * kap * h1 * dxd / e1
        dadth = np.array([-(x1**2) * dP[0], 0.0])
        phi22 = (x1**2 + x2**2) * np.sin(t) ** 3
        om1 = np.array([x1**2, 0.0])
        om2 = np.array([-A * x1**2, phi22])
        tau2 = om1 * z1 + w2 * z2 * om2
        h2 = 4 * abs(A) * x1**2 + 5 * abs(phi22) + 2 + 2 * abs(A)
        u = (
            -z1 / w2
            - k2 * z2
            - h2 * np.tanh(kap * h2 * z2 / e2)
            - P @ om2
            + A * x2
            + dadt
            + dadth @ (G * tau2)
        )
        assert float(alpha2(x, th, R, t)) == pytest.approx(u, rel=1e-9, abs=1e-9)


@pytest.fixture(scope="module")
def ctrl4():
    """Relative degree 4 (any n is supported: n >= 3 uses the C^n projection SmoothProjectionCk)."""
    x = sp.symbols("x1:5", real=True)
    t = sp.Symbol("t", real=True)
    phi = [[x[0] ** 2, 0], [0, 0], [0, x[1]], [0, 0]]
    S = SemiStrictFeedbackSystem(list(x), t, phi, 1, [-1.0, -1.0], [1.0, 1.0], [0.0] * 4)
    return BacksteppingController(
        S,
        0.3 * sp.sin(t),
        t_symbol=t,
        mode="ARC",
        k=[2, 2, 2, 2],
        eps=[1.0] * 4,
        gamma=[2, 2],
        theta_hat0=[0.9, 0.9],
        eps_theta=0.2,
        filter_beta=[20, 150, 500, 625],
    )


@pytest.mark.slow  # SymPy builds the four-step recursion in 1-2.5 min: run by .ci/run's `pytest -m slow`
def test_relative_degree_four_lemma_2_and_lyapunov_decrease(ctrl4):
    from arc_pin.control.projection import SmoothProjectionCk

    c = ctrl4
    assert isinstance(c.pi, SmoothProjectionCk) and c.pi.max_order >= 3
    x0 = np.array([0.1, 0.2, -0.3, 0.4])
    c.reset(0.3, x0)
    assert np.allclose(c.control(0.3, x0)[1]["z"], 0.0, atol=1e-12)  # Lemma 2
    theta = np.array([0.5, -0.7])
    c.initialize = False
    try:
        r = simulate(c.system.as_plant(theta), c, 3.0, x0=[0.2, -0.1, 0.3, 0.0], physics_dt=c.dt / 2)
    finally:
        c.initialize = True
    assert np.any(np.abs(r.theta_hat) > 1.0)  # the estimate leaves the box: pi', pi'', pi''' are used
    V = np.array([c.lyapunov(z, th, theta) for z, th in zip(r.z, r.theta_hat, strict=True)])
    assert np.max(np.diff(V)) <= 1e-5 * V[0]
    assert V[-1] < 0.5 * V[0]
