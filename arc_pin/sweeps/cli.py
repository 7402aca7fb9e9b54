"""The sweep options of ``arc-pin``: the ``sweep`` sub-command and ``reproduce table-7.1 --monte-carlo N``."""

from __future__ import annotations

import argparse
from pathlib import Path

from arc_pin.errors import SweepError

__all__ = ["add_backend_arguments", "add_sweep_parser", "add_monte_carlo_arguments", "monte_carlo"]

#: where ``reproduce table-7.1 --monte-carlo N`` keeps its runs without ``--store``
DEFAULT_MC_STORE = Path("arc-pin-out") / "table-7.1-monte-carlo"


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers N | --dask-local N | --scheduler ADDR`` (mutually exclusive)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="N", help="local processes (default: every core)")
    g.add_argument(
        "--dask-local", type=int, metavar="N", help="a Dask LocalCluster of N workers on 127.0.0.1"
    )
    g.add_argument("--scheduler", metavar="ADDR", help="a running Dask scheduler (tcp://host:8786)")


def _backend(args) -> dict:
    return {"workers": args.workers, "dask_local": args.dask_local, "scheduler": args.scheduler}


def _cmd_sweep(args) -> int:
    from arc_pin.io import write_json
    from arc_pin.sweeps import sweep

    res = sweep(args.spec, args.store, progress=None if not args.no_progress else False, **_backend(args))
    bad = [s for s in res.summaries if s["status"] != "ok"]
    print(
        f"sweep: {len(res.summaries)} runs, {res.computed} computed, {res.skipped} from the store, "
        f"{res.wall_s:.1f} s wall ({res.runs_per_min:.1f} runs/min on {res.backend}); "
        f"{len(bad)} not ok"
    )
    for s in bad:
        print(f"  {s['key']} {s['spec']['controller']}: {s['status']}: {s['message']}")
    print(f"wrote {res.table}")
    for f in res.plots:
        print(f"wrote {f}")
    if args.json:
        data = {
            "computed": res.computed,
            "skipped": res.skipped,
            "wall_s": res.wall_s,
            "runs_per_min": res.runs_per_min,
            "backend": res.backend,
            "table": str(res.table),
            "summaries": res.summaries,
        }
        write_json(args.json, data)
        print(f"wrote {args.json}")
    return 0


def add_sweep_parser(sub) -> None:
    """The ``arc-pin sweep SPEC.toml --store DIR`` sub-command."""
    s = sub.add_parser("sweep", help="many runs from a TOML spec (grid x random draws), resumable")
    s.add_argument("spec", help="the sweep's TOML file (docs/sweeps.md)")
    s.add_argument("--store", required=True, metavar="DIR", help="runs, summary table and plots (resumes)")
    add_backend_arguments(s)
    s.add_argument("--json", metavar="FILE", help="write every run's summary as JSON")
    s.add_argument("--no-progress", action="store_true", help="no progress bar (drawn only on a terminal)")
    s.set_defaults(func=_cmd_sweep)


def add_monte_carlo_arguments(p: argparse.ArgumentParser) -> None:
    """``--monte-carlo N --store DIR`` and the backend options of ``arc-pin reproduce``."""
    p.add_argument(
        "--monte-carlo",
        type=int,
        metavar="N",
        help="table-7.1 only: the ten controllers on N perturbed plants; claims' fractions and index bands",
    )
    p.add_argument(
        "--store", metavar="DIR", help=f"--monte-carlo's runs (resumes; default {DEFAULT_MC_STORE})"
    )
    add_backend_arguments(p)


def monte_carlo(args):
    """The Report of ``reproduce table-7.1 --monte-carlo N`` (SweepError for another experiment)."""
    from arc_pin.sweeps.monte_carlo import reproduce

    if args.name != "table-7.1":
        raise SweepError(f"--monte-carlo runs table-7.1 only, got {args.name!r}")
    store = Path(args.store) if args.store else DEFAULT_MC_STORE
    progress = False if args.no_progress else None
    return reproduce(args.monte_carlo, store, quick=args.quick, progress=progress, **_backend(args))
