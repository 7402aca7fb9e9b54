"""fig-8.1 quick reproduction: report structure, contact kept, ARC force error converges."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arc_pin.experiments import fig_8_1


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return fig_8_1.reproduce(tmp_path_factory.mktemp("fig81"), quick=True, progress=False)


def test_report_keys_and_figures(report):
    assert report.name == fig_8_1.NAME == "fig-8.1"
    assert set(report.results) == {"nominal/ARC", "nominal/DRC", "disturbed/ARC", "disturbed/DRC"}
    for case in ("nominal", "disturbed"):
        for c in ("ARC", "DRC"):
            m = report.data["runs"][case][c]
            for key in (
                "max_e_p",
                "final_e_p",
                "max_e_f",
                "final_e_f",
                "late_rms_e_p",
                "late_rms_e_f",
                "theta_hat_pi_final",
            ):
                assert key in m
    assert {c["check"].split(" (")[0] for c in report.data["checks"]}
    assert all({"check", "pass", "detail"} <= set(c) for c in report.data["checks"])
    json.dumps(report.data)  # JSON-able
    assert len(report.figures) == 8 and all(p.exists() and p.stat().st_size > 0 for p in report.figures)
    for key in ("U12", "U13", "U18", "U20"):
        assert key in report.text and key in report.data["readings"]


def test_contact_kept_and_arc_force_error_converges(report):
    for r in report.results.values():
        assert np.all(r.internal["lam"] < 0)  # pushing all the time
        assert np.abs(r.internal["phi"]).max() < 1e-9  # on the rigid surface
        assert np.all(np.isfinite(r.u))
    r = report.results["nominal/ARC"]
    ef = np.abs(r.internal["e_f"][:, 0])
    tail = r.t >= 0.8 * r.t[-1]
    assert ef[tail].max() < 0.5 * ef.max()  # the initial force transient decays
    ep = np.abs(r.internal["e_p"][:, 0])
    assert ep[tail].max() < 0.5 * ep.max()


def test_drc_does_not_adapt(report):
    r = report.results["nominal/DRC"]
    np.testing.assert_array_equal(r.theta_hat[-1], np.array(fig_8_1.THETA_C0))
