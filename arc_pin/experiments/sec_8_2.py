r"""A demonstration of §8.2 (the text has no simulation): two SCARAs carrying an object, ARC vs DRC.

Set-up (designed here on the model of §8.2): two UCB/NSK SCARAs (M exactly (7.80)), bases at (0, 0) and
(0.8, 0) m, hold a 2 kg point-mass object by rigid point grasps at their tips (:math:`n_0 = 2`,
:math:`k = 2`, :math:`m = 2` internal-force channels, :math:`n_p = 2`). Unknown
:math:`\theta = [p_{1..3}^{(1)}, p_{1..3}^{(2)}, m_0]`, true
:math:`[3.694, 0.353, 0.363, 3.2, 0.3, 0.33, 2]`, :math:`\hat\theta(0) = [1.8, 0.18, 0.18, 1.8, 0.18,
0.18, 0.5]`. The object follows a figure-eight :math:`x_d = (0.4 + 0.04\sin\omega t,\ 0.3 +
0.03\sin 2\omega t)` m, :math:`\omega = \pi/2`, while the arms squeeze it with
:math:`f_{int,d} = [10\sqrt2 + 3.5\sin\pi t,\ 0]` N (:math:`f_{int} = (f_{e1} - f_{e2})/\sqrt2`,
i.e. 10 N per arm). Initial object position error (1, −1) cm; zero torque before t = 0.
Gains as in §8.1.3 (:math:`K_f = 0.02`, :math:`A_f = 10`, :math:`C_f = 0.001`, :math:`D_f = 0.01`,
:math:`K_\sigma = 1000`, :math:`A_p = 0, B_p = I, C_p = 400I, D_p = 40I`, (7.22) with
:math:`K_s = 100`, :math:`\Delta = 20`, :math:`\delta_p = 6`), :math:`\Gamma = 150` (arms), 50
(object mass). Sampling 1 ms, RK4 at 0.5 ms, Baumgarte 100 rad/s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from arc_pin.constrained.coordinated import CoordinatedARC, ObjectTrajectory
from arc_pin.constrained.model import robot_with_parameters
from arc_pin.constrained.multiarm import MultiArmSystem
from arc_pin.constrained.multiarm_plant import MultiArmPlant
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.experiments.report import Report, judge_checks
from arc_pin.parameters import make_parameter_space
from arc_pin.robots import load_robot
from arc_pin.simulation import simulate

NAME = "sec-8.2"
DESCRIPTION = "Sec. 8.2 (demonstration): two SCARAs carry an object with internal-force control, ARC vs DRC"

BASES = ((0.0, 0.0), (0.8, 0.0))
THETA_ARM1 = (3.694, 0.353, 0.363)
THETA_ARM2 = (3.2, 0.3, 0.33)
OBJECT_MASS = 2.0
THETA0 = (1.8, 0.18, 0.18, 1.8, 0.18, 0.18, 0.5)
LOWER = (1.0, 0.1, 0.1, 1.0, 0.1, 0.1, 0.0)
UPPER = (6.0, 0.6, 0.6, 6.0, 0.6, 0.6, 5.0)
GAMMA = (150.0,) * 6 + (50.0,)
X_ERR0 = (0.01, -0.01)
Q_GUESS = (0.2, 1.2, 2.9, -1.2)
T_FINAL = 4.0
T_QUICK = 0.5
#: checks about the behaviour at the end of the 4 s run, not judged on a quick run
FULL_HORIZON_CHECKS = ("arc_final_errors_below_drc",)
CONTROL_DT = 1e-3
PHYSICS_DT = 5e-4


def trajectory() -> ObjectTrajectory:
    r"""Figure-eight object motion and a squeezing internal force (see the module docstring)."""
    w = 0.5 * np.pi

    def motion(t):
        return (
            np.array([0.4 + 0.04 * np.sin(w * t), 0.3 + 0.03 * np.sin(2 * w * t)]),
            np.array([0.04 * w * np.cos(w * t), 0.06 * w * np.cos(2 * w * t)]),
            np.array([-0.04 * w * w * np.sin(w * t), -0.12 * w * w * np.sin(2 * w * t)]),
        )

    def force(t):
        return np.array([10.0 * np.sqrt(2.0) + 3.5 * np.sin(np.pi * t), 0.0])

    return ObjectTrajectory(motion, force)


def setup(case: str = "ARC", *, control_dt: float = CONTROL_DT, force_noise_std: float = 0.0):
    """Plant, controller and initial joint positions for ``case`` in {"ARC", "DRC"}."""
    robot = load_robot("ucb_nsk_scara")
    sp = make_parameter_space(robot, "scara_p", include_friction=False)
    arms = [robot_with_parameters(robot, sp, THETA_ARM1), robot_with_parameters(robot, sp, THETA_ARM2)]
    true = MultiArmSystem(arms, BASES, OBJECT_MASS)
    nominal = MultiArmSystem([robot, robot], BASES, 0.0, [sp, sp])
    comp = DynamicCompensator(2, Dz=40.0, Az=np.zeros((2, 2)), Bz=np.eye(2), Cz=400.0 * np.eye(2))
    ctrl = CoordinatedARC(
        nominal,
        trajectory(),
        compensator=comp,
        theta0=THETA0,
        lower=LOWER,
        upper=UPPER,
        gamma=GAMMA,
        delta_p=6.0,
        robust=ModifiedBoundaryLayer(np.full(4, 100.0), 20.0, 1.0, 0.5),
        adapt=case == "ARC",
        control_dt=control_dt,
    )
    x0 = ctrl.trajectory.motion(0.0)[0] + np.array(X_ERR0)
    q0 = true.configuration(x0, np.array(Q_GUESS))
    return MultiArmPlant(true, force_noise_std=force_noise_std), ctrl, q0


def run(case: str = "ARC", t_final: float = T_FINAL, *, progress: bool = False, **options):
    """Simulate one case; returns the :class:`~arc_pin.simulation.result.Result`."""
    plant, ctrl, q0 = setup(case, **options)
    res = simulate(plant, ctrl, t_final, q0=q0, physics_dt=PHYSICS_DT, progress=None if progress else False)
    res.meta["case"] = case
    return res


def summary(res, window: float = 1.0) -> dict:
    """Max/final internal-force and object-position errors of one run."""
    t = res.t
    late = t >= t[-1] - min(window, 0.5 * t[-1])
    e_f = np.linalg.norm(res.internal["e_f"], axis=1)
    e_p = np.linalg.norm(res.internal["e_p"], axis=1)
    return {
        "max_norm_e_f_N": float(e_f.max()),
        "final_window_max_norm_e_f_N": float(e_f[late].max()),
        "max_norm_e_p_mm": float(1e3 * e_p.max()),
        "final_window_max_norm_e_p_mm": float(1e3 * e_p[late].max()),
        "max_abs_u_Nm": float(np.abs(res.u).max()),
        "max_grasp_gap_m": float(res.internal["grasp_gap"].max()),
    }


def reproduce(out_dir: Path | None = None, *, quick: bool = False, progress: bool = True) -> Report:
    """Run ARC and DRC; table, the Theorem-17-type checks (as §8.2 claims) and figures.

    ``data["checks"]`` maps each check to ``True``/``False``, or ``None`` when it is not judged:
    with ``quick`` (0.5 s instead of 4 s) the checks of :data:`FULL_HORIZON_CHECKS` (final accuracy)
    are ``None``; ``data["check_status"]`` gives ``"pass"``, ``"fail"`` or ``"n/a"``.
    """
    t_final = T_QUICK if quick else T_FINAL
    results = {}
    for case in ("ARC", "DRC"):
        results[case] = run(case, t_final, progress=progress)
    rows = {k: summary(r) for k, r in results.items()}
    arc = results["ARC"]
    e_f = np.linalg.norm(arc.internal["e_f"], axis=1)
    n = max(1, arc.t.size // 4)
    measured = {
        "torque_finite": bool(np.all(np.isfinite(arc.u))),
        "arc_internal_force_error_decays": bool(e_f[-n:].max() < e_f[:n].max()),
        "arc_final_errors_below_drc": bool(
            rows["ARC"]["final_window_max_norm_e_f_N"] <= rows["DRC"]["final_window_max_norm_e_f_N"]
            and rows["ARC"]["final_window_max_norm_e_p_mm"] <= rows["DRC"]["final_window_max_norm_e_p_mm"]
        ),
    }
    # on a quick run the claims about the final accuracy are not judged (None / "n/a")
    checks, status, verdicts = judge_checks(
        measured, FULL_HORIZON_CHECKS, t_final if quick else None, T_FINAL
    )
    lines = [
        f"{NAME}: {DESCRIPTION}",
        f"horizon {t_final} s; object mass {OBJECT_MASS} kg (estimated from {THETA0[-1]} kg)",
        f"{'case':<5} {'max|e_f| N':>11} {'final|e_f| N':>13} {'max|e_p| mm':>12} {'final|e_p| mm':>14} "
        f"{'max|u| Nm':>10}",
    ]
    for k, r in rows.items():
        lines.append(
            f"{k:<5} {r['max_norm_e_f_N']:11.4f} {r['final_window_max_norm_e_f_N']:13.4f} "
            f"{r['max_norm_e_p_mm']:12.4f} {r['final_window_max_norm_e_p_mm']:14.4f} "
            f"{r['max_abs_u_Nm']:10.3f}"
        )
    lines.append("checks: " + verdicts)
    figures = []
    if out_dir is not None:
        from arc_pin.plots.common import LINESTYLES, new_figure, savefig

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        for key, scale, ylabel in (
            ("e_f", 1.0, "|e_f| internal force [N]"),
            ("e_p", 1e3, "|e_p| object [mm]"),
        ):
            fig, axes = new_figure(1, 1)
            ax = axes[0, 0]
            for i, (lab, r) in enumerate(results.items()):
                ax.semilogy(
                    r.t,
                    np.maximum(scale * np.linalg.norm(r.internal[key], axis=1), 1e-12),
                    LINESTYLES[i % 4],
                    label=lab,
                )
            ax.set_xlabel("t [s]")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
            figures.append(savefig(fig, out / f"sec_8_2_{key}.png"))
    data = {
        "t_final": t_final,
        "table": rows,
        "checks": checks,
        "check_status": status,
        "theta_hat_final_ARC": arc.theta_hat[-1].tolist(),
    }
    return Report(name=NAME, text="\n".join(lines), data=data, figures=figures, results=results)
