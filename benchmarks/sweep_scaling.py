"""Sweep throughput and its scaling from 1 to 2 workers, on the backends of ``arc_pin.sweeps``.

Usage: ``python benchmarks/sweep_scaling.py [--runs N] [--t-final S] [--json FILE]``.

The runs are the Monte-Carlo Table-7.1 set-up (``arc_pin.sweeps.monte_carlo.spec``: the ten
controllers on perturbed SCARA plants, 10 s at 1 ms), the first ``--runs`` of them. Each backend line
computes the same runs into a fresh store: local processes with 1 and 2 workers, then a Dask
LocalCluster (127.0.0.1) with 1 and 2 workers. The parent imports and warms arc_pin first (one
short run), so the forked workers start warm; Dask's spawned workers do not (their start-up is in
their time, as a user sees it). Reported: wall time, runs/min, CPU seconds per run (from the
runs' own ``wall_s`` and ``cpu_s``) and the 2/1-worker ratio of runs/min, measured in the same invocation.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time


def _line(name: str, todo, **backend) -> dict:
    from arc_pin.sweeps.backends import execute

    with tempfile.TemporaryDirectory() as root:
        t0 = time.perf_counter()
        out = execute(todo, root, **backend)
        wall = time.perf_counter() - t0
    ok = sum(1 for s in out if s.get("status") == "ok")
    per_run = sorted(float(s.get("wall_s", float("nan"))) for s in out)
    cpu = sorted(float(s.get("cpu_s", float("nan"))) for s in out)
    return {
        "backend": name,
        "runs": len(out),
        "ok": ok,
        "wall_s": wall,
        "runs_per_min": 60.0 * len(out) / wall,
        "run_s_median": per_run[len(per_run) // 2] if per_run else float("nan"),
        "cpu_s_median": cpu[len(cpu) // 2] if cpu else float("nan"),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=40, help="runs per backend line (default 40)")
    p.add_argument("--t-final", type=float, default=10.0, help="horizon of each run [s] (default 10)")
    p.add_argument("--json", help="write the lines to this file")
    p.add_argument("--no-dask", action="store_true", help="local processes only")
    a = p.parse_args(argv)

    from arc_pin.sweeps.backends import compute
    from arc_pin.sweeps.monte_carlo import spec

    todo = spec(max(1, -(-a.runs // 10)), t_final=a.t_final).runs()[: a.runs]
    with tempfile.TemporaryDirectory() as warm:  # imports, numba cache, the SCARA's set-up
        compute(spec(1, t_final=0.01).runs()[0].to_dict(), warm)
    lines = [_line("processes, 1 worker", todo, workers=1), _line("processes, 2 workers", todo, workers=2)]
    if not a.no_dask:
        lines += [
            _line("Dask LocalCluster, 1 worker", todo, dask_local=1),
            _line("Dask LocalCluster, 2 workers", todo, dask_local=2),
        ]
    print(f"{len(todo)} runs of {a.t_final:g} s per line, {os.cpu_count()} cores")
    head = ("backend", "wall [s]", "runs/min", "run [s] p50", "CPU [s] p50", "2/1")
    print(f"{head[0]:32s} {head[1]:>9s} {head[2]:>9s} {head[3]:>12s} {head[4]:>12s} {head[5]:>6s}")
    for i, ln in enumerate(lines):
        ratio = ln["runs_per_min"] / lines[i - 1]["runs_per_min"] if i % 2 else float("nan")
        ln["ratio_2_over_1"] = ratio
        r = f"{ratio:6.2f}" if i % 2 else ""
        print(
            f"{ln['backend']:32s} {ln['wall_s']:9.1f} {ln['runs_per_min']:9.1f} {ln['run_s_median']:12.2f} "
            f"{ln['cpu_s_median']:12.2f} {r:>6s}"
        )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(lines, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
