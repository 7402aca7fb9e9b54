"""The verdict of a run: each failure rule fires on a run built to fail it, and only then."""

from types import SimpleNamespace

import numpy as np

from arc_pin.verdict import diverged, judge


def _run(e_final=0.0, theta=None, u=None):
    t = np.linspace(0.0, 10.0, 1001)
    qd = np.stack([np.sin(t), 0.5 * np.cos(t)], axis=1)  # sweeps 2 rad and 1 rad
    q = qd.copy()
    q[t >= 8.0, 0] += e_final
    th = np.zeros((t.size, 1)) if theta is None else theta
    u = np.zeros((t.size, 2)) if u is None else u
    return SimpleNamespace(t=t, q=q, qd=qd, theta_hat=th, u=u, u_cmd=u)


def test_a_good_run_is_ok():
    v = judge(_run(e_final=0.05), lower=[-1.0], upper=[1.0], effort_limit=[10.0, 0.0])
    assert v.ok and not v.reasons  # 0.05 rad < 5 % of the 2 rad swept by joint 0


def test_tracking_failure_is_relative_to_the_swept_range():
    v = judge(_run(e_final=0.2), joint_names=["a", "b"])
    assert not v.ok and len(v.reasons) == 1 and "tracking failed on a" in v.reasons[0]
    assert abs(v.checks["eF_allowed"][0] - 0.05 * 2.0) < 1e-4


def test_estimate_held_at_a_bound_and_saturation():
    n = 1001
    th = np.where(np.arange(n)[:, None] > 300, 1.0, 0.0)  # at the upper bound for 70 % of the run
    u = np.zeros((n, 2))
    u[:600, 1] = 5.0  # joint 1 at its 5 N·m limit for 60 % of the run
    v = judge(_run(theta=th, u=u), lower=[-1.0], upper=[1.0], effort_limit=[np.inf, 5.0])
    assert not v.ok
    assert any("held at a bound for 70%" in r for r in v.reasons)
    assert any("saturated for 60%" in r for r in v.reasons)
    # a limit of 0 means "not given": never saturated
    assert judge(_run(u=u), effort_limit=[0.0, 0.0]).ok


def test_divergence_is_a_failed_verdict():
    v = diverged(2.7, "q is not finite")
    assert not v.ok and "2.7" in v.reasons[0] and v.to_dict()["checks"]["diverged_at"] == 2.7
