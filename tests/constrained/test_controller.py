"""ConstrainedARC (8.27)/(8.44): bounded estimates, finite torque, named errors, DRC = no adaptation."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.controller import ConstrainedARC
from arc_pin.constrained.model import ConstrainedModel
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import GainError, NonFiniteError, NotResetError, ShapeError
from arc_pin.experiments import fig_8_1 as F
from arc_pin.protocols import Measurement
from arc_pin.simulation import simulate


def _kwargs(**over):
    kw = dict(
        compensator=DynamicCompensator(1, Dz=40.0, Az=[[0.0]], Bz=[[1.0]], Cz=[[400.0]]),
        A_f=10.0,
        C_f=0.001,
        D_f=0.01,
        K_sigma=1000.0,
        theta_c0=F.THETA_C0,
        lower=F.THETA_C_MIN,
        upper=F.THETA_C_MAX,
        eps_theta=0.01,
        gamma=F.GAMMA,
        delta_p=6.0,
    )
    kw.update(over)
    return kw


@pytest.fixture(scope="module")
def arc_run():
    plant, ctrl, q0, u_init = F.setup(adapt=True)
    return ctrl, simulate(plant, ctrl, 0.3, x0=(q0, None, u_init), control_dt=5e-3, physics_dt=1e-3)


def test_estimates_stay_in_projection_range_and_torque_finite(arc_run):
    ctrl, res = arc_run
    th = res.internal["theta_hat_pi"]
    lo = np.array(F.THETA_C_MIN) - 0.01
    hi = np.array(F.THETA_C_MAX) + 0.01
    assert np.all(th >= lo - 1e-12) and np.all(th <= hi + 1e-12)
    assert np.all(np.isfinite(res.u))
    assert np.any(np.abs(res.theta_hat[-1] - np.array(F.THETA_C0)) > 1e-6)  # it adapts


def test_sigma_definitions(arc_run):
    ctrl, res = arc_run
    # (8.19) sigma_f = C_f z_f + D_f I_f and (8.15)/(8.17) sigma_p(0) = 0 from the compensator start
    s = res.internal["sigma"]
    np.testing.assert_allclose(
        s[:, 0], 0.001 * res.internal["z_f"][:, 0] + 0.01 * res.internal["I_f"][:, 0], atol=1e-15
    )
    assert abs(s[0, 1]) < 1e-12
    # I_f is the (Euler) integral of e_f at the control rate
    np.testing.assert_allclose(
        res.internal["I_f"][1:, 0], np.cumsum(res.internal["e_f"][:-1, 0]) * 5e-3, atol=1e-12
    )


def test_box_projection_keeps_estimates_in_box():
    plant, _, q0, u_init = F.setup()
    model = ConstrainedModel(plant.robot, plant.kin.surface, _space(), K_f=0.02)
    ctrl = ConstrainedARC(model, F.trajectory(), projection="box", **_kwargs(gamma=[1e4, 1e4, 1e4, 1e3]))
    res = simulate(plant, ctrl, 0.2, x0=(q0, None, u_init), physics_dt=1e-3)
    assert np.all(res.theta_hat >= np.array(F.THETA_C_MIN)) and np.all(
        res.theta_hat <= np.array(F.THETA_C_MAX)
    )
    assert np.all(np.isfinite(res.u))


def test_drc_keeps_estimates():
    plant, ctrl, q0, u_init = F.setup(adapt=False)
    res = simulate(plant, ctrl, 0.05, x0=(q0, None, u_init), physics_dt=1e-3)
    np.testing.assert_array_equal(res.theta_hat, np.tile(F.THETA_C0, (res.t.size, 1)))


def _space():
    from arc_pin.parameters import make_parameter_space
    from arc_pin.robots import load_robot

    return make_parameter_space(load_robot("ucb_nsk_scara"), "scara_p", include_friction=False)


def _model(K_f=0.02):
    plant, _, _, _ = F.setup()
    return ConstrainedModel(plant.robot, plant.kin.surface, _space(), K_f=K_f)


def test_named_errors_for_bad_gains():
    model = _model()
    traj = F.trajectory()
    with pytest.raises(GainError, match="C_f A_f \\+ D_f = K_f"):
        ConstrainedARC(model, traj, **_kwargs(D_f=0.02))
    with pytest.raises(GainError):
        _model(K_f=-0.02)
    with pytest.raises(GainError):
        _model(K_f=0.0)
    with pytest.raises(GainError):
        ConstrainedARC(model, traj, **_kwargs(A_f=0.0))
    with pytest.raises(GainError):
        ConstrainedARC(model, traj, **_kwargs(K_sigma=[1000.0, -1.0]))
    with pytest.raises(GainError):
        ConstrainedARC(model, traj, **_kwargs(gamma=0.0))
    with pytest.raises(ShapeError):
        ConstrainedARC(model, traj, **_kwargs(theta_c0=[1.0, 2.0]))
    with pytest.raises(GainError):
        ConstrainedARC(model, traj, **_kwargs(compensator=DynamicCompensator(2, Dz=40.0)))


def test_non_finite_input_and_reset():
    plant, ctrl, q0, _ = F.setup()
    with pytest.raises(NotResetError):
        ctrl.step(0.0, Measurement(q0, np.zeros(2), [-10.0]))
    ctrl.reset(0.0, Measurement(q0, np.zeros(2), [-10.0]))
    u = ctrl.step(0.0, Measurement(q0, np.zeros(2), [-10.0]))
    assert u.shape == (2,) and np.all(np.isfinite(u))
    with pytest.raises(NonFiniteError):
        ctrl.step(0.005, Measurement(q0, np.array([np.nan, 0.0]), [-10.0]))
    with pytest.raises(NonFiniteError):
        ctrl.step(0.005, Measurement(q0, np.zeros(2), [np.inf]))
    with pytest.raises(ShapeError):
        ctrl.step(0.005, Measurement(q0, np.zeros(3), [-10.0]))


def test_case2_measured_friction_equals_adaptive_law_at_true_mu():
    """(8.50): with F_t = -mu lambda d measured, the Case-2 law equals the Case-3 law at mu_hat = mu."""
    from arc_pin.constrained.model import friction_direction
    from arc_pin.control.robust import NoRobust

    plant, _, q0, _ = F.setup()
    model = ConstrainedModel(plant.robot, plant.kin.surface, _space(), K_f=0.02)
    traj = F.trajectory()
    th = [3.0, 0.3, 0.3]
    common = dict(robust=NoRobust(), delta_p=0.0, adapt=False)
    a = ConstrainedARC(model, traj, **_kwargs(theta_c0=th + [0.2], **common))
    b = ConstrainedARC(
        model,
        traj,
        friction="measured",
        **_kwargs(theta_c0=th, lower=[0, 0, 0], upper=[6, 0.6, 0.6], gamma=[1, 1, 1], **common),
    )
    rng = np.random.default_rng(3)
    for ctrl in (a, b):
        ctrl.reset(0.0, Measurement(q0, np.zeros(2), [-10.0]))
    for k in range(5):
        dq = plant.kin.evaluate(q0, np.zeros(2)).Jq_inv @ np.array([0.0, rng.uniform(-0.2, 0.2)])
        lam = rng.uniform(-20, -5)
        s = plant.kin.evaluate(q0, dq)
        F_t = -0.2 * lam * friction_direction(s.v_t)
        np.testing.assert_allclose(
            b.step(0.005 * k, Measurement(q0, dq, np.r_[lam, F_t])),
            a.step(0.005 * k, Measurement(q0, dq, [lam])),
            rtol=1e-10,
            atol=1e-10,
        )
    with pytest.raises(ShapeError):
        b.step(0.1, Measurement(q0, np.zeros(2), [-10.0]))  # Case 2 needs F_t


def test_case2_closed_loop_and_saturation():
    plant, _, q0, u_init = F.setup()
    model = ConstrainedModel(plant.robot, plant.kin.surface, _space(), K_f=0.02)
    ctrl = ConstrainedARC(
        model,
        F.trajectory(),
        friction="measured",
        **_kwargs(theta_c0=[1.8, 0.18, 0.18], lower=[0, 0, 0], upper=[6, 0.6, 0.6], gamma=[150, 150, 150]),
    )
    res = simulate(plant, ctrl, 0.3, x0=(q0, None, u_init), physics_dt=1e-3)
    assert res.theta_hat.shape == (res.t.size, 3)
    assert np.all(res.internal["lam"] < 0) and np.abs(res.internal["e_p"]).max() < 1e-3
    np.testing.assert_array_equal(res.u, res.u_cmd)  # far from the limits: no clipping


def test_saturation_clips_applied_torque():
    plant, ctrl, q0, u_init = F.setup()
    plant.effort_limit = np.array([3.0, 1.0])
    res = simulate(plant, ctrl, 0.1, x0=(q0, None, u_init), physics_dt=1e-3)
    assert np.all(np.abs(res.u) <= np.array([3.0, 1.0]))
    assert np.any(np.abs(res.u_cmd) > np.array([3.0, 1.0]))
    np.testing.assert_array_equal(res.u, np.clip(res.u_cmd, -np.array([3.0, 1.0]), [3.0, 1.0]))
