r"""The robot zoo: every name example-robot-data's loaders know, loaded and run, or refused with a reason.

``arc-pin zoo`` (or ``python benchmarks/zoo.py``) calls :func:`reproduce`. For each name of
``example_robot_data.ROBOTS`` (listed programmatically, :func:`robot_names`):

1. :func:`~arc_pin.robots.load_robot` loads it (lenient inertia repair, mimic joints locked, a
   gripper's fingers locked). A named error (:class:`~arc_pin.errors.ArcPinError`) is a
   *refusal*: the table gives the class and the first line of its message (a floating base, no
   moving joint, ...);
2. :func:`~arc_pin.experiments.run_arm.arm_setup` finds its payload bound and exciting trajectory
   (an :class:`~arc_pin.errors.InfeasibleError` here is a refusal too: "cannot carry 0.2 kg");
3. DCARC, ASMC and DCRC(I) run for ``t_final`` (10 s) with an unknown payload within the bound
   and default gains (:func:`~arc_pin.experiments.run_arm.run`). The **acceptance** of issue 8:
   eF ≤ 0.01 rad for all three and DCARC's payload estimate at Tf within 10 % of the truth.

:data:`VERIFIED` lists the arms on which DCARC and ASMC met it when the table in docs/robots.md was
measured, :data:`ACCEPTED` those that met all of it; ``tests/zoo`` checks them again (shorter) and
``arc-pin list`` offers only the verified ones.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from arc_pin.experiments.report import Report
from arc_pin.experiments.run_arm import EFFORT_MIN, SPEED_MIN  # the real-test bounds of a trajectory

NAME = "zoo"
DESCRIPTION = "every example-robot-data robot: loaded and run with DCARC, ASMC, DCRC(I), or refused"

#: the controllers of the acceptance
CONTROLLERS = ("DCARC", "ASMC", "DCRC(I)")
#: acceptance: eF [rad] and the relative payload-estimate error of DCARC at Tf
EF_MAX, ESTIMATE_TOL = 0.01, 0.10

#: example-robot-data arms on which DCARC and ASMC track with a correct estimate in the measured
#: table (docs/robots.md)
VERIFIED = (
    "panda",
    "ur3",
    "ur5",
    "ur10",
    "kinova",
    "bravo7_no_ee",
    "xarm7",
    "z1",
    "talos_arm",
    "double_pendulum",
    "asr_twodof",
)
#: arms whose URDF effort limits no trajectory within their velocity limits can load to
#: :data:`EFFORT_MIN` at the payload bound (``tests/zoo`` checks that even at the full velocity
#: limits the most loaded joint stays below it): UR3 330/330/150 N·m (the UR10's values),
#: kinova 40-80 N·m for a 0.5 kg box, asr_twodof 30 N·m on 1.1 kg of links
LIGHT_LOAD = ("ur3", "kinova", "asr_twodof")
#: the arms of :data:`VERIFIED` that met the whole acceptance (DCRC(I) too) in the measured table: all
#: of them since DCRC(I)'s hold design checks its sampled loop at up to ω_s/20 (docs/robots.md)
ACCEPTED = VERIFIED


def robot_names() -> list[str]:
    """Every robot name example-robot-data's loaders know (``example_robot_data.ROBOTS``), sorted."""
    import example_robot_data as erd

    return sorted(erd.ROBOTS)


def survey(name: str, *, t_final: float = 10.0, controllers=CONTROLLERS) -> dict:
    """Load ``name`` and run ``controllers``; or the named error that refused it.

    Returns:
        ``{"name", "status": "ran" | "refused", "error", "reason", "nv", "payload_bound",
        "payload_true", "trajectory": {"speed_fraction", "effort_use"}, "runs": {controller: {"eF",
        "payload_final", "verdict_ok", "reasons"}}, "accepted", "real_test"}``. ``speed_fraction`` is
        the least peak speed over the velocity limit, ``effort_use`` the largest worst-case torque
        over the effort limit (None without effort limits), of the feasibility report over 10 s.
    """
    from arc_pin.errors import ArcPinError
    from arc_pin.experiments.run_arm import arm_setup, physics_substeps, run
    from arc_pin.parameters import make_parameter_space
    from arc_pin.robots import load_robot
    from arc_pin.robots.feasibility import feasibility_report

    row: dict = {"name": name, "status": "refused"}
    try:
        robot = load_robot(name, strict=False)
        row["nv"] = robot.nv
        traj, bound = arm_setup(robot)
        physics_substeps(robot, traj(0.0)[0], 1e-3)  # a plant too stiff to integrate is a refusal
    except ArcPinError as exc:
        row.update(error=type(exc).__name__, reason=str(exc).strip().splitlines()[0][:300])
        return row
    space = make_parameter_space(robot, "payload", lower=0.0, upper=bound, nominal=0.0)
    feas = feasibility_report(robot, traj, space, t_final=10.0, dt=0.005)
    use = np.asarray(feas.effort_use, dtype=float)
    row.update(status="ran", payload_bound=bound, runs={})
    row["trajectory"] = {
        "speed_fraction": float(np.min(feas.speed_peak / np.nan_to_num(feas.velocity_limit, nan=1.0))),
        "effort_use": float(np.nanmax(use)) if np.any(np.isfinite(use)) else None,
    }
    for c in controllers:
        try:
            rep = run(robot, c, "payload", t_final=t_final, progress=False)
        except ArcPinError as exc:
            row["runs"][c] = {"error": type(exc).__name__, "reason": str(exc).splitlines()[0][:200]}
            continue
        d = rep.data
        row["payload_true"] = d["payload_true"]
        row["runs"][c] = {
            "eF": d.get("eF"),
            "payload_final": d.get("payload_final"),
            "verdict_ok": d["verdict"]["ok"],
            "reasons": d["verdict"]["reasons"],
        }
    row["accepted"] = accepted(row)
    row["real_test"] = real_test(row)
    return row


