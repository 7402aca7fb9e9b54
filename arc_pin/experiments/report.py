"""The value an experiment returns: a printable table, JSON-able data, figures and results."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from arc_pin.errors import ResultFileError, UnknownExperimentError


@dataclass
class Report:
    """Outcome of :func:`reproduce` of one experiment.

    Attributes:
        name: experiment name (e.g. ``"table-7.1"``).
        text: human-readable table and conclusions, printed by the CLI.
        data: JSON-able dict written by ``--json``.
        figures: PNG files written into ``out_dir``.
        results: simulation results by case/controller name (``Result`` objects or arrays).
        robot: the Robot the results were simulated on, when there is one (``--view`` plays them
            with it, not with a robot reloaded by name).
    """

    name: str
    text: str
    data: dict[str, Any]
    figures: list[Path] = field(default_factory=list)
    results: dict[str, Any] = field(default_factory=dict)
    robot: Any = None


# --- verdicts of the dissertation's claims ------------------------------------------------------------
#: Marker of a claim about the long-horizon behaviour (final accuracy, convergence, divergence): a quick
#: run does not judge it.
FULL_HORIZON = "full horizon"
VERDICT_LABEL = {"pass": "PASS", "fail": "FAIL", "n/a": "n/a"}


def verdict(passed: bool | None) -> str:
    """``"PASS"``, ``"FAIL"`` or ``"n/a"`` (not judged)."""
    return "n/a" if passed is None else ("PASS" if passed else "FAIL")


def not_judged(t_quick: float, t_full: float) -> str:
    """The verdict text of a check about the long-horizon behaviour on a quick run of ``t_quick`` s."""
    return f"n/a (quick run: horizon {t_quick:g} s; claim needs the full horizon {t_full:g} s)"


def judge(claims, quick_horizon: float | None, full_horizon: float) -> list[tuple[str, bool | None, str]]:
    """Verdicts of ``(claim, ok, detail[, FULL_HORIZON])`` tuples as ``(claim, passed, detail)``.

    On a quick run (``quick_horizon`` [s] not ``None``) a claim marked :data:`FULL_HORIZON` is not
    judged: ``passed`` is ``None`` and the detail says so, followed by the numbers of the short run.
    """
    out: list[tuple[str, bool | None, str]] = []
    for claim, ok, detail, *mark in claims:
        if quick_horizon is not None and FULL_HORIZON in mark:
            out.append((claim, None, f"{not_judged(quick_horizon, full_horizon)}; measured: {detail}"))
        else:
            out.append((claim, bool(ok), detail))
    return out


def claim_records(claims) -> list[dict]:
    """The JSON list of claims: ``{"claim", "pass" (bool or None), "status", "detail"}``."""
    return [{"claim": c, "pass": ok, "status": verdict(ok).lower(), "detail": d} for c, ok, d in claims]


def judge_checks(
    checks: dict[str, bool], full_horizon: tuple[str, ...], t_quick: float | None, t_full: float
) -> tuple[dict[str, bool | None], dict[str, str], str]:
    """Verdicts of named checks; on a quick run (``t_quick`` [s]) those in ``full_horizon`` are not judged.

    Returns:
        ``(checks, status, text)``: ``checks`` with ``None`` for the checks not judged, ``status``
        (``"pass"``, ``"fail"`` or ``"n/a"`` each) and the summary ``"name=PASS, ..."`` (followed by a
        line naming the checks not judged, if any).
    """
    skipped = [k for k in checks if t_quick is not None and k in full_horizon]
    passed = {k: None if k in skipped else bool(v) for k, v in checks.items()}
    status = {k: verdict(v).lower() for k, v in passed.items()}
    text = ", ".join(f"{k}={verdict(v)}" for k, v in passed.items())
    if skipped and t_quick is not None:
        text += f"\n{not_judged(t_quick, t_full)}: " + ", ".join(skipped)
    return passed, status, text


# --- the documented verdicts (the regression gate of ``reproduce --strict``) --------------------------
#: The documented verdict of every check of every experiment, full and quick runs:
#: ``{name: {"full": {check: "pass" | "fail" | "n/a"}, "quick": {...}}}``. docs/checks.md shows it.
EXPECTED_FILE = Path(__file__).with_name("expected_checks.json")


def check_verdicts(data: Mapping[str, Any]) -> dict[str, str]:
    """The verdicts in an experiment's JSON ``data``: check text -> ``"pass"``, ``"fail"`` or ``"n/a"``.

    Reads the three layouts the experiments write: a list of ``{"claim" | "check", "pass", ...}`` records
    under ``"_conclusions"`` (table-7.1), ``"claims"`` (fig-3, fig-6) or ``"checks"`` (fig-8.1), or a
    mapping ``name -> bool | None`` under ``"checks"`` (sec-8.2, sec-8.3).

    Raises:
        ResultFileError: ``data`` holds none of them.
    """
    for key in ("_conclusions", "claims", "checks"):
        records = data.get(key)
        if isinstance(records, list):
            return {str(r.get("claim", r.get("check"))): verdict(r["pass"]).lower() for r in records}
        if isinstance(records, Mapping):
            return {str(k): verdict(None if v is None else bool(v)).lower() for k, v in records.items()}
    raise ResultFileError(
        f"no verdicts in the data (keys {sorted(data)}); expected '_conclusions', 'claims' or 'checks'"
    )


def expected_verdicts(name: str, *, quick: bool = False) -> dict[str, str]:
    """The documented verdicts of experiment ``name`` (``quick``: of its quick run), check -> status.

    Raises:
        UnknownExperimentError: no verdicts are documented for ``name``.
    """
    table = json.loads(EXPECTED_FILE.read_text())
    if name not in table:
        raise UnknownExperimentError(
            f"no documented verdicts for {name!r}; expected one of: {', '.join(table)}"
        )
    return dict(table[name]["quick" if quick else "full"])


def unexpected_verdicts(name: str, data: Mapping[str, Any], *, quick: bool = False) -> list[str]:
    """What differs between the verdicts in ``data`` and the documented ones; empty when none does.

    An unexpected FAIL, a documented FAIL that now passes, a check judged differently, a check that
    disappeared and a check that is not documented are each one line.
    """
    got, want = check_verdicts(data), expected_verdicts(name, quick=quick)
    lines = [f"{name}: check missing from the run: {c}" for c in want if c not in got]
    lines += [
        f"{name}: check not documented (add it to {EXPECTED_FILE.name}): {c}" for c in got if c not in want
    ]
    for c, status in got.items():
        if c in want and status != want[c]:
            what = (
                "unexpected FAIL"
                if status == "fail"
                else f"documented {want[c].upper()}, now {status.upper()}"
            )
            lines.append(f"{name}: {what}: {c}")
    return lines


def verdict_table(names: list[str] | None = None) -> str:
    """The documented verdicts as Markdown (the body of docs/checks.md), one section per experiment."""
    table = json.loads(EXPECTED_FILE.read_text())
    out = []
    for name in names or list(table):
        out += [f"## {name}", ""]
        for run in ("full", "quick"):
            rows = table[name][run]
            count = {s: sum(v == s for v in rows.values()) for s in ("pass", "fail", "n/a")}
            tally = f"{count['pass']} PASS, {count['fail']} FAIL" + (
                f", {count['n/a']} n/a" if count["n/a"] else ""
            )
            cmd = f"arc-pin reproduce {name}" + (" --quick" if run == "quick" else "")
            out += [f"### `{cmd}`: {tally}", "", "| verdict | check |", "|---|---|"]
            out += [f"| {VERDICT_LABEL[v]} | {c.replace('|', '&#124;')} |" for c, v in rows.items()]
            out.append("")
    return "\n".join(out)
