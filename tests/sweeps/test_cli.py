import json

from arc_pin.cli import build_parser, main


def test_sweep_parser_and_exclusive_backends(capsys):
    args = build_parser().parse_args(["sweep", "s.toml", "--store", "d", "--dask-local", "2"])
    assert (args.spec, args.store, args.dask_local, args.workers) == ("s.toml", "d", 2, None)
    try:
        build_parser().parse_args(["sweep", "s.toml", "--store", "d", "--workers", "2", "--scheduler", "x"])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("two backends were accepted")
    args = build_parser().parse_args(["reproduce", "table-7.1", "--monte-carlo", "5", "--store", "d"])
    assert (args.monte_carlo, args.store) == (5, "d")


def test_monte_carlo_of_another_experiment_is_an_error(capsys, tmp_path):
    assert main(["reproduce", "fig-3", "--monte-carlo", "2", "--store", str(tmp_path)]) == 2
    assert "table-7.1 only" in capsys.readouterr().err


def test_bad_spec_is_exit_2(tmp_path, capsys):
    bad = tmp_path / "s.toml"
    bad.write_text("[grid]\ncontroller = 'DCARC'\n")
    assert main(["sweep", str(bad), "--store", str(tmp_path / "st")]) == 2
    assert "non-empty list" in capsys.readouterr().err


def test_sweep_json(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('t_final = 0.05\ncontroller = "NPID(NI)"\n')
    out = tmp_path / "out.json"
    assert (
        main(["sweep", str(spec), "--store", str(tmp_path / "st"), "--workers", "1", "--json", str(out)]) == 0
    )
    data = json.loads(out.read_text())
    assert data["computed"] == 1 and data["summaries"][0]["status"] == "ok"
    assert "1 computed" in capsys.readouterr().out
