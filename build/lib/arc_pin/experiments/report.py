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
    """

    name: str
    text: str
    data: dict[str, Any]
    figures: list[Path] = field(default_factory=list)
    results: dict[str, Any] = field(default_factory=dict)
