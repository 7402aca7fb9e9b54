"""sec-8.3 (the §8.3 demonstration): quick run, report keys, ARC force error decreasing."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arc_pin.experiments import sec_8_3
from arc_pin.experiments.report import Report


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return sec_8_3.reproduce(tmp_path_factory.mktemp("sec83"), quick=True, progress=False)


def test_module_interface():
    assert sec_8_3.NAME == "sec-8.3"
    assert isinstance(sec_8_3.DESCRIPTION, str) and sec_8_3.DESCRIPTION


def test_report_keys_and_figures(report):
    assert isinstance(report, Report)
    assert report.name == "sec-8.3"
    assert set(report.results) == {"ARC", "DRC", "exact", "ARC-disturbed"}
    assert set(report.data["table"]) == {"ARC", "DRC", "exact", "ARC-disturbed"}
    for row in report.data["table"].values():
        assert {
            "max_abs_e_f_N",
            "final_window_max_e_f_N",
            "max_abs_e_p_mm",
            "final_window_max_e_p_mm",
            "K_e_hat_final_N_per_m",
            "max_abs_u_Nm",
            "contact_lost_samples",
            "settle_e_f_s",
        } <= set(row)
    assert "checks" in report.data
    json.dumps(report.data)  # JSON-able
    assert len(report.figures) == 5 and all(p.exists() and p.stat().st_size > 0 for p in report.figures)
    assert "ARC" in report.text and "DRC" in report.text


def test_arc_force_error_decreasing(report):
    res = report.results["ARC"]
    e_f = np.abs(res.internal["e_f"][:, 0])
    t = res.t
    n = t.size // 4
    assert e_f[0] > 1.0  # a real initial force error (5 N)
    assert e_f[-n:].max() < 0.2 * e_f[:n].max()
    assert np.all(np.isfinite(res.u))
    assert res.meta["contact_lost_samples"] == 0


def test_drc_keeps_its_stiffness_and_arc_adapts(report):
    arc, drc, exact = (report.results[k] for k in ("ARC", "DRC", "exact"))
    assert np.all(drc.internal["K_e_hat"][:, 0] == drc.internal["K_e_hat"][0, 0])
    assert np.all(exact.internal["K_e_hat"][:, 0] == pytest.approx(sec_8_3.K_E_TRUE))
    k = arc.internal["K_e_hat"][:, 0]
    assert k[0] == pytest.approx(sec_8_3.K_E0)
    assert k[-1] > k[0]  # moves from the 4x-too-soft start toward the true stiffness


def test_quick_run_judges_only_the_short_horizon_checks(report):
    checks, status = report.data["checks"], report.data["check_status"]
    assert set(status) == set(checks)
    for key in sec_8_3.FULL_HORIZON_CHECKS:  # final accuracy / ultimate bound: need the 6 s run
        assert checks[key] is None and status[key] == "n/a"
    judged = {k: v for k, v in checks.items() if k not in sec_8_3.FULL_HORIZON_CHECKS}
    assert judged and all(isinstance(v, bool) for v in judged.values())
    assert all(status[k] == ("pass" if v else "fail") for k, v in judged.items())
    # what the short run does show: finite torques, contact kept, the initial errors decay
    assert judged["a_torque_bounded_finite"] and judged["a_contact_kept"]
    assert judged["b_arc_force_error_decays"] and judged["b_arc_position_error_decays"]
    assert "n/a (quick run: horizon 0.6 s; claim needs the full horizon 6 s)" in report.text
