"""Figures 8.2-8.9 from a synthetic constrained run: every line is the recorded signal."""

import numpy as np
import pytest

from arc_pin.plots import chapter8
from arc_pin.plots.common import savefig

from ._synthetic import arm_result, is_png

N = 50


@pytest.fixture
def run():
    t = np.arange(N) * 1e-2
    internal = {
        "e_p": 1e-4 * np.sin(t)[:, None],
        "e_f": np.cos(t)[:, None],
        "lam": -10 + np.sin(t)[:, None],
        "lam_d": np.full((N, 1), -10.0),
        "friction": 2 * np.sin(t)[:, None],
        "theta_hat_pi": np.tile([1.8, 0.18, 0.18, 0.0], (N, 1)),
    }
    return arm_result(1.0, N, p=4, internal=internal)


def test_error_lines_are_the_recorded_errors_one_per_run(run, tmp_path):
    fig, axes = chapter8.plot_position_errors({"ARC": run, "DRC": run})
    lines = axes[0, 0].lines
    assert [ln.get_label() for ln in lines] == ["ARC", "DRC"]
    np.testing.assert_array_equal(lines[0].get_ydata(), run.internal["e_p"][:, 0])
    fig, axes = chapter8.plot_force_errors(run)
    np.testing.assert_array_equal(axes[0, 0].lines[0].get_ydata(), run.internal["e_f"][:, 0])
    assert is_png(savefig(fig, tmp_path / "ef.png"))


def test_forces_estimates_and_torques(run, tmp_path):
    fig, axes = chapter8.plot_contact_forces(run)
    ys = [ln.get_ydata() for ln in axes[0, 0].lines]
    for y, key in zip(ys, ("lam_d", "lam", "friction"), strict=True):
        np.testing.assert_array_equal(y, run.internal[key][:, 0])
    fig, axes = chapter8.plot_constrained_estimates(run, true_values=[3.694, 0.353, 0.363, 0.2])
    assert axes.shape == (2, 1)
    top, bottom = axes[0, 0].lines, axes[1, 0].lines
    assert len(top) == 4 + 4 and len(bottom) == 4 + 4  # four estimates and four true-value lines each
    np.testing.assert_array_equal(top[0].get_ydata(), run.theta_hat[:, 0])
    np.testing.assert_array_equal(bottom[2].get_ydata(), run.internal["theta_hat_pi"][:, 1])
    fig, axes = chapter8.plot_joint_torques(run)
    np.testing.assert_array_equal(axes[0, 0].lines[1].get_ydata(), run.u[:, 1])
    assert is_png(savefig(fig, tmp_path / "u.png"))
