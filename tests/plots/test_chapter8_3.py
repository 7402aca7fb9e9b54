"""The §8.3 figures from synthetic runs: log-scale errors of |signal|, the true stiffness line, PNGs."""

import numpy as np
import pytest

from arc_pin.plots import chapter8_3

from ._synthetic import arm_result, is_png

N = 40


def _run(k):
    t = np.arange(N) * 1e-2
    internal = {
        "f_n": (10 + k * np.sin(t))[:, None],
        "f_nd": np.full((N, 1), 10.0),
        "e_f": (k * np.sin(t) - 0.5)[:, None],
        "e_p": (1e-3 * k * np.cos(t))[:, None],
        "K_e_hat": np.linspace(5e3, 1.5e4, N)[:, None],
    }
    return arm_result(k, N, internal=internal)


@pytest.fixture
def runs():
    return {"ARC": _run(1.0), "DRC": _run(2.0)}


def test_errors_are_drawn_as_magnitudes_on_a_log_axis(runs):
    fig, axes = chapter8_3.plot_force_error(runs)
    ax = axes[0, 0]
    assert ax.get_yscale() == "log"
    np.testing.assert_allclose(ax.lines[1].get_ydata(), np.abs(runs["DRC"].internal["e_f"][:, 0]))
    fig, axes = chapter8_3.plot_position_error(runs)
    np.testing.assert_allclose(
        axes[0, 0].lines[0].get_ydata(), 1e3 * np.abs(runs["ARC"].internal["e_p"][:, 0])
    )


def test_force_tracking_stiffness_and_torques(runs):
    fig, axes = chapter8_3.plot_force_tracking(runs)
    assert [ln.get_label() for ln in axes[0, 0].lines] == ["f_n ARC", "f_n DRC", "f_nd"]
    fig, axes = chapter8_3.plot_stiffness_estimate(runs, K_e_true=2e4)
    assert axes[0, 0].lines[-1].get_ydata()[0] == 2e4
    fig, axes = chapter8_3.plot_torques_8_3(runs)
    assert axes.shape == (2, 1)
    np.testing.assert_array_equal(axes[1, 0].lines[0].get_ydata(), runs["ARC"].u[:, 1])


def test_all_figures_writes_five_pngs(runs, tmp_path):
    paths = chapter8_3.all_figures(runs, tmp_path, K_e_true=2e4)
    assert sorted(p.name for p in paths) == sorted(
        f"sec_8_3_{k}.png" for k in ("force", "force_error", "position_error", "stiffness", "torques")
    )
    assert all(is_png(p) for p in paths)
