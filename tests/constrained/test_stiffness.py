"""The ARC law of §8.3 (unknown-stiffness environment): initialization, derivatives, Lyapunov, errors."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.force_layer import lyapunov_V
from arc_pin.constrained.model import ConstrainedModel
from arc_pin.constrained.stiffness import StiffnessARC
from arc_pin.errors import BoundsError, GainError, NonFiniteError, NotResetError
from arc_pin.experiments import sec_8_3 as f83
from arc_pin.protocols import Measurement
from arc_pin.simulation import simulate


@pytest.fixture(scope="module")
def setup_arc():
    return f83.setup("ARC")


def test_initialization_sigma_f_and_z2_vanish():
    plant, ctrl, q0 = f83.setup("ARC")
    dq0 = np.array([0.05, -0.1])  # moving initially: r_f and r_p rates are non-zero
    f_n = plant.contact(0.0, q0, dq0)["f_n"]
    ctrl.reset(0.0, Measurement(q0, dq0, [f_n]))
    c = ctrl.compute(0.0, q0, dq0, f_n)
    assert abs(c["e_f"]) > 1.0  # a real initial force error ...
    assert abs(c["e_p"][0]) > 1e-3  # ... and position error
    assert c["sigma_f"] == pytest.approx(0.0, abs=1e-12)  # (8.110), U15
    np.testing.assert_allclose(c["z2"], 0.0, atol=1e-12)  # (8.126)
    np.testing.assert_allclose(c["sigma_p"], 0.0, atol=1e-12)


@pytest.mark.parametrize("theta_f", [1.0e-4, 4.0e-4 + 3e-6])  # inside, and in the smooth margin
def test_Y1_Y2_match_finite_differences(theta_f):
    r"""Along a motion with a known force rate, :math:`\dot u_f = Y_1 + Y_2\dot f_n` (8.127)-(8.128).

    :math:`u_f` depends on time through :math:`f^*_{nd}(t)` (with the initialization correction),
    :math:`e_f`, :math:`I_f = I_0 + \int e_f` and :math:`\hat\theta_f` moving at its law value.
    """
    plant, ctrl, q0 = f83.setup("ARC")
    dq0 = np.array([0.02, -0.03])
    f0 = plant.contact(0.0, q0, dq0)["f_n"]
    ctrl.reset(0.0, Measurement(q0, dq0, [f0]))
    t0, df_n, I0 = 0.03, 37.0, 0.2  # mid-correction, an arbitrary force rate [N/s]
    ctrl.I_f, ctrl.theta_f = I0, theta_f
    c0 = ctrl.compute(t0, q0, dq0, f0)
    rate = c0["dtheta_f"]
    assert rate != 0.0

    def u_f(t):
        s = np.linspace(t0, t, 9)
        e = f0 + df_n * (s - t0) - np.array([ctrl.desired(si)[3] for si in s])
        ctrl.I_f = I0 + np.trapezoid(e, s)
        ctrl.theta_f = theta_f + rate * (t - t0)
        return ctrl.compute(t, q0, dq0, f0 + df_n * (t - t0))["u_f"]

    h = 1e-6
    num = (u_f(t0 + h) - u_f(t0 - h)) / (2 * h)
    ana = c0["Y1"] + c0["Y2"] * df_n
    assert abs(ana) > 1e-4
    assert num == pytest.approx(ana, rel=1e-5)


def test_estimates_stay_in_bounds_and_torques_finite():
    res = f83.run("ARC", 0.4)
    assert np.all(np.isfinite(res.u))
    _, ctrl, _ = f83.setup("ARC")
    th = res.theta_hat
    p = ctrl.p
    pi_tf = 1.0 / res.internal["K_e_hat"][:, 0]
    lo, hi, e = ctrl.proj_f.lower[0], ctrl.proj_f.upper[0], ctrl.proj_f.eps[0]
    assert np.all(pi_tf > lo - e) and np.all(pi_tf < hi + e)
    assert np.all(th[:, 1 : 1 + p] >= ctrl.proj_th.lower) and np.all(th[:, 1 : 1 + p] <= ctrl.proj_th.upper)
    assert np.all(th[:, 1 + p] >= 0.0) and np.all(th[:, 1 + p] <= ctrl.proj_mu.upper[0])
    v = th[:, 2 + p :]
    assert np.all(v >= ctrl.proj_v.lower) and np.all(v <= ctrl.proj_v.upper)
    assert not np.allclose(th[-1], th[0])  # the estimates moved


def test_lyapunov_nonincreasing_with_exact_model():
    r"""With true θ, K_e, μ = 0, no adaptation and Δ = 0, (8.139) gives dV/dt <= -λ_V V."""
    theta_true = f83.THETA_TRUE
    plant, ctrl, q0 = f83.setup("exact", mu=0.0)
    ctrl = StiffnessARC(
        ctrl.model,
        ctrl.trajectory,
        compensator=ctrl.comp,
        stiffness_bounds=f83.K_E_BOUNDS,
        stiffness0=f83.K_E0,
        theta0=theta_true,
        theta_lower=f83.THETA_MIN,
        theta_upper=f83.THETA_MAX,
        mu0=0.0,
        mu_max=0.4,
        D1=20.0,
        D2=2.5e-4,
        eps_f=0.1,
        K_z=1500.0,
        adapt=False,
        known_stiffness=f83.K_E_TRUE,
        control_dt=2.5e-4,
    )
    # at 1 ms the ZOH error (z2 ~ 1e-4 m/s) is of the size of the small V_p(0): sample faster here
    res = simulate(plant, ctrl, 0.2, q0=q0, control_dt=2.5e-4, physics_dt=2.5e-4)
    true_model = ConstrainedModel(plant.robot, plant.surface)
    V = np.array(
        [
            lyapunov_V(
                res.internal["sigma_f"][k, 0],
                res.internal["x_sigma_p"][k],
                res.internal["z2"][k],
                K_f=1.0 / f83.K_E_TRUE,
                w_f=ctrl.w_f,
                P_sigma_p=ctrl.P_sigma_p,
                M_r=true_model.task_dynamics(res.q[k], res.dq[k])[0],
            )
            for k in range(res.t.size)
        ]
    )
    assert V[0] > 0
    dV = np.diff(V)
    assert np.all(dV <= 1e-4 * V[0])  # non-increasing up to the sampling error of the ZOH
    assert V[-1] < 1e-2 * V[0]  # and it decays (exponentially: lambda_V > 0)


def test_named_errors(setup_arc):
    plant, ctrl, q0 = setup_arc
    kw = dict(
        compensator=ctrl.comp,
        stiffness_bounds=f83.K_E_BOUNDS,
        stiffness0=f83.K_E0,
        theta0=f83.THETA0,
        theta_lower=f83.THETA_MIN,
        theta_upper=f83.THETA_MAX,
    )
    with pytest.raises(GainError):
        StiffnessARC(ctrl.model, ctrl.trajectory, **{**kw}, D1=0.0)
    with pytest.raises(GainError):
        StiffnessARC(ctrl.model, ctrl.trajectory, **{**kw}, K_z=-1.0)
    with pytest.raises(BoundsError):
        StiffnessARC(ctrl.model, ctrl.trajectory, **{**kw, "stiffness_bounds": (1e5, 1e4)})
    with pytest.raises(BoundsError):
        StiffnessARC(ctrl.model, ctrl.trajectory, **{**kw, "stiffness0": 1e6})
    with pytest.raises(BoundsError):
        StiffnessARC(ctrl.model, ctrl.trajectory, **{**kw, "theta0": (10.0, 0.2, 0.2)})
    fresh = StiffnessARC(ctrl.model, ctrl.trajectory, **kw)
    with pytest.raises(NotResetError):
        fresh.step(0.0, Measurement(q0, np.zeros(2), [-10.0]))
    fresh.reset(0.0, Measurement(q0, np.zeros(2), [-5.0]))
    with pytest.raises(NonFiniteError):
        fresh.step(0.0, Measurement(q0, np.zeros(2), [float("nan")]))
    with pytest.raises(NonFiniteError):
        fresh.step(0.0, Measurement(np.array([np.inf, 0.0]), np.zeros(2), [-5.0]))
