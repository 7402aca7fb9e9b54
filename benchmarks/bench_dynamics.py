"""Regressor benchmark (µs per Slotine–Li / parameter-space regressor call, ratio to one standard call).

Usage: ``python benchmarks/bench_dynamics.py [--quick] [--json FILE]``,
the same as ``arc-pin bench --only dynamics``.
"""

import sys

from arc_pin.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--only", "dynamics", *sys.argv[1:]]))
