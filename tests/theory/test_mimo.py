"""Chapter 6: MIMO ARC (two layers) — derivatives, z(0) = 0, Lyapunov decrease, generality, bad input."""

import numpy as np
import pytest
import sympy as sp

from arc_pin.errors import BoundsError, GainError, NonFiniteError, ShapeError, SystemDefinitionError
from arc_pin.simulation import simulate
from arc_pin.theory.mimo import (
    MimoController,
    MimoSemiStrictSystem,
    section_6_3_disturbance,
    section_6_3_system,
)

RNG = np.random.default_rng(6)
THETA = np.array([1.0, 14.0])


def yd_sin(t):
    return [sp.sin(0.5 * sp.pi * t)], [0.5 * sp.sin(1.2 * sp.pi * t)]


@pytest.fixture(scope="module")
def sys63():
    return section_6_3_system()


def make(S, mode="ARC", **kw):
    opts = dict(
        E1=1.0,
        Q1=10.0,
        E2=1.0,
        Q2=[100.0, 100.0],
        kz1=0.1,
        kz2=0.1,
        gamma=[100.0, 500.0],
        theta_hat0=[0.0, 12.5],
        eps_theta=1.0,
    )
    opts.update(kw)
    return MimoController(S, yd_sin(S.ts), mode=mode, **opts)


def test_step1_derivatives_against_finite_differences(sys63):
    c = make(sys63)
    h = 1e-6
    for _ in range(10):
        x1, y, dy = RNG.normal(0, 1, 1), RNG.normal(0, 1, 1), RNG.normal(0, 2, 1)
        th = np.array([RNG.uniform(-2.5, 2.5), RNG.uniform(8.0, 17.0)])  # also outside the bounds
        t = RNG.uniform(0, 5)
        d = c.step1(x1, th, y, dy, t)
        a = lambda x1=x1, th=th, y=y, dy=dy, t=t: c.step1(x1, th, y, dy, t)["alpha1"]  # noqa: E731
        fd = {
            "dx1": (a(x1=x1 + h) - a(x1=x1 - h)) / (2 * h),
            "dyt1": (a(y=y + h) - a(y=y - h)) / (2 * h),
            "ddyt1": (a(dy=dy + h) - a(dy=dy - h)) / (2 * h),
            "dt": (a(t=t + h) - a(t=t - h)) / (2 * h),
        }
        fd_th = np.column_stack([(a(th=th + h * e) - a(th=th - h * e)) / (2 * h) for e in np.eye(2)])
        scale = 1 + abs(d["alpha1"][0])
        for k, v in fd.items():
            assert np.allclose(d[k].reshape(-1), np.ravel(v), rtol=1e-5, atol=1e-6 * scale), k
        assert np.allclose(d["dtheta"], fd_th, rtol=1e-5, atol=1e-6 * scale)
        assert 0 <= d["delta_u1"] < 1


@pytest.mark.parametrize("mode", ["ARC", "DRC", "AC"])
def test_initialization_gives_zero_z(sys63, mode):
    c = make(sys63, mode)
    for _ in range(3):
        x0 = RNG.normal(0, 0.5, 3)
        c.reset(0.0, x0)
        _, s = c.control(0.0, x0)
        assert np.allclose(s["z"], 0.0, atol=1e-12)


def test_lyapunov_decreases_without_disturbance(sys63):
    c = make(sys63, "ARC", initialize=False, theta_hat0=[-1.0, 10.0])
    r = simulate(sys63.as_plant(THETA), c, 2.0, x0=np.array([0.3, 0.0, -0.2]), physics_dt=c.dt / 2)
    V = np.array([c.lyapunov(z, th, THETA) for z, th in zip(r.z, r.theta_hat, strict=True)])
    assert np.max(np.abs(r.z[0])) > 0.1
    assert np.max(np.diff(V)) <= 1e-5 * V[0]
    assert V[-1] < 0.5 * V[0]


def test_arc_bounded_under_disturbance_and_estimates_projected(sys63):
    c = make(sys63, "ARC")
    r = simulate(
        sys63.as_plant(THETA, section_6_3_disturbance(2, 2)), c, 2.0, x0=np.zeros(3), physics_dt=c.dt / 2
    )
    P = r.signals["theta_hat_pi"]
    assert np.all(P >= np.array([-2.0, 9.0]) - 1e-12) and np.all(P <= np.array([2.0, 16.0]) + 1e-12)
    assert np.all(r.signals["delta_u1"] < 1)
    # Theorem 10 A with z(0) = 0: V_s(t) <= c_V/lambda_V, c_V = eps_e1 + eps_e2 = 5, lambda_V = 2 min(Q_i)/E_i
    Vs = 0.5 * np.sum(r.z**2, axis=1)
    assert np.max(Vs) <= 5.0 / (2 * 10.0)


