"""``python -m arc_pin.viz --serve [--port N] [--parent-pid PID]``: the viewer's Meshcat server."""

import sys

from arc_pin.viz.server import serve_main


def main(argv: list[str] | None = None) -> int:
    """Run the server when ``--serve`` is given; otherwise print the usage."""
    argv = sys.argv[1:] if argv is None else argv
    if "--serve" in argv:
        return serve_main(argv)
    print("usage: python -m arc_pin.viz --serve [--port N] [--parent-pid PID]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
