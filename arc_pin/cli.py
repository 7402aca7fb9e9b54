"""The ``arc-pin`` console script: ``list``, ``reproduce``, ``run``, ``sweep``, ``bench``.

Every sub-command is a thin layer over the Python API (experiments, ``run_arm``, ``bench``), so
the numbers printed here are the ones notebooks and tests get from the same functions.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from arc_pin.errors import ArcPinError
from arc_pin.io import write_json

#: where ``arc-pin reproduce NAME`` writes its figures and JSON when given neither ``--out`` nor ``--json``
DEFAULT_OUT = Path("arc-pin-out")


def _cmd_list(args) -> int:
    from arc_pin import experiments
    from arc_pin.control.presets import PRESET_NAMES
    from arc_pin.experiments.zoo import VERIFIED
    from arc_pin.parameters import PRESETS as SPACES
    from arc_pin.robots import available_robots

    robots = [r for r in available_robots() if not _is_erd(r)] + list(VERIFIED)
    data: dict[str, Any] = {
        "robots": robots,
        "uncertain": list(SPACES),
        "controllers": list(PRESET_NAMES),
        "experiments": {n: experiments.get(n).DESCRIPTION for n in experiments.names()},
    }
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    print("robots:      " + ", ".join(data["robots"]))
    print("controllers: " + ", ".join(data["controllers"]))
    print("uncertain:   " + ", ".join(data["uncertain"]))
    print("experiments:")
    for n, d in data["experiments"].items():
        print(f"  {n:12s} {d}")
    return 0


def _is_erd(name: str) -> bool:
    """Whether ``name`` is an example-robot-data arm (offered only once the zoo verified it)."""
    from arc_pin.robots import EXAMPLE_ROBOT_DATA_ARMS

    return name in EXAMPLE_ROBOT_DATA_ARMS


def _finish(report, args, json_path: Path | None = None) -> int:
    print(report.text)
    json_path = json_path or (Path(args.json) if getattr(args, "json", None) else None)
    if json_path is not None:
        write_json(json_path, report.data)
        print(f"wrote {json_path}")
    for f in report.figures:
        print(f"wrote {f}")
    if getattr(args, "view", False):
        _serve(report)
    return 0


def _serve(report) -> None:
    from arc_pin.viz import serve_results

    serve_results(report.results, robot=getattr(report, "robot", None))


def _cmd_reproduce(args) -> int:
    from arc_pin import experiments

    mod = experiments.get(args.name)
    out = Path(args.out) if args.out else None
    json_path = Path(args.json) if args.json else None
    if out is None and json_path is None:  # the default: everything under ./arc-pin-out/NAME/
        out = DEFAULT_OUT / mod.NAME
        json_path = out / f"{mod.NAME}.json"
    if args.monte_carlo is not None:  # the sweep of arc_pin.sweeps.monte_carlo (figures in its store)
        from arc_pin.sweeps.cli import monte_carlo

        return _finish(monte_carlo(args), args, Path(args.json) if args.json else None)
    report = mod.reproduce(out, quick=args.quick, progress=not args.no_progress)
    code = _finish(report, args, json_path)
    if out is not None:
        print(f"results of {mod.NAME} in {out}{os.sep}")
    if args.strict:
        return _strict(mod.NAME, report.data, args.quick) or code
    return code


def _strict(name: str, data: dict, quick: bool) -> int:
    """1 when a verdict differs from the documented one (:mod:`arc_pin.experiments.report`), else 0."""
    from arc_pin.experiments.report import unexpected_verdicts

    problems = unexpected_verdicts(name, data, quick=quick)
    for line in problems:
        print(f"arc-pin: strict: {line}", file=sys.stderr)
    if not problems:
        print(f"strict: every verdict of {name} is the documented one")
    return 1 if problems else 0


def _cmd_run(args) -> int:
    from arc_pin.experiments import run_arm
    from arc_pin.robots.cli import robot_from_args

    report = run_arm.run(
        robot=robot_from_args(args),
        controller=args.controller,
        uncertain=args.uncertain,
        t_final=args.t_final,
        payload_mass=args.payload_mass,
        payload_bound=args.payload_bound,
        force=args.force,
        out_dir=Path(args.out) if args.out else None,
        progress=not args.no_progress,
    )
    code = _finish(report, args)
    verdict = report.data.get("verdict", {"ok": True})
    if not verdict["ok"]:
        print("arc-pin: WARNING: the run FAILED its verdict:", file=sys.stderr)
        for reason in verdict["reasons"]:
            print(f"  - {reason}", file=sys.stderr)
        return 3
    return code


def _cmd_zoo(args) -> int:
    from arc_pin.experiments import zoo

    report = zoo.reproduce(
        Path(args.out) if args.out else None,
        t_final=args.t_final,
        names=args.names or None,
        progress=not args.no_progress,
    )
    return _finish(report, args)


def _cmd_bench(args) -> int:
    from arc_pin import benchmarks as bench

    data = bench.run_all(quick=args.quick, progress=not args.no_progress, only=args.only or None)
    print(data["text"])
    if args.json:
        write_json(args.json, data)
        print(f"wrote {args.json}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``arc-pin`` (exposed for tests and docs)."""
    p = argparse.ArgumentParser(prog="arc-pin", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)

    s = sub.add_parser("list", help="robots, controllers and experiments")
    s.add_argument("--json", action="store_true", help="machine-readable output")
    s.set_defaults(func=_cmd_list)

    s = sub.add_parser("reproduce", help="run a named reproduction (e.g. table-7.1)")
    s.add_argument("name")
    s.add_argument("--json", metavar="FILE", help="write the results as JSON")
    s.add_argument("--out", metavar="DIR", help="write figures (PNG) into DIR")
    # without --out and --json: figures and NAME.json under ./arc-pin-out/NAME/
    s.add_argument("--quick", action="store_true", help="short horizon (smoke test)")
    s.add_argument("--view", action="store_true", help="serve a Meshcat playback until interrupted")
    s.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 when a check's verdict differs from the documented one (e.g. an unexpected FAIL)",
    )
    s.add_argument("--no-progress", action="store_true", help="no progress bar (drawn only on a terminal)")
    from arc_pin.sweeps.cli import add_monte_carlo_arguments, add_sweep_parser

    add_monte_carlo_arguments(s)
    s.set_defaults(func=_cmd_reproduce)
    add_sweep_parser(sub)

    s = sub.add_parser("run", help="one controller on any arm (bundled, example-robot-data or URDF path)")
    s.add_argument("--robot", required=True, help="bundled or example-robot-data name, or URDF/xacro path")
    from arc_pin.robots.cli import add_loading_arguments

    add_loading_arguments(s)
    from arc_pin.control.presets import PRESET_NAMES
    from arc_pin.parameters import PRESETS as SPACES

    s.add_argument(
        "--controller",
        default="DCARC",
        choices=PRESET_NAMES,
        metavar="NAME",
        help="preset of Table 7.1: " + ", ".join(PRESET_NAMES) + " (default DCARC)",
    )
    s.add_argument(
        "--uncertain",
        default="payload",
        choices=list(SPACES),
        metavar="SPACE",
        help="what θ is: " + ", ".join(SPACES) + " (default payload)",
    )
    s.add_argument(
        "--payload-mass",
        type=float,
        default=None,
        metavar="KG",
        help="true payload mass [kg] >= 0 (default min(2, bound/2))",
    )
    s.add_argument(
        "--payload-bound",
        type=float,
        default=None,
        metavar="KG",
        help="upper payload bound [kg] > 0 of θ's box (default: the largest of 10, 5, 2, 1, 0.5, 0.2 kg "
        "for which a feasible exciting trajectory exists)",
    )
    s.add_argument("--t-final", type=float, default=10.0, metavar="S", help="horizon [s] > 0 (default 10)")
    s.add_argument(
        "--force", action="store_true", help="run even when the feasibility check finds a violated limit"
    )
    s.add_argument("--json", metavar="FILE", help="write indexes, estimate and verdict as JSON")
    s.add_argument("--out", metavar="DIR", help="write the error and torque figures (PNG) into DIR")
    s.add_argument("--view", action="store_true", help="serve a Meshcat playback until interrupted")
    s.add_argument("--no-progress", action="store_true", help="no progress line")
    s.epilog = "exit status: 0 ok, 2 error (e.g. infeasible: see --force), 3 the run failed its verdict"
    s.set_defaults(func=_cmd_run)

    s = sub.add_parser("zoo", help="every example-robot-data robot: loaded and run, or refused with a reason")
    s.add_argument(
        "--t-final", type=float, default=10.0, metavar="S", help="horizon [s] per run (default 10)"
    )
    s.add_argument("--names", nargs="+", metavar="NAME", help="only these example-robot-data names")
    s.add_argument("--json", metavar="FILE", help="write the table as JSON")
    s.add_argument("--out", metavar="DIR", help="write zoo.md (the table) into DIR")
    s.add_argument("--no-progress", action="store_true", help="no progress lines")
    s.set_defaults(func=_cmd_zoo)

    s = sub.add_parser("bench", help="timings of regressors, plant steps and controller steps")
    s.add_argument("--json", metavar="FILE")
    s.add_argument("--quick", action="store_true")
    s.add_argument(
        "--only",
        nargs="+",
        metavar="PART",
        choices=("dynamics", "plant", "controllers", "loop"),
        help="run only these parts (dynamics, plant, controllers, loop: the closed-loop goals)",
    )
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(func=_cmd_bench)
    return p


def _check_outputs(args) -> None:
    """Refuse an unwritable ``--json FILE`` / ``--out DIR`` before a long run, not after it.

    Raises:
        OSError: the folder cannot be created or is not writable (reported in one line by :func:`main`).
    """
    for name in ("json", "out"):
        value = getattr(args, name, None)
        if not isinstance(value, str):
            continue
        folder = Path(value) if name == "out" else Path(value).parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OSError(f"--{name} {value}: cannot create the folder {folder} ({exc.strerror})") from None
        if not os.access(folder, os.W_OK):
            raise PermissionError(f"--{name} {value}: the folder {folder} is not writable")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``arc-pin`` console script."""
    args = build_parser().parse_args(argv)
    try:
        _check_outputs(args)
        return args.func(args)
    except (ArcPinError, OSError) as e:  # a user's mistake (bad input, unwritable path): one line, exit 2
        print(f"arc-pin: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