def real_test(row: dict) -> bool | None:
    """Whether the row's trajectory is a real test (:data:`SPEED_MIN`, :data:`EFFORT_MIN`).

    None when the URDF gives no effort limit (the speed clause alone is then checked by the caller).
    """
    tr = row.get("trajectory") or {}
    if tr.get("speed_fraction") is None:
        return False
    if tr["speed_fraction"] < SPEED_MIN * (1 - 1e-9):
        return False
    return None if tr.get("effort_use") is None else bool(tr["effort_use"] >= EFFORT_MIN)


def accepted(row: dict) -> bool:
    """The acceptance of issue 8 on one surveyed row (see the module docstring)."""
    runs = row.get("runs") or {}
    if any(runs.get(c, {}).get("eF") is None for c in CONTROLLERS):
        return False
    if any(runs[c]["eF"] > EF_MAX for c in CONTROLLERS):
        return False
    est, true = runs["DCARC"].get("payload_final"), row.get("payload_true")
    return bool(est is not None and true and abs(est - true) <= ESTIMATE_TOL * true)


def table(rows: list[dict]) -> str:
    """The Markdown table of :func:`survey` rows (arm, DoF, eF per controller, estimate, outcome)."""
    lines = [
        "| robot | DoF | payload bound / true [kg] | speed / limit, effort use | eF DCARC | eF ASMC "
        "| eF DCRC(I) | DCARC estimate [kg] | outcome |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r["status"] == "refused":
            lines.append(
                f"| {r['name']} | {r.get('nv', '–')} | – | – | – | – | – | – | refused: `{r['error']}`: "
                f"{r['reason'].replace('|', '/')} |"
            )
            continue
        runs = r["runs"]

        def ef(c, runs=runs):
            run_c = runs.get(c, {})
            if run_c.get("eF") is not None:
                return f"{run_c['eF']:.4f}"
            if any(r.startswith("diverged") for r in run_c.get("reasons", [])):
                return "diverged"
            return run_c.get("error", "–")

        est = runs.get("DCARC", {}).get("payload_final")
        tr = r.get("trajectory", {})
        use = tr.get("effort_use")
        outcome = "**accepted**" if r["accepted"] else "fails the acceptance"
        if r["accepted"] and r.get("real_test") is None:
            outcome += " (no effort limits in the URDF)"
        elif r["accepted"] and not r.get("real_test"):
            outcome = f"tracks; trajectory below the real-test bounds ({SPEED_MIN:.2f}, {EFFORT_MIN:g})"
        lines.append(
            f"| {r['name']} | {r['nv']} | {r['payload_bound']:g} / {r.get('payload_true', 0):g} | "
            f"{tr.get('speed_fraction', float('nan')):.2f}, {'–' if use is None else f'{use:.2f}'} | "
            f"{ef('DCARC')} | {ef('ASMC')} | {ef('DCRC(I)')} | "
            f"{'–' if est is None else f'{est:.3f}'} | {outcome} |"
        )
    return "\n".join(lines)


def reproduce(
    out: Path | None = None,
    *,
    t_final: float = 10.0,
    names: list[str] | None = None,
    progress: bool = True,
    quick: bool = False,
) -> Report:
    """Survey every name (or ``names``) and return the table as a report (``out``: writes zoo.md)."""
    todo = list(names or robot_names())
    rows = []
    wall = time.perf_counter()
    for n in todo:
        t0 = time.perf_counter()
        rows.append(survey(n, t_final=2.0 if quick else t_final))
        if progress:
            r = rows[-1]
            what = "accepted" if r.get("accepted") else r.get("error", "fails")
            print(f"zoo: {n}: {r['status']} ({what}) in {time.perf_counter() - t0:.1f} s", flush=True)
    text = table(rows)
    figures: list[Path] = []
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "zoo.md").write_text(text + "\n")
    data = {"t_final": t_final, "rows": rows, "wall_s": time.perf_counter() - wall}
    return Report(name=NAME, text=text, data=data, figures=figures, results={})
