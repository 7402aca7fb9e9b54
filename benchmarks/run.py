"""Run every arc_pin benchmark and print the table (same as ``arc-pin bench``).

Usage: ``python benchmarks/run.py [--json FILE] [--quick]``.
"""

import sys

from arc_pin.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
