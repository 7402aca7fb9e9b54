"""Controller-step benchmark (µs per ``step`` of every preset, ratio to one standard regressor call).

Usage: ``python benchmarks/bench_controllers.py [--quick] [--json FILE]``,
the same as ``arc-pin bench --only controllers``.
"""

import sys

from arc_pin.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--only", "controllers", *sys.argv[1:]]))
