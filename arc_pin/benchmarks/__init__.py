"""Benchmarks behind ``arc-pin bench`` and ``benchmarks/run.py``.

Each module here (``dynamics``, ``plant``, ``controllers``, ``loop``) has
``run(quick=False, progress=True) -> list[dict]``: rows with at least ``name``, ``robot``,
``us_p50``, ``us_p99`` and ``ratio`` (time over one ``pin.computeJointTorqueRegressor`` call on the
same robot, timed in the same run; ``loop``'s closed-loop row is over MuJoCo's bare ``mj_step``).
No timing is ever asserted in tests; the numbers go into the README and docs/performance.md.
"""

from __future__ import annotations

import importlib
import platform

from arc_pin.errors import ParameterError

MODULES = ("dynamics", "plant", "controllers", "loop")


def run_all(*, quick: bool = False, progress: bool = True, only: tuple[str, ...] | None = None) -> dict:
    """Run the benchmark modules (all, or those named in ``only``).

    Returns:
        ``{"rows": [...], "text": table, "machine": ...}``.
    """
    unknown = sorted(set(only or ()) - set(MODULES))
    if unknown:
        raise ParameterError(f"unknown benchmark {unknown}; expected some of {list(MODULES)}")
    rows: list[dict] = []
    for name in only or MODULES:
        mod = importlib.import_module(f"{__name__}.{name}")
        rows.extend(mod.run(quick=quick, progress=progress))
    head = f"{'benchmark':44s} {'robot':14s} {'p50 [us]':>10s} {'p99 [us]':>10s} {'ratio':>8s}  note"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['name']:44s} {r['robot']:14s} {r['us_p50']:10.2f} {r['us_p99']:10.2f} "
            f"{r.get('ratio', float('nan')):8.2f}  {r.get('note', '')}"
        )
    machine = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor(),
    }
    return {"rows": rows, "text": "\n".join(lines), "machine": machine}
