"""Plant-step benchmark (µs per step, real-time factor).

Usage: ``python benchmarks/bench_plant.py [--quick] [--json FILE]``,
the same as ``arc-pin bench --only plant``.
"""

import sys

from arc_pin.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--only", "plant", *sys.argv[1:]]))
