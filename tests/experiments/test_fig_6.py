"""fig-6 (§6.3): quick runs produce the JSON keys, the figures and the robust qualitative claims."""

import numpy as np
import pytest

from arc_pin.experiments import fig_6, get


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig6")
    return fig_6.reproduce(out, quick=True, progress=False, sensitivity=False)


def test_registered():
    assert get("fig-6") is fig_6 and fig_6.NAME == "fig-6" and fig_6.DESCRIPTION


def test_json_keys_and_figures(report):
    for case in ("0", "2", "exp"):
        for ctrl in ("ARC", "DRC", "AC"):
            v = report.data[case][ctrl]
            for key in (
                "max_error",
                "final_error",
                "theta_final",
                "theta_max_abs",
                "u_max_abs",
                "diverged_at",
            ):
                assert key in v
            assert len(v["theta_final"]) == 2
    assert report.data["0"]["DRC"]["theta_final"] == [0.0, 12.5]
    assert sorted(p.name for p in report.figures) == sorted(f"fig_6_{i}.png" for i in range(1, 14))
    assert report.data["readings"]["dM"] == 2.0
    assert all(c["detail"] and c["status"] in ("pass", "fail", "n/a") for c in report.data["claims"])
    assert all((c["pass"] is None) == (c["status"] == "n/a") for c in report.data["claims"])
    assert "PASS" in report.text or "FAIL" in report.text


def test_robust_claims_on_short_horizon(report):
    d = report.data
    # ARC's transient is better than DRC's, with and without disturbance
    for c in ("0", "2"):
        assert d[c]["ARC"]["transient_error"] < d[c]["DRC"]["transient_error"]
    # z(0) = 0 by the initialization, smooth inputs, finite runs
    for r in report.results.values():
        assert np.allclose(r.z[0], 0.0, atol=1e-12) and np.all(np.isfinite(r.u))
    assert all(d[c][m]["chatter"] < 0.05 for c in ("0", "2", "exp") for m in ("ARC", "DRC", "AC"))


@pytest.mark.parametrize("reading", ["default", "alternative"])
def test_conclusions_do_not_hinge_on_the_lost_values(reading):
    """U6: theta_hat(0), d_M and eps_theta; ARC beats DRC in the transient under both readings."""
    data, _ = fig_6.run_all(1.0, fig_6.READINGS[reading], cases={"2": ("sin", 2.0)})
    assert data["2"]["ARC"]["max_error"] < data["2"]["DRC"]["max_error"]
    assert data["2"]["ARC"]["diverged_at"] is None


def test_quick_run_does_not_judge_long_horizon_claims(report):
    claims = {c["claim"]: c for c in report.data["claims"]}
    na = [k for k, c in claims.items() if c["status"] == "n/a"]
    assert len(na) == 7 and all("claim needs the full horizon 8 s" in claims[k]["detail"] for k in na)
    for key in ("final accuracy", "estimates approach", "diverg"):
        assert all(claims[k]["status"] == "n/a" for k in claims if key in k)
    # transient, tracking bound and smoothness claims are judged on the 1 s run
    for key in ("all three track well", "better transient than DRC", "inputs are smooth"):
        (k,) = [k for k in claims if key in k]
        assert claims[k]["pass"] is True
    # the same data judged as a full run: every claim gets a boolean verdict
    data = {c: report.data[c] for c in fig_6.CASES}
    assert all(isinstance(ok, bool) for _, ok, _ in fig_6.check_claims(data))