def test_another_system_of_the_same_form():
    """m1 = 2, m2 = 3 with a 2x2 uncertain input matrix: the same class handles it."""
    a, b, c_, d_, e_, t = sp.symbols("a b c d e t", real=True)
    p1, p2 = sp.symbols("p1 p2", real=True)
    S = MimoSemiStrictSystem(
        [a, b],
        [c_, d_, e_],
        t,
        [p1, p2],
        f1=[0, sp.sin(a)],
        F1=[[a**2, 0], [0, b]],
        B1=[[2 + p2, 0], [p1, 1]],
        D1=[[1], [0]],
        delta1=0.1,
        f2=[0, 0, 0],
        F2=[[c_, 0], [0, d_ * a], [e_, 0]],
        B2=sp.eye(3),
        D2=[[1], [1], [1]],
        delta2=0.1,
        theta_min=[-0.3, -0.3],
        theta_max=[0.3, 0.3],
    )
    yd = ([sp.sin(t), 0.5 * sp.cos(t)], [0.3 * sp.sin(2 * t)])
    theta = np.array([0.25, -0.2])
    for mode in ("ARC", "AC"):
        ctrl = MimoController(
            S,
            yd,
            mode=mode,
            Q1=5.0,
            Q2=20.0,
            gamma=5.0,
            theta_hat0=[0.0, 0.0],
            eps_theta=0.1,
            beta1=(20.0, 100.0),
            beta2=10.0,
            initialize=False,
        )
        r = simulate(
            S.as_plant(theta), ctrl, 2.0, x0=np.array([0.2, 0.1, 0.0, 0.0, 0.1]), physics_dt=ctrl.dt / 2
        )
        V = np.array([ctrl.lyapunov(z, th, theta) for z, th in zip(r.z, r.theta_hat, strict=True)])
        assert np.max(np.diff(V)) <= 1e-5 * V[0]
        assert V[-1] < 0.5 * V[0]


def test_bad_input(sys63):
    x1, x21, x22, t = sp.symbols("x1 x21 x22 t")
    q1, q2 = sp.symbols("q1 q2")
    base = dict(
        f1=[0],
        F1=[[x1**2, 0]],
        B1=[[q2]],
        D1=[[1]],
        delta1=1,
        f2=[0, 0],
        F2=[[x1, 0], [x22, 0]],
        B2=sp.eye(2),
        D2=[[1], [1]],
        delta2=1,
        theta_min=[-1, 10],
        theta_max=[1, 15],
    )

    def build(**kw):
        return MimoSemiStrictSystem([x1], [x21, x22], t, [q1, q2], **{**base, **kw})

    build()
    with pytest.raises(SystemDefinitionError, match="affine"):
        build(B1=[[q2**2]])
    with pytest.raises(SystemDefinitionError, match="semi-strict"):
        build(F1=[[x21, 0]])
    with pytest.raises(SystemDefinitionError):
        build(B2=sp.Matrix([[q1, 0], [0, 1]]))
    with pytest.raises(ShapeError):
        build(F1=[[x1, 0, 0]])
    with pytest.raises(BoundsError):
        build(theta_min=[1, 10])
    with pytest.raises(ShapeError):
        build(theta_min=[1, 10, 0], theta_max=[2, 11, 1])
    with pytest.raises(SystemDefinitionError):
        MimoSemiStrictSystem([x1, x21], [x22], t, [q1, q2], **base)
    with pytest.raises(BoundsError):
        make(sys63, "DRC", theta_hat0=[0.0, 20.0])
    with pytest.raises(GainError):
        make(sys63, Q2=[100.0, -1.0])
    with pytest.raises(ShapeError):
        make(sys63, theta_hat0=[0.0])
    # delta_u1 >= 1: theta_2 in [1, 15] with an estimate near 1 cannot be handled by (6.8)
    S = build(theta_min=[-1, 1], theta_max=[1, 15])
    c = MimoController(S, ([sp.sin(t)], [sp.cos(t)]), t_symbol=t, theta_hat0=[0.0, 1.0], eps_theta=0.5)
    c.reset(0.0, np.zeros(3))
    with pytest.raises(SystemDefinitionError, match="delta_u1"):
        c.step(0.0, np.zeros(3))
    c2 = make(sys63)
    c2.reset(0.0, np.zeros(3))
    with pytest.raises(NonFiniteError):
        c2.step(0.0, np.array([np.nan, 0.0, 0.0]))


def test_singular_input_gain_stops_with_divergence_not_nan(sys63):
    """AC has no projection: an estimate theta_2 = 0 makes L1 singular; the run stops with the time."""
    from arc_pin.errors import DivergenceError

    c = make(sys63, "AC", theta_hat0=[0.0, 0.0])
    with pytest.raises(DivergenceError) as ei:
        simulate(sys63.as_plant(THETA), c, 1.0, physics_dt=c.dt / 4, x0=np.zeros(3))
    assert ei.value.signal == "u" and ei.value.t == 0.0
