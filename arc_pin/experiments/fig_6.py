r"""Reproduction of §6.3 (Figs 6.1-6.13): MIMO ARC, DRC and AC on plant (6.40).

Set-up of the text [L6228-6286]: plant (6.40)-(6.41), :math:`\theta_1 \in [-1, 1]`,
:math:`\theta_2 \in [10, 15]`, true :math:`\theta = (1, 14)`, :math:`r = (2, 3)`; projection (3.54);
1 ms sampling; :math:`y_d = [\sin(0.5\pi t);\ 0.5\sin(1.2\pi t)]`; filters (6.5) with
:math:`\beta_{11} = 80`, :math:`\beta_{12} = 1600`, :math:`\beta_{21} = 40`; :math:`E_1 = 1`,
:math:`E_2 = I_2`, :math:`Q_1 = 10`, :math:`Q_2 = \mathrm{diag}(100, 100)`,
:math:`\Gamma = \mathrm{diag}(100, 500)`, :math:`k_{z1} = k_{z2} = 0.1`. Cases: ``"0"``
(:math:`d_1 = d_2 = 0`), ``"2"`` (:math:`d_1 = d_2 = 2`) and ``"exp"``: the less rich
:math:`y_d = [1 - e^{-4t};\ 0.5(1 - e^{-4t})]` without disturbance.

Readings of values the text lost (U2, U5-U8 of docs/readings.md), stated in the report and the figures:

* :math:`d_{1M} = d_{2M} = 2`, :math:`\varepsilon_\theta = [1, 1]`, :math:`\hat\theta(0) = [0, 12.5]`
  (middle of the bounds), :math:`x(0) = 0` (U6, U2);
* :math:`\Delta_1 = d_1\sin(r_1x_{2,1})`, :math:`\Delta_2 = d_2\cos(r_2x_1x_{2,1})` (U5);
* :math:`k_{zi} = 1/(4\varepsilon_{ei})` (U7); :math:`\delta_{u1} = \theta_{2M}/\hat\theta_{2\pi}` (the smooth
  bound of :mod:`arc_pin.theory.mimo`; :math:`\le 2/3` here);
* plant by RK4 (2 substeps per 1 ms), ZOH input, Euler adaptation.

The sensitivity check repeats all runs on a 4 s horizon (compared with the first 4 s of the main runs) with
:math:`\hat\theta(0) = [-1, 10]`, :math:`d_{1M} = d_{2M} = 3`, :math:`\varepsilon_\theta = [0.5, 0.5]`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from arc_pin.experiments.fig_3 import chatter_index
from arc_pin.experiments.report import FULL_HORIZON, Report, claim_records, judge, verdict
from arc_pin.simulation import Result, simulate
from arc_pin.theory.mimo import MimoController, section_6_3_disturbance, section_6_3_system

NAME = "fig-6"
DESCRIPTION = "Sec. 6.3: MIMO ARC vs DRC vs AC on plant (6.40), Figs 6.1-6.13"

CONTROLLERS = ("ARC", "DRC", "AC")
CASES = {"0": ("sin", 0.0), "2": ("sin", 2.0), "exp": ("exp", 0.0)}
THETA_TRUE = (1.0, 14.0)
T_FINAL = 8.0
T_QUICK = 1.0
T_SENSITIVITY = 4.0
#: readings of the lost values (U6): default and the alternative used by the sensitivity check
READINGS: dict[str, dict[str, Any]] = {
    "default": {"theta_hat0": [0.0, 12.5], "dM": 2.0, "eps_theta": [1.0, 1.0]},
    "alternative": {"theta_hat0": [-1.0, 10.0], "dM": 3.0, "eps_theta": [0.5, 0.5]},
}


def desired(kind: str, t: sp.Symbol):
    """The desired outputs as SymPy expressions (block 1, block 2)."""
    if kind == "sin":
        return [sp.sin(0.5 * sp.pi * t)], [0.5 * sp.sin(1.2 * sp.pi * t)]
    return [1 - sp.exp(-4 * t)], [0.5 * (1 - sp.exp(-4 * t))]


def make_controller(mode: str, kind: str, reading: dict | None = None, dt: float = 1e-3) -> MimoController:
    """One controller of §6.3 for the trajectory ``kind`` (``"sin"`` or ``"exp"``)."""
    rd = READINGS["default"] if reading is None else reading
    S = section_6_3_system(rd["dM"], rd["dM"])
    return MimoController(
        S,
        desired(kind, S.ts),
        mode=mode,
        E1=1.0,
        Q1=10.0,
        E2=1.0,
        Q2=[100.0, 100.0],
        kz1=0.1,
        kz2=0.1,
        gamma=[100.0, 500.0],
        theta_hat0=rd["theta_hat0"],
        eps_theta=rd["eps_theta"],
        beta1=(80.0, 1600.0),
        beta2=40.0,
        dt=dt,
    )


def run(controller: MimoController, d: float, t_final: float, progress: bool | None = False) -> Result:
    """One run from :math:`x(0) = 0`; a divergence ends the run and is recorded, not raised."""
    plant = controller.system.as_plant(THETA_TRUE, section_6_3_disturbance(d, d))
    return simulate(
        plant,
        controller,
        t_final,
        x0=np.zeros(3),
        physics_dt=controller.dt / 2,
        divergence_limit=1e6,
        stop_on_divergence=False,
        progress=progress,
    )


def metrics(r: Result) -> dict:
    r"""The JSON entry of one run, on :math:`e = [z_1, z_{2,2}]` (the errors of Figs 6.1/6.2).

    Keys: ``max_error`` (max :math:`\|e\|`), ``final_error`` (over the last quarter),
    ``transient_error`` (over the first second), ``z1_max``, ``z22_max``, ``theta_final``,
    ``theta_max_abs``, ``u_max_abs``, ``chatter`` (max over both inputs) and ``diverged_at`` [s].
    """
    e = r.z[:, [0, 2]]
    ne = np.linalg.norm(e, axis=1)
    n = ne.size
    tr = r.t <= 1.0
    return {
        "max_error": float(ne.max()),
        "final_error": float(ne[(3 * n) // 4 :].max()),
        "transient_error": float(ne[tr].max()),
        "z1_max": float(np.abs(e[:, 0]).max()),
        "z22_max": float(np.abs(e[:, 1]).max()),
        "theta_final": r.theta_hat[-1].tolist(),
        "theta_max_abs": float(np.abs(r.theta_hat).max()),
        "u_max_abs": float(np.abs(r.u).max()),
        "chatter": max(chatter_index(r.t, r.u[:, j]) for j in range(r.u.shape[1])),
        "diverged_at": r.diverged_at,
        "t_end": float(r.t[-1]),
    }


def run_all(
    t_final: float = T_FINAL, reading: dict | None = None, progress: bool = False, cases: dict | None = None
) -> tuple[dict, dict]:
    """All cases × controllers: (data, results) keyed ``[case][controller]``."""
    kinds = {kind for kind, _ in (cases or CASES).values()}
    ctrls = {(m, k): make_controller(m, k, reading) for m in CONTROLLERS for k in kinds}
    th0: Any = (reading or READINGS["default"])["theta_hat0"]
    data: dict[str, Any] = {"_theta_hat0": list(th0)}
    results: dict[str, dict] = {}
    for key, (kind, d) in (cases or CASES).items():
        data[key], results[key] = {}, {}
        for m in CONTROLLERS:
            r = run(ctrls[(m, kind)], d, t_final, progress=None if progress else False)
            results[key][m] = r
            data[key][m] = metrics(r)
    return data, results


def _run_data(t_final: float, reading: dict) -> dict:
    return run_all(t_final, reading, False)[0]


def check_claims(data: dict, quick_horizon: float | None = None) -> list[tuple[str, bool | None, str]]:
    """The claims of §6.3, each as (claim, passed, numbers) (:func:`~arc_pin.experiments.report.judge`).

    Args:
        data: the metrics of :func:`run_all`.
        quick_horizon: horizon [s] of a quick run (the claims about the final accuracy, the
            convergence of the estimates and divergence are then ``None``), or ``None``.
    """
    out: list[tuple] = []

    def g(c, m, k):
        return data[c][m][k]

    th = np.array(THETA_TRUE)
    mx = {m: g("0", m, "z1_max") for m in CONTROLLERS}
    out.append(
        (
            "d=0: all three track well (max |z1| < 0.05, the axis of Fig. 6.1)",
            max(mx.values()) < 0.05,
            ", ".join(f"{m} {v:.3g}" for m, v in mx.items()),
        )
    )
    th0 = np.array(data.get("_theta_hat0", READINGS["default"]["theta_hat0"]))

    def approach(c, m):  # every component's error at least halved from its initial value
        return bool(np.all(np.abs(np.array(g(c, m, "theta_final")) - th) <= 0.5 * np.abs(th0 - th)))

    out.append(
        (
            "d=0: ARC and AC estimates approach the true values (error at least halved)",
            approach("0", "ARC") and approach("0", "AC"),
            ", ".join(f"{m} {np.round(g('0', m, 'theta_final'), 3).tolist()}" for m in ("ARC", "AC"))
            + f" from {th0.tolist()}, true {list(THETA_TRUE)}",
            FULL_HORIZON,
        )
    )
    a, d_ = g("0", "ARC", "transient_error"), g("0", "DRC", "transient_error")
    out.append(
        (
            "d=0: ARC has a better transient than DRC (max ||e|| in the first second)",
            a < d_,
            f"ARC {a:.3g}, DRC {d_:.3g}",
        )
    )
    a, d_ = g("0", "ARC", "final_error"), g("0", "DRC", "final_error")
    out.append(
        (
            "d=0: ARC has a much better final accuracy than DRC (< DRC/2)",
            a < 0.5 * d_,
            f"ARC {a:.3g}, DRC {d_:.3g}",
            FULL_HORIZON,
        )
    )
    tr = {m: g("0", m, "transient_error") for m in CONTROLLERS}
    out.append(
        (
            "d=0: AC has the worst transient",
            tr["AC"] >= max(tr["ARC"], tr["DRC"]),
            ", ".join(f"{m} {v:.3g}" for m, v in tr.items()),
        )
    )
    c, d_ = g("0", "AC", "final_error"), g("0", "DRC", "final_error")
    out.append(
        (
            "d=0: AC has a good final accuracy (< DRC/2)",
            c < 0.5 * d_,
            f"AC {c:.3g}, DRC {d_:.3g}",
            FULL_HORIZON,
        )
    )
    fe = {m: g("2", m, "final_error") for m in CONTROLLERS}
    me = {m: g("2", m, "max_error") for m in CONTROLLERS}
    out.append(
        (
            "d=2: ARC still achieves the best tracking (max and final ||e||)",
            me["ARC"] <= min(me["DRC"], me["AC"]) and fe["ARC"] <= min(fe["DRC"], fe["AC"]),
            "max "
            + ", ".join(f"{m} {v:.3g}" for m, v in me.items())
            + "; final "
            + ", ".join(f"{m} {v:.3g}" for m, v in fe.items()),
            FULL_HORIZON,
        )
    )
    dv = g("2", "AC", "diverged_at")
    out.append(
        (
            "d=2: AC has a very large, diverging error (diverges, or error > 3x ARC's)",
            dv is not None or me["AC"] > 3 * me["ARC"],
            f"AC diverged at {dv} s; max ||e|| AC {me['AC']:.3g}, ARC {me['ARC']:.3g}",
            FULL_HORIZON,
        )
    )
    ch = max(g(c, m, "chatter") for c in CASES for m in CONTROLLERS if g(c, m, "diverged_at") is None)
    out.append(
        ("inputs are smooth (sign changes of du in < 5 % of samples)", ch < 0.05, f"max index {ch:.3g}")
    )
    fa = g("exp", "ARC", "final_error")
    out.append(
        (
            "less rich yd: ARC still tracks (final ||e|| < 0.01) with good estimates (error halved)",
            fa < 0.01 and approach("exp", "ARC"),
            f"final ||e|| {fa:.3g}; theta_final {np.round(g('exp', 'ARC', 'theta_final'), 3).tolist()}",
            FULL_HORIZON,
        )
    )
    dv = g("exp", "AC", "diverged_at")
    out.append(
        (
            "less rich yd: AC diverges quickly in the initial transient (sampling only)",
            dv is not None,
            f"AC diverged at {dv} s"
            if dv is not None
            else f"AC did not diverge within {g('exp', 'AC', 't_end'):.3g} s (max ||e|| "
            f"{g('exp', 'AC', 'max_error'):.3g}, final {g('exp', 'AC', 'final_error'):.3g})",
            FULL_HORIZON,
        )
    )
    return judge(out, quick_horizon, T_FINAL)


def _table(data: dict) -> str:
    lines = [
        f"{'case':>5s} {'ctrl':>4s} {'max|e|':>9s} {'final|e|':>9s} {'trans|e|':>9s} "
        f"{'theta_final':>18s} {'max|th|':>8s} {'max|u|':>8s} {'chatter':>8s} {'diverged':>8s}"
    ]
    for c in CASES:
        for m in CONTROLLERS:
            v = data[c][m]
            th = ", ".join(f"{x:.3g}" for x in v["theta_final"])
            dv = "-" if v["diverged_at"] is None else f"{v['diverged_at']:.3f}"
            lines.append(
                f"{c:>5s} {m:>4s} {v['max_error']:9.3e} {v['final_error']:9.3e} "
                f"{v['transient_error']:9.3e} {th:>18s} {v['theta_max_abs']:8.3g} "
                f"{v['u_max_abs']:8.3g} {v['chatter']:8.4f} {dv:>8s}"
            )
    return "\n".join(lines)


NOTE = (
    "Readings (U2, U5-U7 of docs/readings.md): d1M = d2M = 2, eps_theta = [1, 1], theta_hat(0) = [0, 12.5], "
    "x(0) = 0, Delta with x2 -> x2,1, kz = 1/(4 eps_e); RK4 plant, ZOH input, Euler adaptation at 1 ms."
)


def write_figures(results: dict, out_dir: Path, note: str = NOTE) -> list[Path]:
    """Figs 6.1-6.13 as PNG into ``out_dir``."""
    from arc_pin.plots import part1

    out_dir = Path(out_dir)
    figs = []
    lab = {"0": "d1 = d2 = 0", "2": "d1 = d2 = 2", "exp": "yd = 1 - exp(-4t), no disturbance"}
    n = 1
    for c in CASES:
        figs.append(
            part1.plot_signal(
                results[c],
                "z",
                0,
                out_dir / f"fig_6_{n}.png",
                title=f"Fig. 6.{n}: tracking error z1 = y1 - yt1, {lab[c]}",
                ylabel="z1",
                note=note,
            )
        )
        figs.append(
            part1.plot_signal(
                results[c],
                "z",
                2,
                out_dir / f"fig_6_{n + 1}.png",
                title=f"Fig. 6.{n + 1}: tracking error z2,2 = y2 - yt2, {lab[c]}",
                ylabel="z2,2",
                note=note,
            )
        )
        figs.append(
            part1.plot_estimates(
                results[c],
                THETA_TRUE,
                out_dir / f"fig_6_{n + 2}.png",
                title=f"Fig. 6.{n + 2}: estimated parameters, {lab[c]}",
                note=note,
            )
        )
        n += 3
        if c != "exp":
            for j in (0, 1):
                figs.append(
                    part1.plot_signal(
                        results[c],
                        "u",
                        j,
                        out_dir / f"fig_6_{n}.png",
                        title=f"Fig. 6.{n}: control input u{j + 1}, {lab[c]}",
                        ylabel=f"u{j + 1}",
                        note=note,
                    )
                )
                n += 1
    return figs


def reproduce(
    out_dir: Path | None = None,
    *,
    quick: bool = False,
    progress: bool = True,
    sensitivity: bool | None = None,
) -> Report:
    """Run §6.3 (3 cases × ARC/DRC/AC), check the claims, write Figs 6.1-6.13 into ``out_dir``.

    Args:
        out_dir: folder for the PNG figures (``None``: no figures).
        quick: 1 s horizon instead of 8 s; the claims about the final accuracy, the convergence of
            the estimates and divergence are then reported ``n/a`` (``"pass": None``, ``"status": "n/a"``).
        progress: print progress lines.
        sensitivity: repeat with the alternative readings of U6 on a 4 s horizon (1 s when quick),
            in a second process when possible, and compare the verdicts with the first 4 s of the main runs
            (default: on for full runs, off with ``quick``).
    """
    if sensitivity is None:
        sensitivity = not quick
    tf = T_QUICK if quick else T_FINAL
    ts = T_QUICK if quick else T_SENSITIVITY
    pool = job = None
    if sensitivity:
        # the alternative readings run in a second process (2 cores) while the main runs here
        try:
            import multiprocessing as mp

            pool = mp.get_context("fork").Pool(1)
            job = pool.apply_async(_run_data, (ts, READINGS["alternative"]))
        except (ValueError, OSError):
            pool = job = None
    data, results = run_all(tf, None, progress)
    qh = tf if quick else None
    claims = check_claims(data, qh)
    text = [
        f"fig-6 (Sec. 6.3), horizon {tf} s; errors e = [z1, z2,2]",
        _table(data),
        "",
        "Claims of the dissertation:",
    ]
    text += [f"  [{verdict(ok)}] {c}: {d}" for c, ok, d in claims]
    out = {c: data[c] for c in CASES}
    out["readings"] = {
        **READINGS["default"],
        "x0": [0.0, 0.0, 0.0],
        "kz": [0.1, 0.1],
        "eps_e": [2.5, 2.5],
        "disturbance": "Delta1 = d1 sin(r1 x2,1), Delta2 = d2 cos(r2 x1 x2,1)",
        "t_final": tf,
        "dt": 1e-3,
        "substeps": 2,
    }
    out["claims"] = claim_records(claims)
    if sensitivity:
        if job is not None:
            data2 = job.get()
            assert pool is not None  # the pool runs the job
            pool.close()
            pool.join()
        else:
            data2 = run_all(ts, READINGS["alternative"], False)[0]
        data1 = {"_theta_hat0": data["_theta_hat0"]}
        data1.update({c: {m: metrics(results[c][m].until(ts)) for m in CONTROLLERS} for c in CASES})
        c1, c2 = check_claims(data1, qh), check_claims(data2, qh)
        same = [a[1] == b[1] for a, b in zip(c1, c2, strict=True)]
        text += [
            "",
            f"Sensitivity to the readings of U6 ({ts} s horizon): {READINGS['alternative']} "
            f"instead of {READINGS['default']}:",
        ]
        text += [
            f"  [{verdict(ok1)} -> {verdict(ok2)}] {c}: {d}"
            for (c, ok1, _), (_, ok2, d) in zip(c1, c2, strict=True)
        ]
        text.append(f"  same verdicts for {sum(same)}/{len(same)} claims")
        out["sensitivity"] = {
            "reading": READINGS["alternative"],
            "t_final": ts,
            "cases": {c: data2[c] for c in CASES},
            "claims_default": [{k: v for k, v in r.items() if k != "detail"} for r in claim_records(c1)],
            "claims": claim_records(c2),
            "same_verdicts": int(sum(same)),
            "n_claims": len(same),
        }
    figures = write_figures(results, out_dir) if out_dir is not None else []
    flat = {f"{c}/{m}": results[c][m] for c in CASES for m in CONTROLLERS}
    return Report(name=NAME, text="\n".join(text), data=out, figures=figures, results=flat)
