"""User-visible numbers do not drift: each quick reproduction against its stored pre-wave baseline.

``tests/baselines/quick_NAME.json`` is the ``--json`` output of ``arc-pin reproduce NAME --quick`` taken from
the code before the architecture refactor of issue 9. Every number must agree to rounding (relative
``1e-9``, absolute ``1e-12``); strings (verdicts, claim texts) and the key sets must be equal. Timings are
not results and are skipped. The run goes through the same function as the CLI
(``arc_pin.experiments.get(NAME).reproduce(None, quick=True, progress=False)``) and the same JSON writer.

An intended change of a number (an issue says so) is made by regenerating the baseline with
``arc-pin reproduce NAME --quick --json tests/baselines/quick_NAME.json`` in the same commit, with the
reason in its message.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from arc_pin import experiments
from arc_pin.io import write_json

BASELINES = Path(__file__).parent / "baselines"
REL, ABS = 1e-9, 1e-12
#: key fragments of timing fields (wall-clock seconds are not results)
TIMING = ("wall", "elapsed", "seconds", "time_s", "cpu")


def differences(base, new, path: str = "") -> list[str]:
    """Every place where ``new`` differs from ``base`` beyond rounding, as readable lines."""
    if isinstance(base, dict):
        if not isinstance(new, dict):
            return [f"{path}: expected an object, got {type(new).__name__}"]
        out = []
        keys = [k for k in base if not any(w in k.lower() for w in TIMING)]
        extra = sorted(set(new) - set(base))
        if extra:
            out.append(f"{path}: keys not in the baseline: {extra}")
        for k in keys:
            if k not in new:
                out.append(f"{path}/{k}: missing")
            else:
                out += differences(base[k], new[k], f"{path}/{k}")
        return out
    if isinstance(base, list):
        if not isinstance(new, list) or len(new) != len(base):
            return [f"{path}: expected a list of {len(base)}, got {new!r:.80}"]
        return [
            d
            for i, (a, b) in enumerate(zip(base, new, strict=True))
            for d in differences(a, b, f"{path}[{i}]")
        ]
    if isinstance(base, bool) or base is None or isinstance(base, str):
        return [] if new == base and type(new) is type(base) else [f"{path}: {base!r:.80} -> {new!r:.80}"]
    if isinstance(base, int | float):
        if isinstance(new, bool) or not isinstance(new, int | float):
            return [f"{path}: {base!r} -> {new!r:.80}"]
        ok = math.isclose(new, base, rel_tol=REL, abs_tol=ABS)
        return (
            [] if ok else [f"{path}: {base!r} -> {new!r} (relative {abs(new - base) / abs(base or 1):.3g})"]
        )
    raise TypeError(f"{path}: unexpected JSON value {base!r:.80}")


def test_differences_sees_changes_beyond_rounding_only():
    base = {"a": 1.0, "b": [1.0, "PASS", None], "wall_s": 3.0, "c": {"d": True}}
    assert (
        differences(base, {"a": 1.0 + 1e-12, "b": [1.0, "PASS", None], "wall_s": 9.0, "c": {"d": True}}) == []
    )
    assert differences({"x": 0.0}, {"x": 1e-13}) == []
    new = {"a": 1.0 + 1e-6, "b": [1.0, "FAIL", 0.0], "c": {"d": 1}, "e": 2}
    found = differences(base, new)
    assert len(found) == 5, found  # a, b[1], b[2], c/d (bool -> int), extra key e
    assert differences({"l": [1, 2]}, {"l": [1]}) == ["/l: expected a list of 2, got [1]"]


def _stored() -> list[str]:
    return sorted(p.stem.removeprefix("quick_") for p in BASELINES.glob("quick_*.json"))


def test_every_experiment_has_a_baseline():
    assert _stored() == sorted(experiments.names())


@pytest.mark.parametrize("name", _stored())
def test_quick_reproduction_matches_the_baseline(name, tmp_path):
    report = experiments.get(name).reproduce(None, quick=True, progress=False)
    new = json.loads(write_json(tmp_path / "new.json", report.data).read_text())
    base = json.loads((BASELINES / f"quick_{name}.json").read_text())
    found = differences(base, new)
    assert not found, f"{name}: {len(found)} differences from the baseline:\n" + "\n".join(found[:40])
