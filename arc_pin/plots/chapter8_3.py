"""Figures of the §8.3 demonstration (unknown-stiffness environment, ``sec-8.3``).

Each function takes a mapping ``label -> Result`` of a run of the
:class:`~arc_pin.constrained.compliant.CompliantPlant` by :func:`arc_pin.simulate`
(signals from ``Result.internal``: ``f_n``, ``f_nd``, ``e_f`` [N], ``e_p`` [m], ``K_e_hat`` [N/m]) and
returns ``(fig, axes)``; :func:`all_figures` writes the PNG files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from arc_pin.plots.common import LINESTYLES, _named, new_figure, savefig

__all__ = [
    "plot_force_tracking",
    "plot_force_error",
    "plot_position_error",
    "plot_stiffness_estimate",
    "plot_torques_8_3",
    "all_figures",
]


def _series(results, key, ylabel, title, scale=1.0, *, logy=False):
    fig, axes = new_figure(1, 1)
    ax = axes[0, 0]
    for i, (lab, r) in enumerate(_named(results)):
        y = scale * np.asarray(r.internal[key]).reshape(len(r.t), -1)[:, 0]
        if logy:
            ax.semilogy(r.t, np.maximum(np.abs(y), 1e-12), LINESTYLES[i % 4], label=lab or None)
        else:
            ax.plot(r.t, y, LINESTYLES[i % 4], label=lab or None)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig, axes


def plot_force_tracking(results):
    """Measured normal force f_n and the desired f_nd [N]."""
    fig, axes = new_figure(1, 1)
    ax = axes[0, 0]
    items = _named(results)
    for i, (lab, r) in enumerate(items):
        ax.plot(r.t, r.internal["f_n"][:, 0], LINESTYLES[i % 4], label=f"f_n {lab}")
    ax.plot(items[0][1].t, items[0][1].internal["f_nd"][:, 0], "k:", label="f_nd")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("normal force [N]")
    ax.set_title("Force tracking on the compliant wall")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig, axes


def plot_force_error(results):
    r""":math:`|e_f| = |f_n - f_{nd}|` [N], log scale."""
    return _series(results, "e_f", "|e_f| [N]", "Force tracking error", logy=True)


def plot_position_error(results):
    r""":math:`|e_p|` along the wall [mm], log scale."""
    return _series(results, "e_p", "|e_p| [mm]", "Position error along the wall", 1e3, logy=True)


def plot_stiffness_estimate(results, K_e_true=None):
    """Stiffness estimate 1/pi(theta_f_hat) [N/m] with the true value."""
    fig, axes = _series(results, "K_e_hat", "K_e estimate [N/m]", "Environment stiffness estimate")
    if K_e_true is not None:
        axes[0, 0].axhline(K_e_true, color="k", ls=":", label="true K_e")
        axes[0, 0].legend(fontsize="small")
    return fig, axes


def plot_torques_8_3(results):
    """Joint torques [N·m], one panel per joint."""
    items = _named(results)
    nv = items[0][1].u.shape[1]
    fig, axes = new_figure(nv, 1)
    for j in range(nv):
        ax = axes[j, 0]
        for i, (lab, r) in enumerate(items):
            ax.plot(r.t, r.u[:, j], LINESTYLES[i % 4], label=lab or None)
        ax.set_ylabel(f"u{j + 1} [N·m]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title("Control torques")
    return fig, axes


def all_figures(results, out_dir, *, K_e_true=None) -> list[Path]:
    """Write the five figures as ``sec_8_3_<name>.png`` into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    figs = {
        "force": plot_force_tracking(results)[0],
        "force_error": plot_force_error(results)[0],
        "position_error": plot_position_error(results)[0],
        "stiffness": plot_stiffness_estimate(results, K_e_true)[0],
        "torques": plot_torques_8_3(results)[0],
    }
    return [savefig(f, out / f"sec_8_3_{k}.png") for k, f in figs.items()]
