"""The value an experiment returns: a printable table, JSON-able data, figures and results."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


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
    out = []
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
    if skipped:
        text += f"\n{not_judged(t_quick, t_full)}: " + ", ".join(skipped)
    return passed, status, text
