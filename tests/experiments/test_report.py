"""Verdicts of the dissertation's claims, shared by every experiment (arc_pin.experiments.report)."""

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
