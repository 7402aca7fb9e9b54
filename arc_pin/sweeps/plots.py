"""Figures of a sweep: index distributions per controller, and an index against a swept variable."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

__all__ = ["distributions", "against"]

_UNITS = {"eM": "rad", "eF": "rad", "L2e": "rad", "cu": "-"}


def _save(fig, path: Path) -> Path:
    from arc_pin.io import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def _by_controller(summaries: Sequence[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for s in summaries:
        out.setdefault(s["spec"]["controller"], []).append(s)
    return out


def distributions(
    summaries: Sequence[dict], path: Path, keys: Sequence[str] = ("eM", "eF", "L2e", "cu")
) -> Path:
    """Box plots (5–95 % whiskers) of ``keys`` per controller, one panel per index; written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _by_controller(summaries)
    names = list(groups)
    fig, axes = plt.subplots(len(keys), 1, figsize=(max(6.0, 0.8 * len(names) + 2), 2.2 * len(keys)))
    for ax, k in zip(axes if len(keys) > 1 else [axes], keys, strict=True):
        ax.boxplot([[s[k] for s in groups[n]] for n in names], whis=(5, 95), showfliers=True)
        ax.set_xticks(range(1, len(names) + 1), names, fontsize=8)
        ax.set_ylabel(f"{k} [{_UNITS.get(k, '')}]")
        ax.grid(alpha=0.3)
    axes_list = axes if len(keys) > 1 else [axes]
    axes_list[0].set_title(f"{len(summaries)} runs: distributions per controller (whiskers 5-95 %)")
    fig.tight_layout()
    return _save(fig, path)


def against(
    summaries: Sequence[dict], field: str, path: Path, keys: Sequence[str] = ("eM", "eF", "L2e", "cu")
) -> Path:
    """Each index of ``keys`` against the swept number ``field``, one marker series per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(keys), figsize=(3.2 * len(keys), 3.0))
    for ax, k in zip(axes, keys, strict=True):
        for name, group in _by_controller(summaries).items():
            ax.plot([s["spec"][field] for s in group], [s[k] for s in group], ".", label=name)
        ax.set_xlabel(field)
        ax.set_ylabel(k)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)
