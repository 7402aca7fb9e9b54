"""Figures 7.3-7.11 from synthetic runs: the bars and lines show exactly the given numbers."""

import numpy as np
import pytest

from arc_pin.plots import chapter7

from ._synthetic import arm_result, is_png

KEYS = ("eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu")


@pytest.fixture
def runs():
    return {
        "DCARC": arm_result(1.0),
        "ASMC": arm_result(2.0),
        "ARCAG": arm_result(1.5, internal={"K_hat": np.tile([20.0, 3.0], (50, 1))}),
    }


def test_index_bars_draw_the_simulated_and_the_paper_values(tmp_path, monkeypatch, runs):
    rows = {n: {k: (i + 1) * (j + 1) * 0.01 for j, k in enumerate(KEYS)} for i, n in enumerate(runs)}
    paper = {n: [0.5 * rows[n][k] for k in KEYS] for n in runs}
    drawn = []
    monkeypatch.setattr(chapter7, "savefig", lambda fig, path, **kw: drawn.append(fig) or path)
    chapter7.index_bars(rows, ("eF", "Lef"), "t", tmp_path / "b.png", paper)
    ax = drawn[0].axes[0]
    heights = [round(p.get_height(), 12) for p in ax.patches]
    expected = [rows[n][k] for k in ("eF", "Lef") for n in runs] + [
        0.5 * rows[n][k] for k in ("eF", "Lef") for n in runs
    ]
    assert heights == pytest.approx(expected)
    assert [t.get_text() for t in ax.get_xticklabels()] == list(runs)


def test_payload_gain_error_and_torque_figures(tmp_path, monkeypatch, runs):
    drawn = []
    real = chapter7.savefig
    monkeypatch.setattr(
        chapter7, "savefig", lambda fig, path, **kw: drawn.append(fig) or real(fig, path, **kw)
    )
    p = chapter7.payload_estimates(runs, tmp_path / "payload.png", true_mass=1.0)
    lines = drawn[-1].axes[0].lines
    assert [ln.get_label() for ln in lines] == ["DCARC", "ASMC", "true"]  # DCAL, SLAC absent: skipped
    np.testing.assert_array_equal(lines[1].get_ydata(), runs["ASMC"].theta_hat[:, 0])
    assert is_png(p)
    chapter7.gain_estimates(runs, tmp_path / "gains.png")
    assert [ln.get_label() for ln in drawn[-1].axes[0].lines] == ["ARCAG K1", "ARCAG K2"]
    e, u = chapter7.errors_and_torques(runs["DCARC"], tmp_path / "e.png", tmp_path / "u.png")
    np.testing.assert_array_equal(drawn[-2].axes[0].lines[0].get_ydata(), runs["DCARC"].e[:, 0])
    np.testing.assert_array_equal(drawn[-1].axes[0].lines[1].get_ydata(), runs["DCARC"].u[:, 1])
    assert is_png(e) and is_png(u)


def test_table_7_1_figures_writes_the_nine_pngs(tmp_path, runs):
    rows = {n: dict.fromkeys(KEYS, 0.1) for n in runs}
    paths = chapter7.table_7_1_figures(runs, rows, tmp_path)
    assert len(paths) == 9 and all(is_png(p) for p in paths)
    assert {p.name for p in paths} >= {"fig_7_3_eM.png", "fig_7_8_payload.png", "fig_7_11_dcarc_torques.png"}


def test_table_7_1_figures_in_two_processes_are_the_same_files(tmp_path, runs):
    """Drawn in forked workers (``workers=2``), the nine PNGs are byte for byte the serial ones, in order."""
    rows = {n: dict.fromkeys(KEYS, 0.1) for n in runs}
    serial = chapter7.table_7_1_figures(runs, rows, tmp_path / "serial")
    forked = chapter7.table_7_1_figures(runs, rows, tmp_path / "forked", workers=2)
    assert [p.name for p in forked] == [p.name for p in serial]
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(serial, forked, strict=True))
