r"""Reproduction of §3.5 (Figs 3.1-3.9): ARC, DRC and AC on the semi-strict feedback plant (3.52).

Set-up of the text [L2968-3030]: :math:`\dot x_1 = x_2 + \theta_1 x_1^2 + d_1\sin(r_1 x_2)`,
:math:`\dot x_2 = u + \theta_2(x_1^2 + x_2^2)\sin^3 t + d_2\cos(r_2 x_1 x_2)`; bounds
:math:`\theta_1 \in (-3, 0)`, :math:`\theta_2 \in (-4, 0)`, :math:`\delta_i = d_{iM} = 2`; true
:math:`\theta = (-2, -3)`, :math:`r = (2, 3)`; :math:`\hat\theta(0) = 0`; :math:`\varepsilon_\theta = [1, 1]`;
:math:`k_1 = k_2 = 5`, :math:`w_2 = 0.5`, :math:`\Gamma = \mathrm{diag}(5\cdot10^5, 1.5\cdot10^5)`;
:math:`y_d = 0.1\sin(0.5\pi t)` through the filter (3.43) with :math:`\beta_1 = 80`, :math:`\beta_2 = 1600`,
initialized by (3.48); 1 ms sampling; cases :math:`d_1 = d_2 \in \{0, 0.02, 2\}`.

Readings of values the text lost (U1, U2 of docs/readings.md):

* :math:`\varepsilon_1 = 0.5\eta`, :math:`\varepsilon_2 = \eta` with the lost glyph read as
  :math:`\eta = \kappa = 0.2785` (U1). The report repeats the comparison with :math:`\eta = 0.4`
  (the other end of the range the figure axes allow) to show the conclusions do not hinge on it.
* plant initial state :math:`x(0) = 0`; plant integrated by RK4 (4 substeps per 1 ms), the control
  held (ZOH), :math:`\hat\theta` integrated by forward Euler at 1 ms (U2).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from arc_pin.control.robust import KAPPA
from arc_pin.experiments.report import FULL_HORIZON, Report, claim_records, judge, verdict
from arc_pin.simulation import Result, simulate
from arc_pin.theory.backstepping import BacksteppingController, section_3_5_disturbance, section_3_5_system

NAME = "fig-3"
DESCRIPTION = "Sec. 3.5: backstepping ARC vs DRC vs AC on plant (3.52), Figs 3.1-3.9"

CASES = {"0": 0.0, "0.02": 0.02, "2": 2.0}
CONTROLLERS = ("ARC", "DRC", "AC")
THETA_TRUE = (-2.0, -3.0)
T_FINAL = 4.0
T_QUICK = 1.0
ETA_DEFAULT = KAPPA
ETA_ALTERNATIVE = 0.4


def make_controllers(
    eta: float = ETA_DEFAULT, d1M: float = 2.0, d2M: float = 2.0, dt: float = 1e-3
) -> dict[str, BacksteppingController]:
    r"""The three controllers of §3.5 with :math:`\varepsilon = (0.5\eta, \eta)` (reading of U1)."""
    S = section_3_5_system(d1M, d2M)
    yd = 0.1 * sp.sin(0.5 * sp.pi * S.ts)
    common: dict[str, Any] = dict(
        k=[5.0, 5.0],
        eps=[0.5 * eta, eta],
        w=[1.0, 0.5],
        gamma=[5e5, 1.5e5],
        theta_hat0=[0.0, 0.0],
        eps_theta=[1.0, 1.0],
        filter_beta=[80.0, 1600.0],
        dt=dt,
    )
    return {m: BacksteppingController(S, yd, mode=m, **common) for m in CONTROLLERS}


def run(
    controller: BacksteppingController, d: float, t_final: float, progress: bool | None = False
) -> Result:
    """One run of a controller on (3.52) with :math:`d_1 = d_2 = d`, from :math:`x(0) = 0`."""
    plant = controller.system.as_plant(THETA_TRUE, section_3_5_disturbance(d, d))
    return simulate(
        plant,
        controller,
        t_final,
        x0=np.zeros(2),
        physics_dt=controller.dt / 4,
        divergence_limit=1e8,
        stop_on_divergence=False,
        progress=progress,
    )


def chatter_index(t: np.ndarray, u: np.ndarray, t_from: float = 0.1) -> float:
    """Fraction of samples after ``t_from`` where the input increment changes sign.

    A smooth input sampled at 1 kHz changes the sign of its increment only at its extrema (a few per
    second, index ≈ 0.001-0.01); a chattering input does it at almost every sample (index → 1).
    """
    m = t >= t_from
    du = np.diff(np.asarray(u)[m].reshape(-1))
    if du.size < 3:
        return 0.0
    s = np.sign(du[np.abs(du) > 1e-12])
    return float(np.mean(s[1:] != s[:-1])) if s.size > 1 else 0.0


def metrics(r: Result) -> dict:
    """The JSON entry of one run.

    Keys: ``max_error`` (max :math:`|z_1|`), ``final_error`` (max :math:`|z_1|` over the last
    quarter), ``theta_final``, ``theta_max_abs``, ``u_max_abs``, ``chatter`` (:func:`chatter_index`)
    and ``diverged_at``.
    """
    z1 = np.abs(r.z[:, 0])
    n = z1.size
    return {
        "max_error": float(z1.max()),
        "final_error": float(z1[(3 * n) // 4 :].max()),
        "theta_final": r.theta_hat[-1].tolist(),
        "theta_max_abs": float(np.abs(r.theta_hat).max()),
        "u_max_abs": float(np.abs(r.u).max()),
        "chatter": chatter_index(r.t, r.u),
        "diverged_at": r.diverged_at,
    }


def run_all(
    eta: float = ETA_DEFAULT, t_final: float = T_FINAL, progress: bool = False, cases=None
) -> tuple[dict, dict]:
    """All cases × controllers: returns (data, results) keyed ``[case][controller]``."""
    ctrls = make_controllers(eta)
    data: dict[str, dict] = {}
    results: dict[str, dict] = {}
    for key, d in (cases or CASES).items():
        data[key], results[key] = {}, {}
        for name, c in ctrls.items():
            r = run(c, d, t_final, progress=None if progress else False)
            results[key][name] = r
            data[key][name] = metrics(r)
    return data, results


def check_claims(data: dict, quick_horizon: float | None = None) -> list[tuple[str, bool | None, str]]:
    """The dissertation's claims of §3.5, each as (claim, passed, numbers) (:func:`judge`).

    Args:
        data: the metrics of :func:`run_all`.
        quick_horizon: horizon [s] of a quick run (the claims about the final accuracy and the
            convergence of the estimates are then ``None``), or ``None`` for the full runs.
    """
    out: list[tuple] = []

    def g(c, m, k):
        return data[c][m][k]

    a, d_, c = (g("0", m, "final_error") for m in CONTROLLERS)
    out.append(
        (
            "d=0: ARC has a much better final accuracy than DRC (ARC < DRC/2)",
            a < 0.5 * d_,
            f"final |z1|: ARC {a:.3g}, DRC {d_:.3g}",
            FULL_HORIZON,
        )
    )
    th, th0 = np.array(THETA_TRUE), np.zeros(2)
    tf = np.array(g("0", "ARC", "theta_final"))
    out.append(
        (
            "d=0: ARC's estimates approach the true values (each error at least halved)",
            bool(np.all(np.abs(tf - th) <= 0.5 * np.abs(th0 - th))),
            f"ARC theta_final {np.round(tf, 3).tolist()} from {th0.tolist()}, true {list(THETA_TRUE)}",
            FULL_HORIZON,
        )
    )
    a, c = g("0", "ARC", "max_error"), g("0", "AC", "max_error")
    out.append(("d=0: ARC has a better transient than AC (max |z1|)", a < c, f"ARC {a:.3g}, AC {c:.3g}"))
    c0, c1 = g("0", "AC", "final_error"), g("0.02", "AC", "final_error")
    out.append(
        (
            "d=0.02: AC's accuracy degrades a lot (final error x3 or more)",
            c1 > 3 * c0,
            f"AC final |z1|: d=0 {c0:.3g} -> d=0.02 {c1:.3g}",
            FULL_HORIZON,
        )
    )
    d0, d1 = g("0", "DRC", "max_error"), g("0.02", "DRC", "max_error")
    out.append(
        (
            "d=0.02: DRC roughly unchanged (within 20 %)",
            abs(d1 - d0) <= 0.2 * d0,
            f"DRC max |z1|: {d0:.3g} -> {d1:.3g}",
        )
    )
    vals = {m: g("0.02", m, "final_error") for m in CONTROLLERS}
    out.append(
        (
            "d=0.02: ARC still the best (final error)",
            vals["ARC"] <= min(vals["DRC"], vals["AC"]),
            ", ".join(f"{m} {v:.3g}" for m, v in vals.items()),
            FULL_HORIZON,
        )
    )
    a, d_ = g("2", "ARC", "max_error"), g("2", "DRC", "max_error")
    out.append(
        (
            "d=2: ARC about the same tracking as DRC (within 20 %)",
            abs(a - d_) <= 0.2 * d_,
            f"max |z1|: ARC {a:.3g}, DRC {d_:.3g}",
        )
    )
    vals = {m: g("2", m, "max_error") for m in CONTROLLERS}
    out.append(
        (
            "d=2: AC has the worst tracking",
            vals["AC"] >= max(vals["ARC"], vals["DRC"]),
            ", ".join(f"{m} {v:.3g}" for m, v in vals.items()),
        )
    )
    ua, ur = g("2", "AC", "u_max_abs"), g("2", "ARC", "u_max_abs")
    ta = g("2", "AC", "theta_max_abs")
    out.append(
        (
            "d=2: AC has a large control effort and very large estimates (|theta| > 10x true)",
            ua > ur and ta > 10 * max(abs(v) for v in THETA_TRUE),
            f"max |u|: AC {ua:.3g}, ARC {ur:.3g}; AC max |theta_hat| {ta:.3g}",
        )
    )
    ch = {f"{m}@{c}": g(c, m, "chatter") for c in CASES for m in ("ARC", "DRC")}
    out.append(
        (
            "ARC and DRC inputs do not chatter (sign changes of du in < 5 % of samples)",
            max(ch.values()) < 0.05,
            f"max index {max(ch.values()):.3g}",
        )
    )
    return judge(out, quick_horizon, T_FINAL)


def _table(data: dict) -> str:
    lines = [
        f"{'case':>6s} {'ctrl':>4s} {'max|z1|':>10s} {'final|z1|':>10s} {'theta_final':>22s} "
        f"{'max|th|':>9s} {'max|u|':>8s} {'chatter':>8s}"
    ]
    for c in CASES:
        for m in CONTROLLERS:
            v = data[c][m]
            th = ", ".join(f"{x:.3g}" for x in v["theta_final"])
            lines.append(
                f"{c:>6s} {m:>4s} {v['max_error']:10.3e} {v['final_error']:10.3e} {th:>22s} "
                f"{v['theta_max_abs']:9.3g} {v['u_max_abs']:8.3g} {v['chatter']:8.4f}"
            )
    return "\n".join(lines)


NOTE = (
    "Readings (U1, U2 of docs/readings.md): eps1 = 0.5*kappa, eps2 = kappa (kappa = 0.2785); x(0) = 0; "
    "RK4 plant, ZOH input, Euler adaptation at 1 ms."
)


def write_figures(results: dict, out_dir: Path, note: str = NOTE) -> list[Path]:
    """Figs 3.1-3.9 as PNG into ``out_dir``."""
    from arc_pin.plots import part1

    out_dir = Path(out_dir)
    figs = []
    labels = {"0": "d1 = d2 = 0", "0.02": "d1 = d2 = 0.02", "2": "d1 = d2 = 2"}
    for i, c in enumerate(CASES):
        n0 = 3 * i + 1
        figs.append(
            part1.plot_signal(
                results[c],
                "z",
                0,
                out_dir / f"fig_3_{n0}.png",
                title=f"Fig. 3.{n0}: tracking error z1, {labels[c]}",
                ylabel="z1",
                note=note,
            )
        )
        figs.append(
            part1.plot_estimates(
                results[c],
                THETA_TRUE,
                out_dir / f"fig_3_{n0 + 1}.png",
                title=f"Fig. 3.{n0 + 1}: estimated parameters, {labels[c]}",
                note=note,
            )
        )
        ctr = ("ARC", "DRC") if c == "2" else CONTROLLERS
        figs.append(
            part1.plot_signal(
                results[c],
                "u",
                0,
                out_dir / f"fig_3_{n0 + 2}.png",
                title=f"Fig. 3.{n0 + 2}: control input, {labels[c]}",
                ylabel="u",
                note=note,
                controllers=ctr,
                t_max=0.8,
            )
        )
    return figs


def reproduce(
    out_dir: Path | None = None,
    *,
    quick: bool = False,
    progress: bool = True,
    eta: float = ETA_DEFAULT,
    sensitivity: bool | None = None,
) -> Report:
    r"""Run §3.5 (3 cases × ARC/DRC/AC), check the claims, write Figs 3.1-3.9 into ``out_dir``.

    Args:
        out_dir: folder for the PNG figures (``None``: no figures).
        quick: 1 s horizon instead of 4 s; the claims about the final accuracy and the convergence
            of the estimates are then reported ``n/a`` (``"pass": None``, ``"status": "n/a"``).
        progress: print progress lines.
        eta: reading of the lost factor of :math:`\varepsilon_i` (U1).
        sensitivity: repeat the claims with the alternative reading :math:`\eta = 0.4` (default: on
            for full runs, off with ``quick``).
    """
    if sensitivity is None:
        sensitivity = not quick
    tf = T_QUICK if quick else T_FINAL
    data, results = run_all(eta, tf, progress)
    qh = tf if quick else None
    claims = check_claims(data, qh)
    text = [
        f"fig-3 (Sec. 3.5), horizon {tf} s, eps = (0.5*eta, eta) with eta = {eta:.4g}",
        _table(data),
        "",
        "Claims of the dissertation:",
    ]
    text += [f"  [{verdict(ok)}] {c}: {d}" for c, ok, d in claims]
    out = {c: data[c] for c in CASES}
    out["readings"] = {
        "eps": [0.5 * eta, eta],
        "eta": eta,
        "x0": [0.0, 0.0],
        "d1M": 2.0,
        "d2M": 2.0,
        "t_final": tf,
        "dt": 1e-3,
        "substeps": 4,
    }
    out["claims"] = claim_records(claims)
    if sensitivity:
        alt = ETA_ALTERNATIVE if eta != ETA_ALTERNATIVE else ETA_DEFAULT
        data2, _ = run_all(alt, tf, False)
        claims2 = check_claims(data2, qh)
        same = [ok1 == ok2 for (_, ok1, _), (_, ok2, _) in zip(claims, claims2, strict=True)]
        text += ["", f"Sensitivity to the reading of U1: eta = {alt:.4g} instead of {eta:.4g}:"]
        text += [f"  [{verdict(ok)}] {c}: {d}" for c, ok, d in claims2]
        text.append(f"  same verdicts for {sum(same)}/{len(same)} claims")
        out["sensitivity"] = {
            "eta": alt,
            "cases": {c: data2[c] for c in CASES},
            "claims": claim_records(claims2),
            "same_verdicts": int(sum(same)),
            "n_claims": len(same),
        }
    figures = write_figures(results, out_dir) if out_dir is not None else []
    flat = {f"{c}/{m}": results[c][m] for c in CASES for m in CONTROLLERS}
    return Report(name=NAME, text="\n".join(text), data=out, figures=figures, results=flat)
