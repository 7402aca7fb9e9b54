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


def test_quick_run_does_not_judge_long_horizon_claims(report):
    checks = {c["check"]: c for c in report.data["checks"]}
    assert all(c["status"] in ("pass", "fail", "n/a") for c in checks.values())
    for c in checks.values():
        assert (c["pass"] is None) == (c["status"] == "n/a")
        assert c["pass"] is None or c["status"] == ("pass" if c["pass"] else "fail")
    na = {name for name, c in checks.items() if c["status"] == "n/a"}
    # ARC vs DRC over the second half (x4), the jumps at t = 2, 4, 6 s, the slow disturbance
    assert len(na) == 6
    prefixes = ("ARC better than DRC", "friction-induced jumps", "robust to f_r")
    assert all(name.startswith(prefixes) for name in na)
    assert all("claim needs the full horizon 8 s" in checks[name]["detail"] for name in na)
    # the bounds that a short run can violate are judged, and hold
    judged = [c for c in checks.values() if c["status"] != "n/a"]
    assert len(judged) == 5 and all(c["pass"] is True for c in judged)
    assert "[n/a] ARC better than DRC in motion (nominal" in report.text
    assert "FAIL" not in report.text
