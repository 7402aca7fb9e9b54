import json
import os
import subprocess
import sys

from arc_pin.cli import build_parser, main


def test_unknown_experiment_is_a_clean_error(capsys):
    assert main(["reproduce", "table-9.9"]) == 2
    err = capsys.readouterr().err
    assert "unknown experiment 'table-9.9'" in err and "table-7.1" in err


def test_list_json_names_controllers_robots_experiments(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "DCARC" in data["controllers"] and len(data["controllers"]) == 10
    assert "ucb_nsk_scara" in data["robots"]
    assert {"table-7.1", "fig-3", "fig-6", "fig-8.1", "sec-8.2", "sec-8.3"} <= set(data["experiments"])


def test_parser_knows_every_subcommand():
    p = build_parser()
    for argv in (
        ["list"],
        ["reproduce", "table-7.1", "--json", "x.json", "--out", "d"],
        ["run", "--robot", "panda"],
        ["bench", "--json", "b.json"],
        ["bench", "--only", "plant"],
    ):
        assert p.parse_args(argv).cmd == argv[0]


def test_console_script_entry_point_runs():
    out = subprocess.run(
        [sys.executable, "-m", "arc_pin.cli", "--help"], capture_output=True, text=True, check=True
    ).stdout
    assert "reproduce" in out and "bench" in out


def test_reproduce_without_out_or_json_writes_under_arc_pin_out_and_strict_passes(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "sec-8.2", "--quick", "--no-progress", "--strict"]) == 0
    out = capsys.readouterr().out
    folder = tmp_path / "arc-pin-out" / "sec-8.2"
    data = json.loads((folder / "sec-8.2.json").read_text())
    assert data["checks"] and list(folder.glob("*.png"))
    assert f"results of sec-8.2 in arc-pin-out{os.sep}sec-8.2{os.sep}" in out
    assert "strict: every verdict of sec-8.2 is the documented one" in out


def test_reproduce_strict_exits_1_on_an_unexpected_verdict(tmp_path, monkeypatch, capsys):
    from arc_pin.experiments import report, sec_8_2

    checks = report.expected_verdicts("sec-8.2", quick=True)
    first = next(iter(checks))
    # a run (faked: the CLI's plumbing is under test) whose first check fails where the docs say PASS
    verdicts = {c: {"pass": True, "fail": False, "n/a": None}[v] for c, v in checks.items()}
    verdicts[first] = False
    fake = report.Report(name="sec-8.2", text="", data={"checks": verdicts})
    monkeypatch.setattr(sec_8_2, "reproduce", lambda out, **kw: fake)
    monkeypatch.chdir(tmp_path)
    argv = ["reproduce", "sec-8.2", "--quick", "--no-progress", "--json", "r.json", "--strict"]
    assert main(argv) == 1
    assert f"sec-8.2: unexpected FAIL: {first}" in capsys.readouterr().err
    assert main(argv[:-1]) == 0  # without --strict the verdicts are reported, not enforced
    assert json.loads((tmp_path / "r.json").read_text())["checks"] == verdicts
    assert not (tmp_path / "arc-pin-out").exists()  # --json alone writes only that file


def test_run_exits_3_and_names_the_reasons_when_the_run_fails_its_verdict(monkeypatch, capsys):
    from arc_pin.experiments import report, run_arm

    verdict = {"ok": False, "reasons": ["tracking failed: joint 2"]}
    fake = report.Report(name="run", text="", data={"verdict": verdict})
    monkeypatch.setattr(run_arm, "run", lambda **kw: fake)
    assert main(["run", "--robot", "ucb_nsk_scara", "--no-progress"]) == 3
    err = capsys.readouterr().err
    assert "FAILED its verdict" in err and "tracking failed: joint 2" in err
    verdict.update(ok=True, reasons=[])
    assert main(["run", "--robot", "ucb_nsk_scara", "--no-progress"]) == 0


def test_list_json_names_the_parameter_spaces_and_the_verified_arms(capsys):
    from arc_pin.experiments.zoo import VERIFIED
    from arc_pin.parameters import PRESETS
    from arc_pin.robots import EXAMPLE_ROBOT_DATA_ARMS, available_robots

    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["uncertain"] == list(PRESETS)
    bundled = [r for r in available_robots() if r not in EXAMPLE_ROBOT_DATA_ARMS]
    unverified = set(EXAMPLE_ROBOT_DATA_ARMS) - set(VERIFIED)
    assert set(bundled) | set(VERIFIED) == set(data["robots"]) and not unverified & set(data["robots"])


def test_the_former_name_fig_8_3_is_an_error_naming_sec_8_3(capsys):
    assert main(["reproduce", "fig-8.3", "--quick"]) == 2
    err = capsys.readouterr().err
    assert "'fig-8.3' is now called 'sec-8.3'" in err and "Fig. 8.3 is a §8.1 force error" in err
