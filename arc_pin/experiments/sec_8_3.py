r"""A demonstration of §8.3 (the text has no simulation): force tracking on a wall of unknown stiffness.

Set-up (designed here on the model of §8.3): the UCB/NSK SCARA (planar, :math:`G = 0`, :math:`M(q)` exactly
(7.80), frame ``tip``) pushes on a compliant vertical wall :math:`x = 0.45` m (``Plane`` with outer
normal :math:`(-1, 0)`, so :math:`r_f = 0.45 - x`, :math:`r_p = y`), equilibrium :math:`r_{fe} = 0`
(unknown to the controller), true stiffness :math:`K_e = 2\cdot10^4` N/m, bounds
:math:`[2.5\cdot10^3, 10^5]` N/m, initial estimate :math:`\hat K_e(0) = 5\cdot10^3` N/m (4× too soft).
Robot parameters :math:`\theta = [p_1, p_2, p_3]` (``scara_p``) true :math:`[3.694, 0.353, 0.363]`
(§8.1.3), :math:`\hat\theta(0) = [1.8, 0.18, 0.18]`, bounds :math:`[1, 0.1, 0.1]`–:math:`[6, 0.6, 0.6]`;
contact friction :math:`\mu = 0.1` (estimated, :math:`\hat\mu(0) = 0`, :math:`\mu \le 0.4`).
Desired motion :math:`r_{pd} = -0.1\cos(\pi t/2)` m, desired force :math:`f_{nd} = -15 + 5\cos(\pi t/2)`
N (−10 → −20 N). Initial state at rest, :math:`e_p(0) = 1` cm, :math:`f_n(0) = -5` N. Sampling 1 ms,
RK4 at 0.25 ms. Measured: :math:`q, \dot q, f_n` (no :math:`\dot f_n`).

Cases: ``ARC`` (all adaptation on), ``DRC`` (same law, adaptation off, :math:`\hat K_e` stays 4× off)
and ``exact`` (the true :math:`K_e` known, θ and μ adapted). Theorem 18 is checked as: (a) the
errors enter a small ball exponentially and the torque stays bounded; (b) with constant
:math:`r_{fe}` and no disturbance the ARC errors decay (final-window maxima smaller than the early ones).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.constrained.compliant import CompliantPlant
from arc_pin.constrained.compliant_trajectory import CompliantTrajectory
from arc_pin.constrained.model import ConstrainedModel, robot_with_parameters
from arc_pin.constrained.stiffness import StiffnessARC
from arc_pin.constrained.surface import Plane
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.experiments.report import Report, judge_checks
from arc_pin.parameters import make_parameter_space
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate

NAME = "sec-8.3"
DESCRIPTION = (
    "Sec. 8.3 (demonstration): ARC vs DRC force/motion tracking of a SCARA on a wall of unknown stiffness"
)

WALL_X = 0.45
K_E_TRUE = 2.0e4
K_E_BOUNDS = (2.5e3, 1.0e5)
K_E0 = 5.0e3
MU_TRUE = 0.1
THETA_TRUE = (3.694, 0.353, 0.363)
THETA0 = (1.8, 0.18, 0.18)
THETA_MIN = (1.0, 0.1, 0.1)
THETA_MAX = (6.0, 0.6, 0.6)
GAMMA_F = 3e-5
GAMMA_THETA = 200.0
#: the "disturbed" ARC case: moving wall r_fe(t) = A sin(w t) and force-sensor noise
R_FE_AMPLITUDE = 5e-4
R_FE_OMEGA = 2.0
FORCE_NOISE_STD = 0.05
T_FINAL = 6.0
T_QUICK = 0.6
#: checks about the behaviour at the end of the 6 s run, not judged on a quick run
FULL_HORIZON_CHECKS = ("arc_final_force_error_below_drc", "a_disturbed_in_ball")
CONTROL_DT = 1e-3
PHYSICS_DT = 2.5e-4
Q_GUESS = (-0.6, 1.6)
E_P0 = 0.01
F_N0 = -5.0


def trajectory() -> CompliantTrajectory:
    r""":math:`r_{pd} = -0.1\cos(\pi t/2)` [m], :math:`f_{nd} = -15 + 5\cos(\pi t/2)` [N]."""
    w = 0.5 * np.pi

    def motion(t):
        return (
            np.array([-0.1 * np.cos(w * t)]),
            np.array([0.1 * w * np.sin(w * t)]),
            np.array([0.1 * w * w * np.cos(w * t)]),
        )

    def force(t):
        return -15.0 + 5.0 * np.cos(w * t), -5.0 * w * np.sin(w * t), -5.0 * w * w * np.cos(w * t)

    return CompliantTrajectory(motion, force)


def setup(
    case: str = "ARC",
    *,
    control_dt: float = CONTROL_DT,
    mu: float = MU_TRUE,
    force_noise_std=0.0,
    r_fe=0.0,
    controller_options: dict | None = None,
):
    """Plant, controller and initial joint positions for ``case`` in {"ARC", "DRC", "exact"}.

    Args:
        case: ``"ARC"`` (adaptive), ``"DRC"`` (adaptation off) or ``"exact"`` (true K_e known).
        control_dt: sampling period [s].
        mu: true contact friction coefficient.
        force_noise_std: force-sensor noise [N] (seeded).
        r_fe: equilibrium of the wall [m] (float or callable of t).
        controller_options: keyword overrides for :class:`StiffnessARC` (gains, rates).
    """
    robot = load_robot("ucb_nsk_scara")
    space = make_parameter_space(robot, "scara_p", include_friction=False)
    wall = Plane((WALL_X, 0.0), (-1.0, 0.0))
    true_robot = robot_with_parameters(robot, space, THETA_TRUE)
    plant = CompliantPlant(
        true_robot,
        wall,
        stiffness=K_E_TRUE,
        r_fe=r_fe,
        mu=mu,
        friction_smoothing=1e-3,
        force_noise_std=force_noise_std,
        seed=0,
    )
    model = ConstrainedModel(robot, wall, space, friction_smoothing=1e-3)
    comp = DynamicCompensator(1, Dz=40.0, Az=[[0.0]], Bz=[[1.0]], Cz=[[400.0]])
    options: dict[str, Any] = dict(
        stiffness_bounds=K_E_BOUNDS,
        stiffness0=K_E0,
        theta0=THETA0,
        theta_lower=THETA_MIN,
        theta_upper=THETA_MAX,
        mu0=0.0,
        mu_max=0.4,
        D1=20.0,
        D2=2.5e-4,
        eps_f=0.1,
        K_z=np.diag([1500.0, 1500.0]),
        gamma_f=GAMMA_F,
        gamma_theta=GAMMA_THETA,
        adapt=case != "DRC",
        known_stiffness=K_E_TRUE if case == "exact" else None,
        control_dt=control_dt,
    )
    options.update(controller_options or {})
    ctrl = StiffnessARC(model, trajectory(), compensator=comp, **options)
    r_p0 = ctrl.trajectory.motion(0.0)[0] + E_P0
    q0 = plant.static_configuration(r_p0, F_N0, np.array(Q_GUESS))
    return plant, ctrl, q0


def moving_wall(t: float) -> float:
    r""":math:`r_{fe}(t) = A\sin(\omega t)` [m]: ±0.5 mm, :math:`|\dot r_{fe}| \le 1` mm/s."""
    return R_FE_AMPLITUDE * np.sin(R_FE_OMEGA * t)


def run(case: str = "ARC", t_final: float = T_FINAL, *, progress: bool = False, **options):
    r"""Simulate one case; returns the :class:`~arc_pin.simulation.result.Result`.

    ``case="ARC-disturbed"`` is the ARC law against :func:`moving_wall` with force noise
    ``FORCE_NOISE_STD`` and :math:`\delta_f = A\omega` (Theorem 18 a: a ball, not zero).
    """
    if case == "ARC-disturbed":
        options = {"r_fe": moving_wall, "force_noise_std": FORCE_NOISE_STD, **options}
        copts = {"delta_f": R_FE_AMPLITUDE * R_FE_OMEGA, **options.pop("controller_options", {})}
        plant, ctrl, q0 = setup("ARC", controller_options=copts, **options)
    else:
        plant, ctrl, q0 = setup(case, **options)
    res = simulate(plant, ctrl, t_final, q0=q0, physics_dt=PHYSICS_DT, progress=None if progress else False)
    res.meta["case"] = case
    return res


def summary(res, window: float = 1.0) -> dict:
    """Max/final force and position errors and the final stiffness estimate of one run.

    ``settle_e_f_s`` is the last instant at which :math:`|e_f|` exceeds 2 % of :math:`|e_f(0)|`.
    """
    t = res.t
    e_f = res.internal["e_f"][:, 0]
    e_p = res.internal["e_p"][:, 0]
    late = t >= t[-1] - min(window, 0.5 * t[-1])
    above = np.nonzero(np.abs(e_f) > 0.02 * abs(e_f[0]))[0]
    return {
        "settle_e_f_s": float(t[above[-1]]) if above.size else 0.0,
        "max_abs_e_f_N": float(np.max(np.abs(e_f))),
        "final_window_max_e_f_N": float(np.max(np.abs(e_f[late]))),
        "max_abs_e_p_mm": float(1e3 * np.max(np.abs(e_p))),
        "final_window_max_e_p_mm": float(1e3 * np.max(np.abs(e_p[late]))),
        "K_e_hat_final_N_per_m": float(res.internal["K_e_hat"][-1, 0]),
        "max_abs_u_Nm": float(np.max(np.abs(res.u))),
        "contact_lost_samples": int(res.meta["contact_lost_samples"]),
    }


def reproduce(out_dir: Path | None = None, *, quick: bool = False, progress: bool = True) -> Report:
    """Run ARC, DRC and the exact-stiffness reference; table, Theorem-18 checks and figures.

    ``data["checks"]`` maps each check to ``True``/``False``, or ``None`` when it is not judged:
    with ``quick`` (0.6 s instead of 6 s) the checks of :data:`FULL_HORIZON_CHECKS` (final accuracy,
    ultimate bound of the disturbed case) are ``None``; ``data["check_status"]`` gives ``"pass"``,
    ``"fail"`` or ``"n/a"``.
    """
    t_final = T_QUICK if quick else T_FINAL
    results = {}
    for case in ("ARC", "DRC", "exact", "ARC-disturbed"):
        results[case] = run(case, t_final, progress=progress)
    rows = {k: summary(r) for k, r in results.items()}
    arc = results["ARC"]
    t = arc.t
    e_f = np.abs(arc.internal["e_f"][:, 0])
    e_p = np.abs(arc.internal["e_p"][:, 0])
    n = t.size
    first, last = slice(0, max(1, n // 4)), slice(n - max(1, n // 4), n)
    checks = {
        "a_torque_bounded_finite": bool(np.all(np.isfinite(arc.u))),
        "a_contact_kept": rows["ARC"]["contact_lost_samples"] == 0,
        "b_arc_force_error_decays": bool(e_f[last].max() < e_f[first].max()),
        "b_arc_position_error_decays": bool(e_p[last].max() < e_p[first].max()),
        "arc_final_force_error_below_drc": bool(
            rows["ARC"]["final_window_max_e_f_N"] <= rows["DRC"]["final_window_max_e_f_N"]
        ),
        "a_disturbed_in_ball": bool(
            rows["ARC-disturbed"]["final_window_max_e_f_N"] < 0.1 * abs(F_N0 - trajectory().force(0.0)[0])
            and rows["ARC-disturbed"]["contact_lost_samples"] == 0
        ),
        "K_e_hat_moves_toward_true": bool(
            abs(np.log(rows["ARC"]["K_e_hat_final_N_per_m"] / K_E_TRUE)) < abs(np.log(K_E0 / K_E_TRUE))
        ),
    }
    # on a quick run the claims about the final accuracy are not judged (None / "n/a")
    checks, status, verdicts = judge_checks(checks, FULL_HORIZON_CHECKS, t_final if quick else None, T_FINAL)
    lines = [
        f"{NAME}: {DESCRIPTION}",
        f"horizon {t_final} s, K_e true {K_E_TRUE:g} N/m, K_e_hat(0) {K_E0:g} N/m",
        f"{'case':<14} {'settle s':>8} {'max|e_f| N':>11} {'final|e_f| N':>13} {'max|e_p| mm':>12} "
        f"{'final|e_p| mm':>14} {'K_e_hat N/m':>12} {'max|u| Nm':>10}",
    ]
    for k, r in rows.items():
        lines.append(
            f"{k:<14} {r['settle_e_f_s']:8.3f} {r['max_abs_e_f_N']:11.4f} "
            f"{r['final_window_max_e_f_N']:13.4f} {r['max_abs_e_p_mm']:12.4f} "
            f"{r['final_window_max_e_p_mm']:14.4f} {r['K_e_hat_final_N_per_m']:12.1f} "
            f"{r['max_abs_u_Nm']:10.3f}"
        )
    lines.append("Theorem 18 checks: " + verdicts)
    figures = []
    if out_dir is not None:
        from arc_pin.plots.chapter8_3 import all_figures

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        figures = all_figures(results, out, K_e_true=K_E_TRUE)
    data = {
        "t_final": t_final,
        "table": rows,
        "checks": checks,
        "check_status": status,
        "setup": {
            "K_e_true": K_E_TRUE,
            "K_e_bounds": K_E_BOUNDS,
            "K_e0": K_E0,
            "mu": MU_TRUE,
            "theta_true": THETA_TRUE,
            "theta0": THETA0,
            "control_dt": CONTROL_DT,
            "physics_dt": PHYSICS_DT,
        },
    }
    return Report(name=NAME, text="\n".join(lines), data=data, figures=figures, results=results)
