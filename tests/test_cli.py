import json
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
    assert {"table-7.1", "fig-3", "fig-6", "fig-8.1", "sec-8.2", "fig-8.3"} <= set(data["experiments"])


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
