"""Plot helpers: headless figures from Results, atomic savefig (PNG really written)."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.plots.common import bar_chart, plot_estimates, plot_torques, plot_tracking_errors, savefig

from ._synthetic import arm_result


def _result(scale=1.0):
    n = 101
    return arm_result(scale, n, internal={"K_hat": np.ones((n, 2))})


def test_figures_and_atomic_savefig(tmp_path):
    runs = {"DCARC": _result(1.0), "ASMC": _result(2.0)}
    fig, axes = plot_tracking_errors(runs)
    assert len(axes) == 2
    np.testing.assert_allclose(axes[0].lines[1].get_ydata(), runs["ASMC"].e[:, 0])
    p = savefig(fig, tmp_path / "sub" / "errors")
    assert p.suffix == ".png" and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "sub").glob(".*"))  # no temporary left behind
    fig, _ = plot_torques(runs["DCARC"])
    savefig(fig, tmp_path / "u.pdf")
    assert (tmp_path / "u.pdf").read_bytes()[:4] == b"%PDF"
    fig, ax = plot_estimates(runs, true_value=1.0, ylabel="m_p [kg]")
    assert len(ax.lines) == 3
    fig, ax = plot_estimates(runs, key="K_hat", index=1)
    fig, ax = bar_chart({"DCARC": 0.0201, "ASMC": 0.0301}, ylabel="e_M [rad]", reference={"DCARC": 0.0201})
    fig, ax = bar_chart({"DCARC": [30.6, 6.4], "ASMC": [32.1, 6.2]}, series_labels=["L[u1]", "L[u2]"])
    savefig(fig, tmp_path / "bars.png")
    with pytest.raises(ValueError):
        plot_tracking_errors(runs, labels=["only one"])
