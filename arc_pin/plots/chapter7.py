"""Figures 7.3–7.11 of the chapter-7 experiment (PNG files, built with ``plots.common``).

Bars of the Table 7.1 indexes (simulation beside the dissertation's experiment), the payload
estimates (Fig. 7.8), the adapted feedback gains (Fig. 7.9), and DCARC's tracking errors and torques
(Figs. 7.10–7.11).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
from pathlib import Path

import numpy as np

from arc_pin.plots.common import LINESTYLES, new_figure, savefig

_BARS = (
    ("fig_7_3_eM.png", "Fig. 7.3  transient: e_M [rad]", ("eM",)),
    ("fig_7_4_final.png", "Fig. 7.4  final tracking: e_F and L[e_f] [rad]", ("eF", "Lef")),
    ("fig_7_5_L2.png", "Fig. 7.5  average: L2[e] [rad]", ("L2e",)),
    ("fig_7_6_effort.png", "Fig. 7.6  control effort: L[u1], L[u2] [N·m]", ("Lu1", "Lu2")),
    ("fig_7_7_cu.png", "Fig. 7.7  chattering: c_u", ("cu",)),
)
_KEYS = ("eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu")


def _fig(figsize):
    fig, axes = new_figure(1, 1, figsize=figsize)
    return fig, axes[0, 0]


def index_bars(rows: dict, keys, title: str, path: Path, paper: dict | None = None) -> Path:
    """Grouped bars of ``keys`` per controller; hatched bars are the dissertation's numbers."""
    names = list(rows)
    x = np.arange(len(names))
    series = [(k, "sim", [rows[n][k] for n in names]) for k in keys]
    if paper is not None:
        series += [(k, "paper", [paper[n][_KEYS.index(k)] for n in names]) for k in keys]
    w = 0.8 / len(series)
    fig, ax = _fig((9, 3.6))
    for i, (k, src, vals) in enumerate(series):
        ax.bar(
            x - 0.4 + w * (i + 0.5),
            vals,
            w,
            label=f"{k} ({src})",
            hatch="//" if src == "paper" else None,
            alpha=0.6 if src == "paper" else 1.0,
        )
    ax.set_xticks(x, names, rotation=30)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return savefig(fig, path, dpi=110)


def payload_estimates(
    results: dict, path: Path, names=("DCARC", "ASMC", "DCAL", "SLAC"), true_mass: float = 1.0
) -> Path:
    """Fig. 7.8: estimated payload [kg] against time."""
    fig, ax = _fig((7, 3.6))
    for n, ls in zip(names, LINESTYLES, strict=False):
        if n in results:
            r = results[n]
            ax.plot(r.t, r.theta_hat[:, 0], ls, label=n)
    ax.axhline(true_mass, color="k", lw=0.6, label="true")
    ax.set_ylim(-2, 10)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("payload estimate [kg]")
    ax.set_title("Fig. 7.8  estimated payload")
    ax.legend()
    return savefig(fig, path, dpi=110)


def gain_estimates(results: dict, path: Path, names=("PIDAC", "ARCAG")) -> Path:
    """Fig. 7.9: adapted feedback gains K̂σ1, K̂σ2 [N·m·s/rad] against time."""
    fig, ax = _fig((7, 3.6))
    for n in names:
        if n in results and "K_hat" in results[n].internal:
            r = results[n]
            K = np.asarray(r.internal["K_hat"])
            for j in range(K.shape[1]):
                ax.plot(r.t, K[:, j], label=f"{n} K{j + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("K_sigma estimate [N·m·s/rad]")
    ax.set_title("Fig. 7.9  estimated feedback gains")
    ax.legend()
    return savefig(fig, path, dpi=110)


def errors_and_torques(result, err_path: Path, tau_path: Path, name: str = "DCARC") -> list[Path]:
    """Figs. 7.10–7.11: tracking errors [rad] and torques [N·m] of one run."""
    e = result.q - result.qd
    fig, ax = _fig((7, 3.6))
    for j in range(e.shape[1]):
        ax.plot(result.t, e[:, j], lw=0.8, label=f"e{j + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error [rad]")
    ax.set_title(f"Fig. 7.10  {name} tracking errors")
    ax.legend()
    out = [savefig(fig, err_path, dpi=110)]
    fig, ax = _fig((7, 3.6))
    for j in range(result.u.shape[1]):
        ax.plot(result.t, result.u[:, j], lw=0.8, label=f"u{j + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N·m]")
    ax.set_title(f"Fig. 7.11  {name} control torques")
    ax.legend()
    out.append(savefig(fig, tau_path, dpi=110))
    return out


def table_7_1_figures(
    results: dict, rows: dict, out_dir: Path, paper: dict | None = None, *, workers: int = 1
) -> list[Path]:
    """Write Figures 7.3–7.11 into ``out_dir``; returns the PNG paths (in figure order).

    With ``workers`` > 1 and the ``fork`` start method available (Linux), the nine figures are drawn
    in that many processes (matplotlib spends ~0.2 s of CPU on each); each is given only the runs it
    plots. Otherwise they are drawn here, one after the other.
    """
    out_dir = Path(out_dir)
    jobs: list[tuple] = [(index_bars, rows, keys, title, out_dir / fn, paper) for fn, title, keys in _BARS]
    adaptive = _some(results, ("DCARC", "ASMC", "DCAL", "SLAC"))
    jobs.append((payload_estimates, adaptive, out_dir / "fig_7_8_payload.png"))
    jobs.append((gain_estimates, _some(results, ("PIDAC", "ARCAG")), out_dir / "fig_7_9_gains.png"))
    if "DCARC" in results:
        jobs.append(
            (
                errors_and_torques,
                results["DCARC"],
                out_dir / "fig_7_10_dcarc_errors.png",
                out_dir / "fig_7_11_dcarc_torques.png",
            )
        )
    if workers > 1 and "fork" in mp.get_all_start_methods():
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork")) as ex:
            done = [f.result() for f in [ex.submit(*job) for job in jobs]]
    else:
        done = [job[0](*job[1:]) for job in jobs]
    return [p for d in done for p in (d if isinstance(d, list) else [d])]


def _some(results: dict, names) -> dict:
    return {n: results[n] for n in names if n in results}
