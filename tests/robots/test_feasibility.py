"""The feasibility report: exact worst case over the box, limits not given, the named refusal."""

import numpy as np
import pinocchio as pin
import pytest

import arc_pin
from arc_pin.control.presets import make_controller
from arc_pin.errors import InfeasibleError
from arc_pin.parameters import make_parameter_space
from arc_pin.robots.feasibility import check_feasible, feasibility_report
from arc_pin.trajectories import Sinusoid, chapter7_trajectory


def test_worst_case_equals_the_worst_vertex_by_rnea(ur5):
    # oracle: rnea of the robot carrying each vertex payload (0 and 4 kg), friction added by hand
    traj = Sinusoid(np.zeros(6), 0.4, 0.3, phase=np.arange(6.0))
    space = make_parameter_space(ur5, "payload", lower=0.0, upper=4.0, nominal=0.0)
    rep = feasibility_report(ur5, traj, space, t_final=2.0, dt=0.01)
    peak = np.zeros(6)
    for m in (0.0, 4.0):
        r = ur5.with_payload_mass(m) if m else ur5
        data = r.model.createData()
        for t in np.arange(0.0, 2.0 + 1e-9, 0.01):
            q, dq, ddq = traj(t)
            tau = pin.rnea(r.model, data, q, dq, ddq) + r.viscous * dq + r.coulomb * np.sign(dq)
            peak = np.maximum(peak, np.abs(tau))
    np.testing.assert_allclose(rep.effort_peak, peak, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rep.effort_margin, ur5.effort_limit - peak, rtol=1e-9, atol=1e-9)
    assert rep.feasible


def test_scara_at_its_10kg_bound_with_friction_is_refused_with_the_joint_time_and_excess():
    scara = arc_pin.load_robot("ucb_nsk_scara")  # bundled friction (not in the dissertation)
    rep = feasibility_report(scara, chapter7_trajectory(), "payload")
    assert not rep.feasible and len(rep.violations) == 1
    msg = rep.violations[0]
    assert "joint_2" in msg and "39.2 N·m" in msg and "t = " in msg and "over" in msg
    with pytest.raises(InfeasibleError, match="What to do"):
        make_controller("DCARC", scara, chapter7_trajectory(), "payload")
    make_controller("DCARC", scara, chapter7_trajectory(), "payload", force=True)  # runs anyway
    nominal = arc_pin.load_robot("ucb_nsk_scara", viscous=0, coulomb=0)  # the §7.4 nominal model
    assert feasibility_report(nominal, chapter7_trajectory(), "payload").feasible


def test_limits_of_zero_are_not_given_and_said_so():
    dp = arc_pin.load_robot("double_pendulum")  # effort and velocity limits 0 in the URDF
    rep = feasibility_report(dp, Sinusoid(np.zeros(2), 0.3, 0.5), "payload", t_final=2.0)
    assert np.all(np.isnan(rep.effort_limit)) and np.all(np.isnan(rep.effort_margin))
    assert any("effort limit not given" in n for n in rep.not_given)
    assert any("velocity limit not given" in n for n in rep.not_given)
    assert rep.feasible  # nothing given, nothing violated
    check_feasible(rep)  # no raise
    assert "note: effort limit not given" in rep.text()


def test_a_report_is_computed_once_per_inputs_and_never_stale(monkeypatch):
    """The same (model, trajectory samples, box) gives the kept report, computed once; any change of
    an input (a payload, the friction, the trajectory, the box, the horizon) computes a new one."""
    import arc_pin.dynamics as dyn

    calls = {"n": 0}
    real = dyn.full_regressor

    def counted(*a, **k):
        calls["n"] += 1
        return real(*a, **k)

    monkeypatch.setattr(dyn, "full_regressor", counted)
    scara = arc_pin.load_robot("ucb_nsk_scara", viscous=0, coulomb=0)
    traj = chapter7_trajectory()
    first = feasibility_report(scara, traj, "payload", t_final=1.0)
    n_first = calls["n"]
    assert n_first > 0
    again = feasibility_report(
        arc_pin.load_robot("ucb_nsk_scara", viscous=0, coulomb=0), traj, "payload", t_final=1.0
    )
    assert again is first and calls["n"] == n_first  # a new Robot object with the same content
    with pytest.raises(ValueError):
        first.effort_peak[0] = 0.0  # shared: read-only
    changed = [
        feasibility_report(
            arc_pin.load_robot("ucb_nsk_scara", viscous=0, coulomb=0, payload_mass=2.0),
            traj,
            "payload",
            t_final=1.0,
        ),
        feasibility_report(arc_pin.load_robot("ucb_nsk_scara"), traj, "payload", t_final=1.0),
        feasibility_report(scara, Sinusoid(np.zeros(2), 0.3, 0.5), "payload", t_final=1.0),
        feasibility_report(
            scara,
            traj,
            make_parameter_space(scara, "payload", lower=0.0, upper=2.0, nominal=1.0),
            t_final=1.0,
        ),
        feasibility_report(scara, traj, "payload", t_final=1.5),
    ]
    assert calls["n"] > n_first * 5  # each computed
    for rep in changed:
        assert rep is not first
        assert not np.array_equal(rep.effort_peak, first.effort_peak) or rep.t_final != first.t_final
