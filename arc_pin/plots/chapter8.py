"""Figures of §8.1.3 (Figs 8.2–8.9): position/force errors, forces, estimates, torques.

Each function takes one :class:`~arc_pin.simulation.result.Result` of
a :class:`~arc_pin.constrained.plant.ConstrainedPlant` run by :func:`arc_pin.simulate` or a
mapping ``label -> Result`` and returns
``(fig, axes)``; the signals come from ``Result.internal`` (``e_p`` [m], ``e_f`` [N], ``lam`` [N],
``lam_d`` [N], ``friction`` [N], ``theta_hat_pi``).
"""

from __future__ import annotations

import numpy as np

from arc_pin.plots.common import LINESTYLES, _named, new_figure

__all__ = [
    "plot_position_errors",
    "plot_force_errors",
    "plot_contact_forces",
    "plot_constrained_estimates",
    "plot_joint_torques",
]


def _lines(results, key, ylabel, title, labels=None, scale=1.0):
    fig, axes = new_figure(1, 1)
    ax = axes[0, 0]
    items = _named(results, labels)
    for i, (lab, r) in enumerate(items):
        ax.plot(
            r.t,
            scale * np.asarray(r.internal[key]).reshape(len(r.t), -1)[:, 0],
            LINESTYLES[i % len(LINESTYLES)],
            label=lab or None,
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.set_title(title)
    if any(lab for lab, _ in items):
        ax.legend(fontsize="small")
    return fig, axes


def plot_position_errors(results, *, labels=None, title="Position tracking error (Figs 8.2, 8.6)"):
    """Motion error :math:`e_p = r_p - r_{pd}` [m] vs time."""
    return _lines(results, "e_p", "e_p [m]", title, labels)


def plot_force_errors(results, *, labels=None, title="Force tracking error (Figs 8.3, 8.7)"):
    r"""Force error :math:`e_f = \lambda - \lambda_d` [N] vs time."""
    return _lines(results, "e_f", "e_f [N]", title, labels)


def plot_contact_forces(result, *, title="Interaction force (Fig. 8.4)"):
    """Desired and actual normal force f_n and the friction force on the robot [N] (Fig. 8.4)."""
    fig, axes = new_figure(1, 1)
    ax = axes[0, 0]
    ax.plot(result.t, result.internal["lam_d"][:, 0], "--", label="desired f_n")
    ax.plot(result.t, result.internal["lam"][:, 0], "-", label="actual f_n")
    ax.plot(result.t, result.internal["friction"][:, 0], "-.", label="friction force")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title)
    return fig, axes


def plot_constrained_estimates(
    result, *, names=("p1", "p2", "p3", "mu"), true_values=None, title="Parameter estimates (Figs 8.5, 8.8)"
):
    r"""Estimates vs t: adapted :math:`\hat\theta_c` (top), projected :math:`\hat\theta_{c\pi}` (bottom).

    With the smooth projection and :math:`l_\theta = 0` (§8.1.3) :math:`\hat\theta_c` itself may leave
    :math:`\Omega_\theta`; the law only uses :math:`\hat\theta_{c\pi}`, which stays within the bounds
    plus :math:`\varepsilon_\theta`. True values (if given) are thin horizontal lines.
    """
    fig, axes = new_figure(2, 1, figsize=(6.4, 4.6))
    for ax, th, lab in (
        (axes[0, 0], np.asarray(result.theta_hat), "adapted"),
        (axes[1, 0], np.asarray(result.internal["theta_hat_pi"]), "projected (used)"),
    ):
        for i in range(th.shape[1]):
            (line,) = ax.plot(result.t, th[:, i], LINESTYLES[i % len(LINESTYLES)], label=names[i])
            if true_values is not None:
                ax.axhline(true_values[i], color=line.get_color(), lw=0.6, alpha=0.6)
        ax.set_ylabel(f"{lab} estimate")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small", ncol=4)
    axes[1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(title)
    return fig, axes


def plot_joint_torques(result, *, title="Joint torques (Fig. 8.9)"):
    """Joint torques u [N·m] of both joints in one axes (Fig. 8.9)."""
    fig, axes = new_figure(1, 1)
    ax = axes[0, 0]
    for i in range(result.u.shape[1]):
        ax.plot(result.t, result.u[:, i], LINESTYLES[i % len(LINESTYLES)], label=f"joint {i + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u [N·m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title)
    return fig, axes
