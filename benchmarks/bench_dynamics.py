"""Regressor benchmark (µs per Slotine–Li / parameter-space regressor call, ratio to one standard call).

Usage: ``python benchmarks/bench_dynamics.py [--quick] [--json FILE]``.
"""

import argparse
import json
import platform

from arc_pin.benchmarks.dynamics import run
from arc_pin.io import write_json

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    rows = run(quick=args.quick, progress=True)
    for r in rows:
        print(f"{r['name']:44s} {r['robot']:18s} {r['us_p50']:9.2f} us  p99 {r['us_p99']:9.2f}  "
              f"ratio {r['ratio']:6.2f}  {r.get('note', '')}")
    if args.json:
        write_json(args.json, {"rows": rows, "machine": {"python": platform.python_version(),
                                                          "machine": platform.machine(),
                                                          "processor": platform.processor()}})
        print(json.dumps({"written": args.json}))
