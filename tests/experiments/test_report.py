"""Verdicts of the dissertation's claims, shared by every experiment (arc_pin.experiments.report)."""

import json
from pathlib import Path

import pytest

from arc_pin import experiments
from arc_pin.errors import ResultFileError, UnknownExperimentError
from arc_pin.experiments import report


def test_judge():
    claims = [("bound", True, "x"), ("final", False, "y", report.FULL_HORIZON)]
    assert report.judge(claims, None, 4.0) == [("bound", True, "x"), ("final", False, "y")]
    quick = report.judge(claims, 1.0, 4.0)
    assert quick[0] == ("bound", True, "x")
    assert quick[1][1] is None and quick[1][2].startswith("n/a (quick run: horizon 1 s;")
    assert quick[1][2].endswith("measured: y")
    assert [report.verdict(v) for v in (True, False, None)] == ["PASS", "FAIL", "n/a"]


def test_judge_checks_marks_long_horizon_checks_not_judged_on_a_quick_run():
    checks = {"bounded": True, "final_better": False}
    passed, status, text = report.judge_checks(checks, ("final_better",), 0.5, 8.0)
    assert passed == {"bounded": True, "final_better": None}
    assert status == {"bounded": "pass", "final_better": "n/a"}
    assert text.startswith("bounded=PASS, final_better=n/a") and "horizon 0.5 s" in text
    passed, status, _ = report.judge_checks(checks, ("final_better",), None, 8.0)
    assert passed == checks and status == {"bounded": "pass", "final_better": "fail"}
    assert [r["status"] for r in report.claim_records([("a", True, ""), ("b", None, "")])] == ["pass", "n/a"]


# --- the documented verdicts and reproduce --strict ---------------------------------------------------
def _layouts():
    """The same three verdicts in each layout the experiments write."""
    recs = [("a", True), ("b", False), ("c", None)]
    return [
        {"_conclusions": [{"claim": c, "pass": p, "detail": ""} for c, p in recs]},
        {"claims": [{"claim": c, "pass": p, "status": report.verdict(p).lower()} for c, p in recs]},
        {"checks": [{"check": c, "pass": p} for c, p in recs]},
        {"checks": dict(recs), "check_status": {}},
    ]


def test_check_verdicts_reads_every_layout():
    for data in _layouts():
        assert report.check_verdicts(data) == {"a": "pass", "b": "fail", "c": "n/a"}
    with pytest.raises(ResultFileError, match="expected '_conclusions', 'claims' or 'checks'"):
        report.check_verdicts({"table": []})


def test_unexpected_verdicts_names_every_kind_of_difference(tmp_path, monkeypatch):
    table = {"x": {"full": {"a": "pass", "b": "fail", "c": "n/a"}, "quick": {"a": "pass"}}}
    path = tmp_path / "expected.json"
    path.write_text(json.dumps(table))
    monkeypatch.setattr(report, "EXPECTED_FILE", path)
    data = _layouts()[0]
    assert report.unexpected_verdicts("x", data) == []
    flipped = {
        "_conclusions": [
            {"claim": "a", "pass": False},
            {"claim": "b", "pass": True},
            {"claim": "d", "pass": True},
        ]
    }
    lines = report.unexpected_verdicts("x", flipped)
    assert "x: unexpected FAIL: a" in lines and "x: documented FAIL, now PASS: b" in lines
    assert "x: check missing from the run: c" in lines
    assert any(line.startswith("x: check not documented") and line.endswith(": d") for line in lines)
    assert len(lines) == 4
    # a quick run is compared with the quick verdicts
    assert report.unexpected_verdicts("x", {"checks": {"a": True}}, quick=True) == []
    with pytest.raises(UnknownExperimentError, match="expected one of: x"):
        report.expected_verdicts("y")


def test_every_experiment_has_documented_verdicts_and_the_docs_show_them():
    table = json.loads(report.EXPECTED_FILE.read_text())
    assert sorted(table) == sorted(experiments.names())
    for runs in table.values():
        assert set(runs) == {"full", "quick"}
        assert all(set(r.values()) <= {"pass", "fail", "n/a"} for r in runs.values())
        assert "n/a" not in runs["full"].values()  # a full run judges every check
    page = (Path(__file__).parents[2] / "docs" / "checks.md").read_text()
    assert report.verdict_table() in page, "docs/checks.md is stale: regenerate it (see its header)"
