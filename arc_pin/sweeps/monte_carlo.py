r"""Monte-Carlo Table 7.1: the ten controllers on N perturbed SCARA plants, and how often §7.4.3 holds.

Plant s (s = 0..N−1) is the Table-7.1 plant (:mod:`arc_pin.experiments.table_7_1`) with, drawn from
``numpy.random.default_rng([seed, s])`` by :class:`~arc_pin.sweeps.spec.SweepSpec`:

* joint friction (viscous and Coulomb) × :math:`U(0.5, 1.5)`, independently per joint;
* velocity-filter cut-off :math:`f_c \sim U(50, 250)` Hz;
* payload :math:`m_p \sim U(0.5, 1.5)` kg (the controllers still start at 9 kg in (−1e-5, 10] kg);
* encoder noise: Gaussian, std one count (:math:`2\pi/153600` rad) before quantization, seeded by s.

All ten controllers run on the same plant s. For every claim of §7.4.3 (the checks of
:func:`arc_pin.experiments.table_7_1.conclusions`, the payload check against plant s's payload) the
report gives the fraction of plants where it holds, :math:`\hat p = k/n`, with the 95 % Wilson score
interval (``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``); and for every
controller and index the median and the 5–95 % band beside the dissertation's number. A plant
where one of the ten runs diverged or was refused is left out of the fractions and counted in
``plants_failed``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from arc_pin.sweeps.spec import SweepSpec

__all__ = ["spec", "summarize", "reproduce", "ENCODER_NOISE_RAD"]

#: std of the encoder noise [rad]: one count of the 153,600-count encoders (§7.3)
ENCODER_NOISE_RAD = 2.0 * math.pi / 153_600


def spec(n: int, *, t_final: float = 10.0, seed: int = 0) -> SweepSpec:
    """The sweep of N perturbed plants × the ten controllers (see the module docstring)."""
    from arc_pin.control.presets import PRESET_NAMES

    return SweepSpec(
        base={"t_final": t_final, "position_noise_std": ENCODER_NOISE_RAD},
        grid={"controller": list(PRESET_NAMES)},
        random={
            "friction_scale": {"uniform": [0.5, 1.5], "per_joint": 2},
            "cutoff_hz": {"uniform": [50.0, 250.0]},
            "payload_kg": {"uniform": [0.5, 1.5]},
        },
        samples=n,
        seed=seed,
    )


def _plants(summaries: list[dict]) -> dict[int, list[dict]]:
    """Summaries grouped by plant (the run seed is the sample number)."""
    out: dict[int, list[dict]] = {}
    for s in summaries:
        out.setdefault(int(s["spec"]["seed"]), []).append(s)
    return out


def _wilson(k: int, n: int) -> tuple[float, float]:
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return float(ci.low), float(ci.high)


def summarize(summaries: list[dict]) -> dict:
    """Claims' fractions with Wilson intervals and the indexes' median / 5–95 % band, from run summaries."""
    from arc_pin.experiments import table_7_1 as T

    results: list[list[dict]] = []
    failed = 0
    for runs in _plants(summaries).values():
        by = {r["spec"]["controller"]: r for r in runs}
        if any(r["status"] != "ok" for r in runs) or len(by) < len(T.PAPER):
            failed += 1
            continue
        rows = {n: {k: by[n][k] for k in T.KEYS} for n in T.PAPER}
        pf = {n: by[n]["payload_final"] for n in T.ADAPTIVE}
        gf = {n: np.asarray(by[n]["K_final"], dtype=float) for n in T.FIXED_GAINS}
        results.append(T.conclusions(rows, pf, gf, true_payload=by["DCARC"]["spec"]["payload_kg"]))
    claims = []
    n = len(results)
    for j in range(len(results[0]) if results else 0):
        k = sum(bool(r[j]["pass"]) for r in results)
        lo, hi = _wilson(k, n)
        claims.append(
            {
                "claim": results[0][j]["claim"],
                "holds": k,
                "plants": n,
                "fraction": k / n,
                "ci_low": lo,
                "ci_high": hi,
            }
        )
    indexes: dict = {}
    for name, paper in T.PAPER.items():
        ok = [s for s in summaries if s["spec"]["controller"] == name and s["status"] == "ok"]
        entry = {}
        for key, ref in zip(T.KEYS, paper, strict=True):
            v = np.array([s[key] for s in ok], dtype=float)
            q = np.percentile(v, [50, 5, 95]) if v.size else [math.nan] * 3
            entry[key] = {
                "median": float(q[0]),
                "p05": float(q[1]),
                "p95": float(q[2]),
                "paper": ref,
                "runs": int(v.size),
            }
        indexes[name] = entry
    return {"claims": claims, "indexes": indexes, "plants_ok": n, "plants_failed": failed}


def _text(data: dict, n: int, t_final: float, result) -> str:
    from arc_pin.experiments import table_7_1 as T

    lines = [
        f"Monte-Carlo Table 7.1: {n} perturbed plants x 10 controllers, Tf = {t_final:g} s "
        f"({data['plants_ok']} plants with all ten runs ok, {data['plants_failed']} left out)",
        "index: median [5-95 %] (paper)",
    ]
    for name, entry in data["indexes"].items():
        cells = []
        for k in T.KEYS:
            e = entry[k]
            cells.append(f"{k} {e['median']:.4g} [{e['p05']:.4g}, {e['p95']:.4g}] ({e['paper']})")
        lines.append(f"  {name:9s} " + "; ".join(cells))
    lines.append("Claims of section 7.4.3: fraction of plants where it holds [95 % Wilson interval]")
    for c in data["claims"]:
        lines.append(
            f"  {c['fraction']:6.1%} [{c['ci_low']:.2f}, {c['ci_high']:.2f}] "
            f"({c['holds']}/{c['plants']}) {c['claim']}"
        )
    lines.append(
        f"({result.computed} runs computed, {result.skipped} from the store, {result.wall_s:.1f} s wall, "
        f"{result.runs_per_min:.1f} runs/min on {result.backend})"
    )
    return "\n".join(lines)


def reproduce(
    n: int,
    store: str | Path,
    *,
    quick: bool = False,
    seed: int = 0,
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
):
    """Run (or resume, from ``store``) the Monte-Carlo Table 7.1 of ``n`` plants; returns a Report.

    ``quick`` uses table-7.1's quick horizon (1.5 s; indexes not comparable with the paper).
    ``data`` has ``claims`` (``claim``, ``fraction``, ``ci_low``, ``ci_high``, ``holds``, ``plants``),
    ``indexes[controller][index]`` (``median``, ``p05``, ``p95``, ``paper``) and ``_meta``.
    """
    from arc_pin.errors import SweepSpecError
    from arc_pin.experiments import table_7_1 as T
    from arc_pin.experiments.report import Report
    from arc_pin.sweeps import sweep

    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SweepSpecError(f"--monte-carlo takes a number of plants >= 1, got {n!r}")
    t_final = T.T_QUICK if quick else T.T_FINAL
    res = sweep(
        spec(n, t_final=t_final, seed=seed),
        store,
        workers=workers,
        dask_local=dask_local,
        scheduler=scheduler,
        progress=progress,
    )
    data = summarize(res.summaries)
    data["_meta"] = {
        "plants": n,
        "t_final": t_final,
        "quick": quick,
        "seed": seed,
        "store": str(store),
        "computed": res.computed,
        "skipped": res.skipped,
        "wall_s": res.wall_s,
        "runs_per_min": res.runs_per_min,
        "backend": res.backend,
    }
    return Report(
        name=f"{T.NAME}-monte-carlo",
        text=_text(data, n, t_final, res),
        data=data,
        figures=list(res.plots),
        results={},
    )
