"""§8.2: the coordinated ARC law (8.86) of several arms holding one object."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.coordinated import CoordinatedARC
from arc_pin.errors import GainError, NonFiniteError, NotResetError, ShapeError
from arc_pin.experiments import sec_8_2
from arc_pin.protocols import Controller, Measurement


def test_named_errors():
    plant, ctrl, q0 = sec_8_2.setup("ARC")
    kw = dict(compensator=ctrl.comp, theta0=sec_8_2.THETA0, lower=sec_8_2.LOWER, upper=sec_8_2.UPPER)
    with pytest.raises(GainError):
        CoordinatedARC(ctrl.system, ctrl.trajectory, **kw, C_f=0.5)  # C_f A_f + D_f != K_f
    with pytest.raises(ShapeError):
        CoordinatedARC(ctrl.system, ctrl.trajectory, **{**kw, "lower": (0.0,) * 6, "upper": (1.0,) * 6})
    with pytest.raises(NotResetError):
        ctrl.step(0.0, Measurement(q0, np.zeros(4), np.zeros(2)))
    ctrl.reset(0.0, Measurement(q0, np.zeros(4), np.zeros(2)))
    with pytest.raises(NonFiniteError):
        ctrl.step(0.0, Measurement(q0, np.zeros(4), np.array([np.nan, 0.0])))


def test_protocol_signals_and_drc_keeps_its_estimates():
    plant, ctrl, q0 = sec_8_2.setup("DRC")
    assert isinstance(ctrl, Controller)
    plant.reset(0.0, q0)
    y = plant.measure()
    ctrl.reset(0.0, y)
    u = ctrl.step(0.0, y)
    sig = ctrl.signals()
    assert u.shape == (4,) and np.all(np.isfinite(u))
    assert set(sig) == {"theta_hat", "sigma", "e_p", "e_f", "z_f", "I_f", "h_s", "theta_hat_pi", "u_r"}
    np.testing.assert_allclose(sig["e_f"], y.force - np.atleast_1d(ctrl.trajectory.force(0.0)))
    # u = J_q^T u_r (8.86)
    s = ctrl.system.evaluate(y.q, y.dq)
    np.testing.assert_allclose(u, s.Jq.T @ sig["u_r"], rtol=1e-12, atol=1e-12)
    th0 = sig["theta_hat"].copy()
    for k in range(1, 5):
        ctrl.step(k * ctrl.control_dt, y)
    np.testing.assert_array_equal(ctrl.signals()["theta_hat"], th0)  # no adaptation in DRC
