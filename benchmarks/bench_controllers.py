"""Controller-step benchmark (µs per ``step`` of every preset, ratio to one standard regressor call).

Usage: ``python benchmarks/bench_controllers.py [--quick] [--json FILE]``.
"""

import argparse
import json
import platform

from arc_pin.benchmarks.controllers import run
from arc_pin.io import write_json

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    rows = run(quick=args.quick, progress=False)
    for r in rows:
        print(f"{r['name']:44s} {r['robot']:14s} {r['us_p50']:8.2f} us  p99 {r['us_p99']:8.2f}  "
              f"ratio {r['ratio']:6.2f}  {r.get('note', '')}")
    if args.json:
        write_json(args.json, {"rows": rows, "machine": {"python": platform.python_version(),
                                                          "machine": platform.machine(),
                                                          "processor": platform.processor()}})
        print(json.dumps({"written": args.json}))
