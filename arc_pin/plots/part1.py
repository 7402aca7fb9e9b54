r"""Figures of Part I: Figs 3.1-3.9 (§3.5) and 6.1-6.13 (§6.3), one Result per controller.

Each function draws one figure of the dissertation's kind (a signal of several controllers over
time) and writes it as PNG with matplotlib's Agg backend (no display needed). The caption line under
the title states the readings chosen for values the text lost (e.g. :math:`\varepsilon_i` of §3.5).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from arc_pin.plots.common import savefig


def _figure(figsize=(6.4, 3.6)):
    """An Agg-backed figure and its axes, outside pyplot (importing this never changes the backend)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots()


STYLES = {"ARC": dict(color="C0", ls="-"), "DRC": dict(color="C1", ls="--"), "AC": dict(color="C2", ls=":")}


def _finish(fig, ax, title: str, note: str | None, ylabel: str, path: Path) -> Path:
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title, fontsize=10)
    if note:
        fig.text(0.01, 0.005, note, fontsize=6.5, va="bottom", ha="left", wrap=True)
    fig.tight_layout(rect=(0, 0.04 if note else 0, 1, 1))
    return savefig(fig, path, dpi=110)


def _end_marker(ax, name: str, r) -> None:
    if getattr(r, "diverged_at", None) is not None:
        ax.axvline(r.diverged_at, color=STYLES.get(name, {}).get("color", "k"), lw=0.8, alpha=0.6)
        ax.annotate(
            f"{name} diverged at {r.diverged_at:.3f} s",
            (r.diverged_at, 0.0),
            fontsize=7,
            xycoords=("data", "axes fraction"),
            xytext=(3, 5),
            textcoords="offset points",
        )


def plot_signal(
    results: Mapping[str, Any],
    signal: str,
    index: int,
    path,
    *,
    title: str,
    ylabel: str,
    note: str | None = None,
    controllers: Sequence[str] | None = None,
    t_max: float | None = None,
    ylim: tuple[float, float] | None = None,
) -> Path:
    """One component of a recorded signal (``"z"`` or ``"u"`` or any ``signals`` key) per controller.

    Args:
        results: controller name -> :class:`~arc_pin.simulation.result.Result`.
        signal: ``"u"``, ``"x"`` or a key of ``result.signals``.
        index: component to draw.
        path: output PNG file.
        title: figure title (e.g. ``"Fig. 3.1 tracking error z1, d = 0"``).
        ylabel: axis label with units.
        note: caption (readings of lost values).
        controllers: subset/order of controllers (default all).
        t_max: right end of the time axis [s].
        ylim: optional y range; values outside are clipped by the axes (a diverging AC).
    """
    fig, ax = _figure()
    for name in controllers or list(results):
        r = results[name]
        y = getattr(r, signal) if signal in ("u", "x") else r.signals[signal]
        t = r.t
        m = slice(None) if t_max is None else t <= t_max
        ax.plot(t[m], y[m][:, index], label=name, lw=1.0, **STYLES.get(name, {}))
        _end_marker(ax, name, r)
    if t_max is not None:
        ax.set_xlim(0, t_max)
    if ylim is not None:
        ax.set_ylim(*ylim)
    return _finish(fig, ax, title, note, ylabel, path)


def plot_estimates(
    results: Mapping[str, Any],
    theta_true: Sequence[float],
    path,
    *,
    title: str,
    note: str | None = None,
    controllers: Sequence[str] = ("ARC", "AC"),
    names: Sequence[str] | None = None,
) -> Path:
    r"""Parameter estimates :math:`\hat\theta(t)` of the adaptive controllers with the true values."""
    fig, ax = _figure()
    names = names or [f"theta{j + 1}" for j in range(len(theta_true))]
    for name in controllers:
        if name not in results:
            continue
        r = results[name]
        st = STYLES.get(name, {})
        for j in range(r.theta_hat.shape[1]):
            ax.plot(
                r.t,
                r.theta_hat[:, j],
                lw=1.0,
                color=f"C{3 * j + (0 if name == 'ARC' else 2)}",
                ls=st.get("ls", "-"),
                label=f"{name} {names[j]}",
            )
        _end_marker(ax, name, r)
    for j, v in enumerate(theta_true):
        ax.axhline(v, color="k", lw=0.6, ls="-.", label="true" if j == 0 else None)
    return _finish(fig, ax, title, note, "estimate", path)
