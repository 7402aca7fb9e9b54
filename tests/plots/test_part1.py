"""Part I figures from synthetic state-space runs: signals per controller, estimates, divergence mark."""

import numpy as np
import pytest

from arc_pin.plots import part1

from ._synthetic import is_png, state_result


@pytest.fixture
def runs():
    return {
        "ARC": state_result(1.0),
        "DRC": state_result(2.0),
        "AC": state_result(3.0, meta={"diverged_at": 0.3}),
    }


@pytest.fixture
def drawn(monkeypatch):
    figs = []
    real = part1.savefig
    monkeypatch.setattr(part1, "savefig", lambda fig, path, **kw: figs.append(fig) or real(fig, path, **kw))
    return figs


def test_plot_signal_draws_each_controller_and_marks_a_divergence(runs, drawn, tmp_path):
    p = part1.plot_signal(runs, "z", 0, tmp_path / "z.png", title="Fig. 3.1", ylabel="z1", note="U1 reading")
    assert is_png(p)
    ax = drawn[0].axes[0]
    data = [ln for ln in ax.lines if ln.get_label() in runs]
    assert [ln.get_label() for ln in data] == ["ARC", "DRC", "AC"]
    np.testing.assert_array_equal(data[1].get_ydata(), runs["DRC"].z[:, 0])
    assert any("AC diverged at 0.300 s" in t.get_text() for t in ax.texts)
    assert any("U1 reading" in t.get_text() for t in drawn[0].texts)


def test_plot_signal_u_x_time_window_and_controller_subset(runs, drawn, tmp_path):
    part1.plot_signal(
        runs, "x", 1, tmp_path / "x.png", title="x", ylabel="x2", controllers=["ARC"], t_max=0.2
    )
    (line,) = [ln for ln in drawn[0].axes[0].lines if ln.get_label() == "ARC"]
    keep = runs["ARC"].t <= 0.2
    np.testing.assert_array_equal(line.get_xdata(), runs["ARC"].t[keep])
    np.testing.assert_array_equal(line.get_ydata(), runs["ARC"].x[keep, 1])
    part1.plot_signal(runs, "u", 0, tmp_path / "u.png", title="u", ylabel="u", ylim=(-1, 1))
    assert drawn[1].axes[0].get_ylim() == (-1, 1)


def test_plot_estimates_draws_the_adaptive_controllers_and_the_true_values(runs, drawn, tmp_path):
    p = part1.plot_estimates(runs, [-2.0, -3.0], tmp_path / "th.png", title="Fig. 3.2")
    assert is_png(p)
    labels = [ln.get_label() for ln in drawn[0].axes[0].lines]
    assert labels[:4] == ["ARC theta1", "ARC theta2", "AC theta1", "AC theta2"]  # DRC is not adaptive here
    est = drawn[0].axes[0].lines[3]
    np.testing.assert_array_equal(est.get_ydata(), runs["AC"].theta_hat[:, 1])
    true_lines = [ln for ln in drawn[0].axes[0].lines if ln.get_linestyle() == "-."]
    assert sorted(ln.get_ydata()[0] for ln in true_lines) == [-3.0, -2.0]
