"""fig-3 (§3.5): quick runs produce the JSON keys and the claims that hold on a short horizon."""

import json

import numpy as np
import pytest

from arc_pin.experiments import fig_3, get
from arc_pin.io import write_json


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig3")
    return fig_3.reproduce(out, quick=True, progress=False, sensitivity=False)


def test_registered():
    assert get("fig-3") is fig_3 and fig_3.NAME == "fig-3" and fig_3.DESCRIPTION


def test_json_keys_and_figures(report, tmp_path):
    for case in ("0", "0.02", "2"):
        for ctrl in ("ARC", "DRC", "AC"):
            v = report.data[case][ctrl]
            for key in ("max_error", "final_error", "theta_final", "theta_max_abs", "u_max_abs"):
                assert key in v
            assert len(v["theta_final"]) == 2 and np.isfinite(v["max_error"])
            assert v["final_error"] <= v["max_error"]
    # the DRC estimate is frozen at its initial value 0
    assert report.data["0"]["DRC"]["theta_max_abs"] == 0.0
    names = sorted(p.name for p in report.figures)
    assert names == sorted(f"fig_3_{i}.png" for i in range(1, 10))
    assert all(p.stat().st_size > 1000 for p in report.figures)
    path = write_json(tmp_path / "fig3.json", report.data)
    assert json.loads(path.read_text())["readings"]["eta"] == pytest.approx(0.2785)
    assert "PASS" in report.text or "FAIL" in report.text


def test_robust_claims_on_short_horizon(report):
    d = report.data
    # d = 0: ARC's transient better than AC's (the transient is within the first second)
    assert d["0"]["ARC"]["max_error"] < d["0"]["AC"]["max_error"]
    # d = 2: AC worst; ARC about DRC; AC estimates very large
    assert d["2"]["AC"]["max_error"] > max(d["2"]["ARC"]["max_error"], d["2"]["DRC"]["max_error"])
    assert d["2"]["ARC"]["max_error"] == pytest.approx(d["2"]["DRC"]["max_error"], rel=0.2)
    assert d["2"]["AC"]["theta_max_abs"] > 20.0
    # no chattering of ARC / DRC inputs
    assert all(d[c][m]["chatter"] < 0.05 for c in ("0", "0.02", "2") for m in ("ARC", "DRC"))
    # z(0) = 0 by the initialization (3.48), for all runs; inputs finite
    for r in report.results.values():
        assert np.allclose(r.z[0], 0.0, atol=1e-12) and np.all(np.isfinite(r.u))


@pytest.mark.parametrize("eta", [fig_3.ETA_DEFAULT, fig_3.ETA_ALTERNATIVE])
def test_conclusions_do_not_hinge_on_the_reading_of_eps(eta):
    """U1: eps = (0.5 eta, eta); the d = 0 ordering holds for both readings."""
    data, _ = fig_3.run_all(eta, t_final=1.0, cases={"0": 0.0})
    v = data["0"]
    assert v["ARC"]["final_error"] < 0.5 * v["DRC"]["final_error"]
    assert v["ARC"]["max_error"] < v["AC"]["max_error"]


def test_quick_run_does_not_judge_long_horizon_claims(report):
    claims = {c["claim"]: c for c in report.data["claims"]}
    na = {k for k, c in claims.items() if c["status"] == "n/a"}
    assert len(na) == 4 and all("claim needs the full horizon 4 s" in claims[k]["detail"] for k in na)
    assert all("final" in k or "estimates approach" in k for k in na)
    judged = [c for k, c in claims.items() if k not in na]
    assert all(
        isinstance(c["pass"], bool) and c["status"] == ("pass" if c["pass"] else "fail") for c in judged
    )
    assert "[n/a] d=0: ARC's estimates approach the true values" in report.text
    # the same data judged as a full run: every claim gets a boolean verdict
    data = {c: report.data[c] for c in fig_3.CASES}
    assert all(isinstance(ok, bool) for _, ok, _ in fig_3.check_claims(data))
