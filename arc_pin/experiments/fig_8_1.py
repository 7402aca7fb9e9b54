r"""Reproduction of §8.1.3 (Figs 8.2–8.9): ARC vs DRC, a 2-DOF SCARA sliding on a rigid semicircle.

Set-up of the text [L9990-10110]: the chapter-7 SCARA (M of (7.80), G = 0), tip
position :math:`x = (l_1 c_1 + l_2 c_{12} - d,\ l_1 s_1 + l_2 s_{12})` (8.54) with :math:`d = 0.5` m,
i.e. the circle :math:`\Phi = \lVert x\rVert - R` (8.55), :math:`R = 0.2` m, centred at (0.5, 0) m
in the base frame; :math:`r_p = R\vartheta_s`, :math:`\vartheta_s = \tan^{-1}(x/y)` (8.56); dry
friction :math:`\mu = 0.2` (8.57); true :math:`\theta = [p_1, p_2, p_3] = [3.694, 0.353, 0.363]`;
:math:`n_p = 1, A_p = 0, B_p = 1, C_p = 400, D_p = 40`; :math:`A_f = 10, C_f = 0.001, D_f = 0.01,
K_f = 0.02`, :math:`G_f = 0`; smooth projection (3.54), :math:`\varepsilon_\theta = 0.01`;
:math:`h_s` (8.25) with :math:`\delta_p = 6, \delta_\lambda = 0`; robust term (7.22) with
:math:`\varepsilon_1 = 1, \varepsilon_2 = 0.5, \Delta = 20, K_s = \mathrm{diag}\{100, 100\}`;
:math:`K_\sigma = \mathrm{diag}\{1000, 1000\}`; :math:`\Gamma = \mathrm{diag}\{150, 150, 150, 5\}`,
:math:`l_\theta = 0`; :math:`r_{pd} = -(\pi R/6)(1 + \cos 0.5\pi t)`, :math:`f_{nd} = -15 + 5\cos\pi t`
[N]; sampling 0.005 s; 8 s; second case :math:`\tilde f_r = [5\sin 0.25t;\ 2.5\sin 0.4t]`.

Readings of what the text lost (docs/readings.md):

* **U12** (parameter order): bounds :math:`\theta_{c,max} = [6, 0.6, 0.6, 0.4]` and
  :math:`\hat\theta(0) = [1.8, 0.18, 0.18]` for :math:`[p_1, p_2, p_3]` (the printed lists read in the
  order of the true vector, whose :math:`p_1 = 3.694` would violate the printed :math:`p_1 \le 0.6`).
* **U13** (initial conditions): the arm starts at rest on the circle at :math:`r_{pd}(0)`
  (:math:`\vartheta_s = -60°`, elbow with :math:`q_2 > 0`), holding the pre-load torque
  :math:`J^T D\lambda_d(0)` before :math:`t = 0` (so :math:`\lambda(0) = \lambda_d(0) = -10` N);
  :math:`\hat\mu(0) = 0` (no friction knowledge); :math:`\tilde f_r` is a task-space force added to
  the left side of (8.8).
* **U18**: :math:`r_{pd} = -(\pi R/6)(1 + \cos 0.5\pi t)` (the + sign is out of reach).
* **U20** ((8.47), placement of :math:`\varepsilon_\varpi`): only the requirement
  :math:`\varpi \ge \varepsilon_\varpi > 0` of (8.40) matters; the report evaluates the Case-1 margin
  :math:`\lambda_{min}(I + G_f) - \lVert M_{12}M_{22}^{-1}M_{21}\rVert K_f` along the run.

Plant: RK4 at 0.5 ms, Baumgarte rate 100 rad/s, friction direction smoothed over
:math:`v_s = 10^{-3}` m/s (see :mod:`arc_pin.constrained.plant`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.constrained.controller import ConstrainedARC, MotionForceTrajectory
from arc_pin.constrained.model import ConstrainedModel, robot_with_parameters
from arc_pin.constrained.plant import ConstrainedPlant, static_preload
from arc_pin.constrained.surface import Circle
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.experiments.report import VERDICT_LABEL, Report, not_judged
from arc_pin.parameters import make_parameter_space
from arc_pin.progress import track
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate

NAME = "fig-8.1"
DESCRIPTION = (
    "Sec. 8.1.3: ARC vs DRC motion/force control of a SCARA sliding on a rigid semicircle, Figs 8.2-8.9"
)

R = 0.2
CENTER = (0.5, 0.0)
MU_TRUE = 0.2
THETA_TRUE = (3.694, 0.353, 0.363)
THETA_C0 = (1.8, 0.18, 0.18, 0.0)
THETA_C_MIN = (0.0, 0.0, 0.0, 0.0)
THETA_C_MAX = (6.0, 0.6, 0.6, 0.4)
GAMMA = (150.0, 150.0, 150.0, 5.0)
T_FINAL = 8.0
T_QUICK = 1.0
CONTROL_DT = 0.005
PHYSICS_DT = 5e-4
Q_GUESS = (-0.3, 1.8)


def disturbance_fr(t, q, dq):
    r""":math:`\tilde f_r = [5\sin(0.25t);\ 2.5\sin(0.4t)]` [N] (§8.1.3, second case)."""
    return np.array([5.0 * np.sin(0.25 * t), 2.5 * np.sin(0.4 * t)])


def trajectory() -> MotionForceTrajectory:
    r"""Desired motion and force of §8.1.3.

    :math:`r_{pd} = -(\pi R/6)(1 + \cos 0.5\pi t)` [m] (U18), :math:`\lambda_d = -15 + 5\cos\pi t` [N].
    """
    a = np.pi * R / 6.0
    w = 0.5 * np.pi

    def motion(t):
        return (
            np.array([-a * (1.0 + np.cos(w * t))]),
            np.array([a * w * np.sin(w * t)]),
            np.array([a * w * w * np.cos(w * t)]),
        )

    def force(t):
        return np.array([-15.0 + 5.0 * np.cos(np.pi * t)])

    return MotionForceTrajectory(motion, force)


def setup(*, disturbance: bool = False, adapt: bool = True, control_dt: float = CONTROL_DT):
    """The plant, the controller and the initial state of §8.1.3.

    Returns:
        (plant, controller, q0, u_init).
    """
    robot = load_robot("ucb_nsk_scara")
    space = make_parameter_space(robot, "scara_p", include_friction=False)
    surface = Circle(CENTER, R)
    true_robot = robot_with_parameters(robot, space, THETA_TRUE)
    plant = ConstrainedPlant(
        true_robot,
        surface,
        mu=MU_TRUE,
        baumgarte=100.0,
        friction_smoothing=1e-3,
        disturbance=disturbance_fr if disturbance else None,
    )
    model = ConstrainedModel(robot, surface, space, K_f=0.02, G_f=0.0)
    traj = trajectory()
    comp = DynamicCompensator(1, Dz=40.0, Az=[[0.0]], Bz=[[1.0]], Cz=[[400.0]])
    ctrl = ConstrainedARC(
        model,
        traj,
        compensator=comp,
        A_f=10.0,
        C_f=0.001,
        D_f=0.01,
        K_sigma=np.diag([1000.0, 1000.0]),
        theta_c0=THETA_C0,
        lower=THETA_C_MIN,
        upper=THETA_C_MAX,
        eps_theta=0.01,
        gamma=GAMMA,
        delta_p=6.0,
        delta_lam=0.0,
        robust=ModifiedBoundaryLayer(np.array([100.0, 100.0]), delta=20.0, eps1=1.0, eps2=0.5),
        adapt=adapt,
        projection="smooth",
        control_dt=control_dt,
    )
    q0 = plant.kin.configuration(traj.motion(0.0)[0], np.array(Q_GUESS))
    u_init = static_preload(plant, q0, float(traj.force(0.0)[0]))
    return plant, ctrl, q0, u_init


def run(
    name: str,
    *,
    disturbance: bool,
    t_final: float,
    control_dt: float = CONTROL_DT,
    physics_dt: float = PHYSICS_DT,
    progress: bool = False,
):
    """One closed-loop run of ``"ARC"`` or ``"DRC"``; returns the Result."""
    plant, ctrl, q0, u_init = setup(disturbance=disturbance, adapt=(name == "ARC"), control_dt=control_dt)
    res = simulate(
        plant,
        ctrl,
        t_final,
        x0=(q0, None, u_init),
        control_dt=control_dt,
        physics_dt=physics_dt,
        progress=None if progress else False,
    )
    res.meta.update({"controller": name, "disturbance": bool(disturbance)})
    return res


# --------------------------------------------------------------------------------------------
# metrics, checks, figures
# --------------------------------------------------------------------------------------------
REVERSALS = (2.0, 4.0, 6.0)


#: how a check's ``status`` is printed
def metrics(res) -> dict:
    """Max / RMS / final errors of one run: e_p [m], e_f [N]; "late" = second half of the horizon."""
    t = res.t
    ep = res.internal["e_p"][:, 0]
    ef = res.internal["e_f"][:, 0]
    late = t >= 0.5 * t[-1]
    fin = t >= t[-1] - min(1.0, 0.2 * t[-1])
    return {
        "max_e_p": float(np.abs(ep).max()),
        "rms_e_p": float(np.sqrt(np.mean(ep**2))),
        "late_rms_e_p": float(np.sqrt(np.mean(ep[late] ** 2))),
        "final_e_p": float(np.abs(ep[fin]).max()),
        "max_e_f": float(np.abs(ef).max()),
        "rms_e_f": float(np.sqrt(np.mean(ef**2))),
        "late_rms_e_f": float(np.sqrt(np.mean(ef[late] ** 2))),
        "final_e_f": float(np.abs(ef[fin]).max()),
        "max_lambda": float(res.internal["lam"][:, 0].max()),
        "max_abs_phi": float(np.abs(res.internal["phi"]).max()),
        "max_abs_u": np.abs(res.u).max(axis=0).tolist(),
        "u_min": float(res.u.min()),
        "u_max": float(res.u.max()),
        "theta_hat_pi_final": res.internal["theta_hat_pi"][-1].tolist(),
    }


def jump_evidence(res, window: float = 0.25) -> list[dict]:
    r"""Friction-induced jumps: at each reversal, the friction sign change and the :math:`|e_f|` peak.

    The peak within ``window`` [s] of the reversal is compared with the RMS of :math:`|e_f|` away from
    all reversals (and after the first 0.5 s transient).
    """
    t = res.t
    ef = np.abs(res.internal["e_f"][:, 0])
    fr = res.internal["friction"][:, 0]
    near = np.zeros(t.size, bool)
    for tr in REVERSALS:
        near |= np.abs(t - tr) <= window
    away = ~near & (t > 0.5)
    out = []
    for tr in REVERSALS:
        if tr + window > t[-1]:
            continue
        w = np.abs(t - tr) <= window
        before = fr[(t > tr - window) & (t < tr - 0.05)]
        after = fr[(t > tr + 0.05) & (t < tr + window)]
        flips = bool(before.size and after.size and np.sign(before.mean()) != np.sign(after.mean()))
        rest = float(np.sqrt(np.mean(ef[away] ** 2))) if away.any() else float("nan")
        out.append(
            {
                "t": tr,
                "friction_flips": flips,
                "peak_e_f": float(ef[w].max()),
                "rms_e_f_elsewhere": rest,
                "ratio": float(ef[w].max() / rest) if rest > 0 else float("inf"),
            }
        )
    return out


def _wbar(res, n: int = 40) -> dict:
    r"""U20 / (8.46): the Case-1 margin along the run (true model).

    :math:`1 - \lVert M_{12}M_{22}^{-1}M_{21}\rVert K_f` at ``n`` samples.
    """
    plant, ctrl, _, _ = setup()
    model = ConstrainedModel(plant.robot, plant.kin.surface, ctrl.model.space, K_f=ctrl.K_f)
    vals = []
    for k in np.linspace(0, res.t.size - 1, n).astype(int):
        Mr = model.task_dynamics(res.q[k], res.dq[k])[0]
        vals.append(1.0 - abs(Mr[0, 1] * Mr[1, 0] / Mr[1, 1]) * ctrl.K_f)
    return {"min": float(min(vals)), "max": float(max(vals))}


def _one(args):
    name, dist, t_final, control_dt = args
    return run(name, disturbance=dist, t_final=t_final, control_dt=control_dt)


def reproduce(out_dir: Path | None = None, *, quick: bool = False, progress: bool = True) -> Report:
    """Run ARC and DRC with and without the disturbance, write Figs 8.2-8.9 and check §14 item 5.

    Args:
        out_dir: directory for the PNG figures (None: no figures).
        quick: 0.5 s horizon instead of 8 s (tests, notebooks). The checks about the long-horizon
            behaviour (ARC vs DRC over the second half, the jumps at the reversals, robustness to the
            slow disturbance) are then reported ``n/a`` (``"pass": None``, ``"status": "n/a"``).
        progress: a progress bar over the runs (:mod:`arc_pin.progress`: only on a terminal).

    Returns:
        the :class:`Report` (``data["runs"][case][controller]`` metrics, ``data["checks"]``: a list of
        ``{"check", "pass" (bool or None), "status" ("pass", "fail" or "n/a"), "detail"}``).
    """
    t_final = 0.5 if quick else T_FINAL
    jobs = [(c, d, t_final, CONTROL_DT) for d in (False, True) for c in ("ARC", "DRC")]
    bar: dict[str, Any] = {
        "desc": f"fig-8.1 {t_final:g} s",
        "progress": None if progress else False,
        "total": len(jobs),
    }
    if quick:
        outs = list(track(map(_one, jobs), unit="run", **bar))
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=2) as ex:
            outs = list(track(ex.map(_one, jobs), unit="run", **bar))
    results = {}
    for (c, d, _, _), r in zip(jobs, outs, strict=True):
        results[f"{'disturbed' if d else 'nominal'}/{c}"] = r
    runs = {
        case: {c: metrics(results[f"{case}/{c}"]) for c in ("ARC", "DRC")}
        for case in ("nominal", "disturbed")
    }
    jumps = jump_evidence(results["nominal/ARC"])
    wbar = _wbar(results["nominal/ARC"])

    checks = []
    na = not_judged(t_final, T_FINAL)

    def check(name, ok, detail, *, full_horizon=False):
        """Record a check; one about the long-horizon behaviour is not judged on a quick run."""
        judged = not (quick and full_horizon)
        checks.append(
            {
                "check": name,
                "pass": bool(ok) if judged else None,
                "status": ("pass" if ok else "fail") if judged else "n/a",
                "detail": detail if judged else f"{na}; measured: {detail}",
            }
        )

    all_m = [runs[case][c] for case in runs for c in runs[case]]
    check(
        "e_p within about 1e-4 m (Figs 8.2, 8.6: axes +-8e-5, +-1e-4 m)",
        max(m["max_e_p"] for m in all_m) <= 1.5e-4,
        "max |e_p| = "
        + ", ".join(f"{case}/{c} {runs[case][c]['max_e_p']:.3g}" for case in runs for c in runs[case]),
    )
    check(
        "e_f within a few N (Figs 8.3, 8.7: axes -2..4, -2..3 N)",
        max(m["max_e_f"] for m in all_m) <= 5.0,
        "max |e_f| = "
        + ", ".join(f"{case}/{c} {runs[case][c]['max_e_f']:.3g}" for case in runs for c in runs[case]),
    )
    for case in runs:
        a, b = runs[case]["ARC"], runs[case]["DRC"]
        check(
            f"ARC better than DRC in motion ({case}, RMS e_p over the second half)",
            a["late_rms_e_p"] < b["late_rms_e_p"],
            f"ARC {a['late_rms_e_p']:.3g} m vs DRC {b['late_rms_e_p']:.3g} m",
            full_horizon=True,
        )
        check(
            f"ARC better than DRC in force ({case}, RMS e_f over the second half)",
            a["late_rms_e_f"] < b["late_rms_e_f"],
            f"ARC {a['late_rms_e_f']:.3g} N vs DRC {b['late_rms_e_f']:.3g} N",
            full_horizon=True,
        )
    if jumps or quick:
        check(
            "friction-induced jumps at the motion reversals t = 2, 4, 6 s",
            bool(jumps) and all(j["friction_flips"] and j["ratio"] > 2.0 for j in jumps),
            "; ".join(
                f"t={j['t']:g}: friction flips {j['friction_flips']}, peak |e_f| {j['peak_e_f']:.3g} N = "
                f"{j['ratio']:.1f} x RMS elsewhere"
                for j in jumps
            )
            or "no reversal within the horizon",
            full_horizon=True,
        )
    an, ad = runs["nominal"]["ARC"], runs["disturbed"]["ARC"]
    check(
        "robust to f_r = [5 sin 0.25t; 2.5 sin 0.4t]: ARC errors within 1.5x nominal, contact kept",
        ad["max_e_p"] <= 1.5 * an["max_e_p"]
        and ad["max_e_f"] <= 1.5 * an["max_e_f"] + 0.5
        and ad["max_lambda"] < 0,
        f"max |e_p| {ad['max_e_p']:.3g} vs {an['max_e_p']:.3g} m, max |e_f| {ad['max_e_f']:.3g} vs "
        f"{an['max_e_f']:.3g} N, max lambda {ad['max_lambda']:.3g} N",
        full_horizon=True,  # f_r is still < 1 N at 0.5 s; its 5 N peak comes at t = 2 pi s
    )
    check(
        "contact kept (lambda < 0) and |Phi| tiny in every run",
        all(m["max_lambda"] < 0 and m["max_abs_phi"] < 1e-6 for m in all_m),
        f"max lambda {max(m['max_lambda'] for m in all_m):.3g} N, max |Phi| "
        f"{max(m['max_abs_phi'] for m in all_m):.2g} m",
    )
    check(
        "torques of the order of Fig. 8.9 (-10..5 N·m), ARC disturbed",
        -15 <= ad["u_min"] and ad["u_max"] <= 10,
        f"u in [{ad['u_min']:.3g}, {ad['u_max']:.3g}] N·m",
    )
    check(
        "U20/(8.46): margin 1 - |M12 M22^-1 M21| K_f > 0 along the run (Case 1 part of (8.40))",
        wbar["min"] > 0,
        f"margin in [{wbar['min']:.4f}, {wbar['max']:.4f}]",
    )

    figures = []
    if out_dir is not None:
        from arc_pin.plots import chapter8 as P
        from arc_pin.plots.common import savefig

        out = Path(out_dir)
        th_true = list(THETA_TRUE) + [MU_TRUE]
        for case, tag in (("nominal", ("8_2", "8_3", "8_5")), ("disturbed", ("8_6", "8_7", "8_8"))):
            pair = {c: results[f"{case}/{c}"] for c in ("ARC", "DRC")}
            for fn, fig_no in ((P.plot_position_errors, tag[0]), (P.plot_force_errors, tag[1])):
                fig, _ = fn(pair, title=f"Fig. {fig_no.replace('_', '.')} ({case})")
                figures.append(savefig(fig, out / f"fig_{fig_no}.png"))
            fig, _ = P.plot_constrained_estimates(
                results[f"{case}/ARC"],
                true_values=th_true,
                title=f"Fig. {tag[2].replace('_', '.')}: ARC estimates ({case})",
            )
            figures.append(savefig(fig, out / f"fig_{tag[2]}.png"))
        fig, _ = P.plot_contact_forces(
            results["nominal/ARC"], title="Fig. 8.4: ARC interaction force (nominal)"
        )
        figures.append(savefig(fig, out / "fig_8_4.png"))
        fig, _ = P.plot_joint_torques(
            results["disturbed/ARC"], title="Fig. 8.9: ARC joint torques (disturbed)"
        )
        figures.append(savefig(fig, out / "fig_8_9.png"))

    lines = [
        f"{NAME}: {DESCRIPTION}",
        f"horizon {t_final:g} s, control dt {CONTROL_DT} s, RK4 {PHYSICS_DT} s",
        "",
        f"{'case':10s} {'ctrl':4s} {'max|e_p| m':>11s} {'late rms e_p':>12s} {'final e_p':>10s} "
        f"{'max|e_f| N':>10s} {'late rms e_f':>12s} {'final e_f':>9s}",
    ]
    for case in runs:
        for c in ("ARC", "DRC"):
            m = runs[case][c]
            lines.append(
                f"{case:10s} {c:4s} {m['max_e_p']:11.3g} {m['late_rms_e_p']:12.3g} {m['final_e_p']:10.3g} "
                f"{m['max_e_f']:10.3g} {m['late_rms_e_f']:12.3g} {m['final_e_f']:9.3g}"
            )
    lines.append("")
    lines.append(
        "ARC final estimates [p1, p2, p3, mu] (true [3.694, 0.353, 0.363, 0.2]): nominal "
        + str(np.round(runs["nominal"]["ARC"]["theta_hat_pi_final"], 3).tolist())
        + ", disturbed "
        + str(np.round(runs["disturbed"]["ARC"]["theta_hat_pi_final"], 3).tolist())
    )
    lines.append("")
    lines.append("checks (the claims of §8.1.3 and the axes of Figs 8.2-8.9):")
    for ch in checks:
        lines.append(f"  [{VERDICT_LABEL[ch['status']]}] {ch['check']}: {ch['detail']}")
    lines.append("")
    lines.append(
        "readings: U12 bounds/initial estimate in the order [p1, p2, p3] = [6, 0.6, 0.6] / [1.8, 0.18, 0.18];"
        " U13 start at rest on the circle at r_pd(0) (theta_s = -60 deg, q2 > 0) with lambda(0) = lambda_d(0)"
        " = -10 N from a held preload, mu_hat(0) = 0, f_r added in task space; U18 r_pd = -(pi R/6)(1 + cos"
        " 0.5 pi t); U20 only the requirement varpi >= eps_varpi > 0 of (8.40) is used (Case-1 margin above)."
    )
    data = {
        "name": NAME,
        "quick": quick,
        "t_final": t_final,
        "control_dt": CONTROL_DT,
        "physics_dt": PHYSICS_DT,
        "runs": runs,
        "jumps": jumps,
        "wbar_case1": wbar,
        "checks": checks,
        "readings": {
            "U12": "bounds [6,0.6,0.6,0.4], initial [1.8,0.18,0.18,0] for [p1,p2,p3,mu]",
            "U13": "rest on circle at r_pd(0), lambda(0) = lambda_d(0), mu_hat(0) = 0, f_r in task space",
            "U18": "r_pd = -(pi R/6)(1 + cos(0.5 pi t))",
            "U20": "requirement varpi >= eps_varpi > 0 only",
        },
    }
    return Report(name=NAME, text="\n".join(lines), data=data, figures=figures, results=results)
