"""sec-8.2 (the §8.2 demonstration, two SCARAs carrying an object): set-up, summary and a quick run."""

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.experiments import sec_8_2
from arc_pin.robots import load_robot
from arc_pin.simulation import Result


def test_trajectory_velocity_and_acceleration_are_the_derivatives_of_the_motion():
    traj, h = sec_8_2.trajectory(), 1e-5
    for t in (0.0, 0.37, 1.9):
        x_m, x_p = traj.motion(t - h)[0], traj.motion(t + h)[0]
        _, v, a = traj.motion(t)
        np.testing.assert_allclose(v, (x_p - x_m) / (2 * h), atol=1e-8)
        v_m, v_p = traj.motion(t - h)[1], traj.motion(t + h)[1]
        np.testing.assert_allclose(a, (v_p - v_m) / (2 * h), atol=1e-7)
    # f_int = (f_e1 - f_e2)/sqrt(2): a squeeze of 10 N per arm at t = 0
    assert traj.force(0.0) == pytest.approx([(10.0 - -10.0) / np.sqrt(2.0), 0.0])


def test_setup_puts_both_tips_on_the_object_at_the_stated_initial_error():
    _, ctrl, q0 = sec_8_2.setup("ARC")
    robot = load_robot("ucb_nsk_scara")
    x0 = sec_8_2.trajectory().motion(0.0)[0] + np.array(sec_8_2.X_ERR0)
    data, fid = robot.model.createData(), robot.model.getFrameId(robot.tip_frame)
    for i, base in enumerate(sec_8_2.BASES):
        pin.framesForwardKinematics(robot.model, data, q0[2 * i : 2 * i + 2])
        np.testing.assert_allclose(data.oMf[fid].translation[:2] + base, x0, atol=1e-9)


def _run(t, e_f, e_p, u):
    n = t.size
    z = np.zeros((n, 4))
    internal = {"e_f": e_f, "e_p": e_p, "grasp_gap": np.full((n, 1), 1e-12)}
    return Result(
        t=t, q=z, dq=z, q_meas=z, dq_meas=z, qd=z, dqd=z, u=u, theta_hat=np.zeros((n, 7)), internal=internal
    )


def test_summary_uses_the_last_second_or_the_second_half():
    n = 11
    t = np.linspace(0.0, 2.0, n)  # window 1 s: the last 6 samples (t >= 1)
    e_f = np.column_stack([np.arange(n, 0, -1.0), np.zeros(n)])  # norm 11 .. 1
    e_p = np.column_stack([np.zeros(n), 1e-3 * np.arange(n, 0, -1.0)])
    s = sec_8_2.summary(_run(t, e_f, e_p, np.full((n, 4), -3.0)))
    assert s["max_norm_e_f_N"] == 11 and s["final_window_max_norm_e_f_N"] == 6
    assert s["max_norm_e_p_mm"] == pytest.approx(11) and s["final_window_max_norm_e_p_mm"] == pytest.approx(6)
    assert s["max_abs_u_Nm"] == 3 and s["max_grasp_gap_m"] == 1e-12
    k = 6  # a 1 s run (t = 0 .. 1): the window is its second half, t >= 0.5
    short = sec_8_2.summary(_run(t[:k], e_f[:k], e_p[:k], np.zeros((k, 4))))
    assert short["final_window_max_norm_e_f_N"] == 8


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return sec_8_2.reproduce(tmp_path_factory.mktemp("sec82"), quick=True, progress=False)


def test_quick_run_starts_from_zero_squeeze_and_keeps_the_grasps(report):
    for case, r in report.results.items():
        # zero torque before t = 0: the internal force starts at 0, so |e_f(0)| = |f_int,d(0)| = 10 sqrt 2 N
        assert np.linalg.norm(r.internal["e_f"][0]) == pytest.approx(10 * np.sqrt(2), rel=1e-6), case
        assert np.linalg.norm(r.internal["e_p"][0]) == pytest.approx(np.hypot(*sec_8_2.X_ERR0), rel=1e-6)
        assert report.data["table"][case]["max_grasp_gap_m"] < 1e-9  # rigid grasps hold
    assert report.data["check_status"]["arc_final_errors_below_drc"] == "n/a"
    assert len(report.data["theta_hat_final_ARC"]) == len(sec_8_2.THETA0)
    assert sorted(p.name for p in report.figures) == ["sec_8_2_e_f.png", "sec_8_2_e_p.png"]
    assert all(p.stat().st_size > 1000 for p in report.figures)
