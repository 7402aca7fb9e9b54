"""Plotting helpers shared by the figure functions (matplotlib, no display needed).

Figures are built with the object-oriented API (:class:`matplotlib.figure.Figure` with an Agg
canvas), never through ``pyplot``'s global state, so they work headless, in threads and in
notebooks alike. :func:`savefig` writes atomically (temporary file, then rename).

The ``results`` argument of the plotting functions is one
:class:`~arc_pin.simulation.result.Result`, a sequence of them, or a mapping ``label -> Result``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from arc_pin.errors import ShapeError
from arc_pin.io import atomic_path

__all__ = [
    "new_figure",
    "savefig",
    "plot_tracking_errors",
    "plot_torques",
    "plot_estimates",
    "plot_signals",
    "bar_chart",
    "LINESTYLES",
]

#: Line styles in the order the dissertation's figures use them (solid, dashdot, dashed, dotted).
LINESTYLES = ("-", "-.", "--", ":")


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=None, sharex: bool = True, squeeze: bool = False):
    """A new Agg-backed figure and its axes array (``squeeze=False``: always 2-D)."""
    fig = Figure(figsize=figsize or (6.4, 2.2 * nrows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=squeeze)
    return fig, axes


def savefig(fig: Figure, path, *, dpi: int = 120, **kwargs) -> Path:
    """Save ``fig`` to ``path`` atomically; the format comes from the suffix (default ``.png``).

    Returns:
        The written path.
    """
    path = Path(path)
    if not path.suffix:
        path = path.with_suffix(".png")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip("."), **kwargs)
    return path


def _named(results, labels=None) -> list[tuple[str, Any]]:
    if isinstance(results, Mapping):
        items = [(str(k), v) for k, v in results.items()]
    elif isinstance(results, Sequence) and not hasattr(results, "t"):
        items = [(str(i), r) for i, r in enumerate(results)]
    else:
        items = [("", results)]
    if labels is not None:
        labels = list(labels)
        if len(labels) != len(items):
            raise ShapeError(f"expected {len(items)} labels, got {len(labels)}")
        items = [(lab, r) for lab, (_, r) in zip(labels, items, strict=True)]
    return items


def plot_signals(
    t,
    y,
    *,
    axes=None,
    label: str = "",
    ylabel: str = "",
    joint_names=None,
    style: str = "-",
    title: str | None = None,
    **line_kwargs,
):
    """Plot a (N, n) signal against t (N,) [s], one subplot per column; returns (fig, axes)."""
    y = np.asarray(y)
    y = y[:, None] if y.ndim == 1 else y
    n = y.shape[1]
    if axes is None:
        fig, axes = new_figure(n, 1)
        axes = axes[:, 0]
    else:
        axes = np.atleast_1d(axes).ravel()
        fig = axes[0].figure
    for i in range(n):
        ax = axes[i]
        ax.plot(t, y[:, i], style, label=label or None, **line_kwargs)
        name = joint_names[i] if joint_names is not None else f"joint {i + 1}"
        ax.set_ylabel(f"{ylabel} {name}".strip())
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    if title:
        axes[0].set_title(title)
    return fig, axes


def _multi(results, getter, ylabel, *, labels=None, axes=None, title=None, joint_names=None):
    items = _named(results, labels)
    fig = None
    for i, (lab, r) in enumerate(items):
        fig, axes = plot_signals(
            r.t,
            getter(r),
            axes=axes,
            label=lab,
            ylabel=ylabel,
            joint_names=joint_names,
            style=LINESTYLES[i % len(LINESTYLES)],
            title=title,
        )
    if any(lab for lab, _ in items):
        axes[0].legend(fontsize="small")
    return fig, axes


def plot_tracking_errors(
    results, *, labels=None, axes=None, measured: bool = False, title=None, joint_names=None
):
    """Tracking errors e = q − qd [rad] per joint vs time (like Fig. 7.10)."""
    return _multi(
        results,
        (lambda r: r.q_meas - r.qd) if measured else (lambda r: r.q - r.qd),
        "e [rad]",
        labels=labels,
        axes=axes,
        title=title,
        joint_names=joint_names,
    )


def plot_torques(results, *, labels=None, axes=None, title=None, joint_names=None, commanded: bool = False):
    """Applied (or commanded) joint torques u [N·m] per joint vs time (like Fig. 7.11)."""

    def get(r):
        return r.u_cmd if commanded and r.u_cmd is not None else r.u

    return _multi(results, get, "u [N·m]", labels=labels, axes=axes, title=title, joint_names=joint_names)


def plot_estimates(
    results,
    *,
    labels=None,
    ax=None,
    index: int = 0,
    key: str | None = None,
    true_value: float | None = None,
    ylabel: str = "estimate",
    title=None,
):
    """One estimate vs time for several runs (like Fig. 7.8's payload estimates).

    Args:
        results: Result(s).
        labels: legend labels (default: mapping keys).
        ax: axes to draw in (default: a new figure).
        index: column of ``theta_hat`` (or of ``internal[key]``) to plot.
        key: None for ``theta_hat``, else the name of an internal state (e.g. ``"K_hat"``).
        true_value: drawn as a thin horizontal line.
        ylabel: y-axis label (with units).
        title: axes title.

    Returns:
        (fig, ax).
    """
    if ax is None:
        fig, axes = new_figure(1, 1)
        ax = axes[0, 0]
    fig = ax.figure
    items = _named(results, labels)
    for i, (lab, r) in enumerate(items):
        y = r.theta_hat if key is None else r.internal[key]
        y = np.asarray(y).reshape(len(r.t), -1)
        ax.plot(r.t, y[:, index], LINESTYLES[i % len(LINESTYLES)], label=lab or None)
    if true_value is not None:
        ax.axhline(true_value, color="k", lw=0.6, alpha=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    if any(lab for lab, _ in items):
        ax.legend(fontsize="small")
    return fig, ax


def bar_chart(
    values: Mapping[str, float] | Mapping[str, Sequence[float]],
    *,
    ax=None,
    ylabel: str = "",
    ylim=None,
    series_labels=None,
    title=None,
    reference: Mapping[str, float] | None = None,
):
    """Grouped bar chart (Figs. 7.3–7.7): ``{controller: value}`` or ``{controller: [v1, v2, ...]}``.

    ``reference`` (e.g. the dissertation's Table 7.1 numbers) is drawn as black ticks on the bars.
    """
    if ax is None:
        fig, axes = new_figure(1, 1, figsize=(7.0, 3.0))
        ax = axes[0, 0]
    fig = ax.figure
    names = list(values)
    data = np.array([np.atleast_1d(values[k]) for k in names], dtype=float)
    n, m = data.shape
    width = 0.8 / m
    x = np.arange(n)
    for j in range(m):
        lab = series_labels[j] if series_labels is not None else None
        ax.bar(x + (j - (m - 1) / 2) * width, data[:, j], width, label=lab)
    if reference is not None:
        ref = np.array([reference.get(k, np.nan) for k in names], dtype=float)
        ax.scatter(x, ref, marker="_", s=300, color="k", zorder=3, label="dissertation")
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylabel(ylabel)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if title:
        ax.set_title(title)
    if series_labels is not None or reference is not None:
        ax.legend(fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    return fig, ax
