r"""Table 7.1: the ten trajectory-tracking controllers on the UCB/NSK SCARA (§7.3–7.4), simulated.

The experiment of chapter 7 ran ten controllers on a two-link direct-drive SCARA carrying an
unknown payload (about 1 kg, estimate starting at 9 kg). This module rebuilds it as a simulation:

* **plant** (the "real robot"): ``load_robot("ucb_nsk_scara", payload_mass=1.0)`` — the model
  (7.80) in Pinocchio, with the bundled joint friction, viscous :math:`[1.0, 0.3]` N·m·s/rad plus
  Coulomb :math:`[3.0, 1.0]` N·m (exact sign, no smoothing). The dissertation lumps friction into
  :math:`\tilde f` with :math:`\lVert\tilde f\rVert \le h_f = 9` N·m (7.3) and gives no model; these
  values keep :math:`\lVert f\rVert \le 8.0` N·m at the trajectory's peak speeds (4.7, 4.2 rad/s), are
  of the order of the cogging/bearing friction of NSK direct-drive motors, and the Coulomb part
  produces the error spikes at velocity reversals of Fig. 7.10. The plant is not tuned to the table;
* **sensing**: encoder quantization 153,600 counts/rev (§7.3), velocity from the difference of
  two consecutive positions followed by a first-order filter (cut-off 100 Hz, core-sim's default;
  the dissertation gives none, U11 of docs/readings.md); sampling and ZOH control at :math:`\Delta T = 1` ms;
  torques saturated at 245 and 39.2 N·m;
* **controllers**: :func:`controller` builds each one exactly as §7.4.2 on the *nominal* model
  (the SCARA without payload and without friction), :math:`\theta = m_p`,
  :math:`\Omega_\theta = (-10^{-5}, 10 + 10^{-5})` kg, :math:`\hat\theta(0) = 9` kg, :math:`h_f = 9`;
* **trajectory**: §7.4.1 (:func:`desired_trajectory`), zero initial error, :math:`T_f = 10` s.

:func:`reproduce` runs the ten simulations on two processes, prints Table 7.1 beside the
dissertation's numbers, checks the conclusions (a)–(d) of §7.4.3 and writes Figures 7.3–7.11.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from arc_pin.control.presets import PRESET_NAMES, make_controller
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import ParameterError
from arc_pin.experiments.report import Report
from arc_pin.progress import track

NAME = "table-7.1"
DESCRIPTION = "Table 7.1: the ten tracking controllers on the UCB/NSK SCARA (payload 1 kg, estimate 9 kg)"

#: True payload of the experiment [kg] ("around 1 kg", §7.3).
TRUE_PAYLOAD = 1.0
#: Initial payload estimate [kg] (§7.3).
THETA0 = 9.0
#: Ω_θ = (−1e-5, m_pmax + 1e-5) with m_pmax = 10 kg (§7.3).
BOUNDS = (-1e-5, 10.0 + 1e-5)
#: Constant bound of the lumped friction/disturbance, h_f [N·m] (7.3), §7.3.
H_F = 9.0
#: Duration T_f [s] (§7.4.1) and the quick-mode horizon.
T_FINAL = 10.0
T_QUICK = 1.5
CONTROL_DT = 1e-3

#: Table 7.1 as printed [L8384-8410]: eM, eF, L[ef], L2[e] [rad], L[u1], L[u2] [N·m], cu.
PAPER = {
    "ASMC": (0.0301, 0.0167, 0.0058, 0.0058, 32.1, 6.2, 0.54),
    "SLAC": (0.0520, 0.0325, 0.0160, 0.0133, 32.8, 6.2, 0.55),
    "DCARC": (0.0201, 0.0134, 0.0039, 0.0039, 30.6, 6.4, 0.41),
    "DCAL": (0.0353, 0.0199, 0.0092, 0.0081, 30.3, 6.3, 0.43),
    "DCRC(I)": (0.0256, 0.0227, 0.0077, 0.0081, 30.3, 6.3, 0.42),
    "DCRC(NI)": (0.0690, 0.0486, 0.0175, 0.0209, 29.6, 6.1, 0.40),
    "NPID(I)": (0.0202, 0.0195, 0.0066, 0.0061, 30.5, 6.4, 0.41),
    "NPID(NI)": (0.0386, 0.0346, 0.0151, 0.0145, 29.8, 6.3, 0.40),
    "PIDAC": (0.0705, 0.0158, 0.0057, 0.0070, 30.4, 6.3, 0.44),
    "ARCAG": (0.0364, 0.0119, 0.0035, 0.0045, 30.2, 6.3, 0.42),
}
KEYS = ("eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu")
ADAPTIVE = ("ASMC", "SLAC", "DCARC", "DCAL", "ARCAG")

# --- §7.4.2 gains --------------------------------------------------------------------------------
#: K_x printed for DCARC (U10 of docs/readings.md); it is B_σᵀP_σ of the z = ∫e realization with
#: Q_σ = diag{1e5, 1e4} per joint on (z, e) to within 4 % (the Lyapunov solution is [125, 1253.1]).
KX_INTEGRATOR = np.array([[120.0, 0.0, 1250.0, 0.0], [0.0, 12.0, 0.0, 125.0]])
#: K_x printed for DCAL / DCRC(NI) / NPID(NI): [0, 0, 2500, 0; 0, 0, 0, 250] — zero on the (unused)
#: compensator states, P_σ = Q_σ/40 on e. With the compensator off, x_σ = e and K_x = diag{2500, 250}.
KX_PLAIN = np.diag([2500.0, 250.0])
_KS = np.diag([60.0, 4.0])


def _integrator() -> DynamicCompensator:
    r"""Remark 21 with :math:`k_p = 40, k_i = 400` (critically damped, :math:`\omega_\sigma = 20`)."""
    return DynamicCompensator.integrator(2, 40.0, 400.0)


def _plain() -> DynamicCompensator:
    return DynamicCompensator.plain(2, 20.0)


#: name -> the §7.4.2 keyword gains for :func:`~arc_pin.control.presets.make_controller`.
GAINS: dict[str, dict] = {
    "ASMC": dict(
        compensator="I", K_sigma=[40.0, 5.0], Gamma=10.0, Ks=_KS, eps1=1.0, eps2=0.5, delta=300.0, h_f=H_F
    ),
    "SLAC": dict(compensator="NI", K_sigma=[180.0, 15.0], Gamma=10.0),
    "DCARC": dict(
        compensator="I",
        K_x=KX_INTEGRATOR,
        K_sigma=[100.0, 8.0],
        gamma5=1000.0,
        Ks=_KS,
        eps1=1.0,
        eps2=0.5,
        delta=200.0,
        h_f=H_F,
        Gamma=10.0,
    ),
    "DCAL": dict(compensator="NI", K_x=KX_PLAIN, K_sigma=[170.0, 14.0], gamma5=1000.0, Gamma=10.0),
    "DCRC(I)": dict(
        compensator="I",
        K_x=KX_INTEGRATOR,
        K_sigma=[100.0, 8.0],
        gamma5=1000.0,
        Ks=_KS,
        eps1=1.0,
        eps2=0.5,
        delta=200.0,
        h_f=H_F,
    ),
    "DCRC(NI)": dict(
        compensator="NI",
        K_x=KX_PLAIN,
        K_sigma=[100.0, 8.0],
        gamma5=1000.0,
        Ks=_KS,
        eps1=1.0,
        eps2=0.5,
        delta=200.0,
        h_f=H_F,
    ),
    "NPID(I)": dict(compensator="I", K_x=KX_INTEGRATOR, K_sigma=[160.0, 12.0], gamma5=1000.0, f_c=[0.0, 0.0]),
    "NPID(NI)": dict(compensator="NI", K_x=KX_PLAIN, K_sigma=[160.0, 12.0], gamma5=1000.0, f_c=[0.0, 0.0]),
    "PIDAC": dict(
        compensator="I",
        K_x=KX_INTEGRATOR,
        K0=[10.0, 1.0],
        gamma5_0=1000.0,
        fc0=[0.0, 0.0],
        rate_fc=[10.0, 2.0],
        leak_fc=[0.1, 0.1],
        rate_K=[1000.0, 10.0],
        leak_K=[0.0002, 0.02],
        rate_gamma5=1e4,
        leak_gamma5=2e-5,
        shape=None,
    ),
    "ARCAG": dict(
        compensator="I",
        K_x=KX_INTEGRATOR,
        Ks=_KS,
        eps1=1.0,
        eps2=0.5,
        delta=200.0,
        h_f=H_F,
        Gamma=10.0,
        K0=[20.0, 3.0],
        gamma5_0=500.0,
        rate_K=[1000.0, 10.0],
        leak_K=[0.00003, 0.003],
        rate_gamma5=1e4,
        leak_gamma5=1e-4,
        shape=None,
    ),
}
#: the fixed gains the adaptive-gain laws are compared with in §7.4.3 (d)
FIXED_GAINS = {"PIDAC": ("NPID(I)", np.array([160.0, 12.0])), "ARCAG": ("DCARC", np.array([100.0, 8.0]))}


def desired_trajectory():
    r"""The §7.4.1 trajectory (rad), :math:`q_d(0) = \dot q_d(0) = \ddot q_d(0) = 0`.

    .. math::
        q_{d1} = 1.5\,(1.181 - 0.3343 e^{-5t} - \cos(\pi t - 0.561)), \quad
        q_{d2} = 1.3045 - 0.538 e^{-5t} - \cos(\tfrac43\pi t - 0.697)

    (amplitude 1 for joint 2, U9 of docs/readings.md.)
    """
    from arc_pin.trajectories import chapter7_trajectory

    return chapter7_trajectory()


def nominal_robot():
    """The controllers' model: the SCARA of (7.80) without payload and without friction."""
    from arc_pin.robots import load_robot

    return load_robot("ucb_nsk_scara", viscous=0.0, coulomb=0.0)


def plant_robot(payload_mass: float = TRUE_PAYLOAD):
    """The simulated "real" robot: payload ``payload_mass`` [kg] and the bundled joint friction."""
    from arc_pin.robots import load_robot

    return load_robot("ucb_nsk_scara", payload_mass=payload_mass)


def parameter_space(robot=None):
    r""":math:`\theta = m_p` [kg] with :math:`\Omega_\theta = (-10^{-5}, 10 + 10^{-5})`, nominal 9 kg."""
    from arc_pin.parameters import make_parameter_space

    robot = nominal_robot() if robot is None else robot
    space = make_parameter_space(robot, "payload", include_friction=False)
    return space.with_bounds(lower=[BOUNDS[0]], upper=[BOUNDS[1]], nominal=[THETA0])


def controller(name: str, *, robot=None, trajectory=None, **overrides):
    r"""Controller ``name`` configured as in §7.4.2 (nominal SCARA, θ = m_p, θ̂(0) = 9 kg, 1 ms).

    Args:
        name: one of :data:`~arc_pin.control.presets.PRESET_NAMES`.
        robot: nominal robot (default :func:`nominal_robot`).
        trajectory: default :func:`desired_trajectory`.
        **overrides: gain keywords replacing the §7.4.2 ones.
    """
    from arc_pin.control.presets import _check_name

    _check_name(name)
    robot = nominal_robot() if robot is None else robot
    trajectory = desired_trajectory() if trajectory is None else trajectory
    g = dict(GAINS[name])
    g["compensator"] = _integrator() if g["compensator"] == "I" else _plain()
    g.update(overrides)
    if name not in ("NPID(I)", "NPID(NI)", "PIDAC"):
        space = parameter_space(robot)
        g.setdefault("space", space)
        g.setdefault("theta0", [THETA0])
        g.setdefault("lower", [BOUNDS[0]])
        g.setdefault("upper", [BOUNDS[1]])
    g.setdefault("torque_limit", np.asarray(robot.effort_limit, dtype=float))
    return make_controller(name, robot, trajectory, "payload", control_dt=CONTROL_DT, **g)


#: Cut-off of the first-order velocity filter [Hz] (not given in the dissertation, U11 of docs/readings.md).
VELOCITY_CUTOFF_HZ = 100.0


def _simulate_one(name: str, t_final: float, plant_options: dict | None = None) -> tuple[str, object, float]:
    from arc_pin.robots import load_robot
    from arc_pin.simulation import simulate
    from arc_pin.simulation.sensors import Sensor

    opts = dict(plant_options or {})
    cutoff = float(opts.pop("cutoff_hz", VELOCITY_CUTOFF_HZ))
    scale = float(opts.pop("friction_scale", 1.0))
    if opts:
        raise ParameterError(f"unknown plant options {sorted(opts)}; expected cutoff_hz, friction_scale")
    t0 = time.perf_counter()
    plant = plant_robot()
    if scale != 1.0:
        plant = load_robot(
            "ucb_nsk_scara",
            payload_mass=TRUE_PAYLOAD,
            viscous=scale * plant.viscous,
            coulomb=scale * plant.coulomb,
        )
    ctrl = controller(name)
    res = simulate(
        plant,
        ctrl,
        t_final,
        control_dt=CONTROL_DT,
        sensor=Sensor.from_robot(plant, cutoff_hz=cutoff),
        friction=True,
        coulomb_smoothing=None,
        saturate=True,
    )
    return name, res, time.perf_counter() - t0


def run_all(
    names=PRESET_NAMES,
    t_final: float = T_FINAL,
    *,
    workers: int = 2,
    progress: bool = True,
    plant_options: dict | None = None,
) -> dict:
    """Simulate ``names`` in ``workers`` processes; returns name -> Result (in the order of ``names``).

    ``plant_options`` (for sensitivity studies, not used by :func:`reproduce`): ``cutoff_hz`` of the
    velocity filter and ``friction_scale`` multiplying the plant's viscous and Coulomb friction.
    """
    out = {}
    desc = f"table-7.1 {t_final:g} s"
    if workers <= 1:
        for n in track(names, desc, progress=None if progress else False, unit="controller"):
            out[n] = _simulate_one(n, t_final, plant_options)[1]
        return out
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        futs = [ex.submit(_simulate_one, n, t_final, plant_options) for n in names]
        done = cf.as_completed(futs)
        for f in track(done, desc, progress=None if progress else False, total=len(futs), unit="controller"):
            n, r, _ = f.result()
            out[n] = r
    return {n: out[n] for n in names}


def evaluate(results: dict, t_final: float) -> tuple[dict, dict, dict, list[dict]]:
    """Indexes, final payload estimates, final adapted gains and the §7.4.3 checks of ``results``."""
    rows, payload_final, gains_final = {}, {}, {}
    for n, r in results.items():
        rows[n] = indexes(r, t_final)
        if n in ADAPTIVE:
            payload_final[n] = float(r.theta_hat[-1, 0])
        if n in FIXED_GAINS:
            gains_final[n] = np.asarray(r.internal["K_hat"][-1], dtype=float)
    return rows, payload_final, gains_final, conclusions(rows, payload_final, gains_final)


def indexes(result, t_final: float) -> dict:
    """The §7.4.1 indexes of one run (last-3-s window, shorter in quick mode)."""
    from arc_pin.metrics import tracking_indexes

    ix = tracking_indexes(result, t_final_window=min(3.0, 0.3 * t_final))
    return {k: float(ix[k]) for k in KEYS}


def _fmt_table(rows: dict) -> str:
    head = f"{'controller':10s} " + " ".join(
        f"{k:>15s}" for k in ("eM", "eF", "L[ef]", "L2[e]", "L[u1]", "L[u2]", "cu")
    )
    lines = [head, f"{'':10s} " + " ".join(f"{'sim (paper)':>15s}" for _ in KEYS), "-" * len(head)]
    for n, ix in rows.items():
        cells = []
        for j, k in enumerate(KEYS):
            fmt = "{:.4f}" if j < 4 else ("{:.1f}" if j < 6 else "{:.2f}")
            cells.append(f"{fmt.format(ix[k])} ({fmt.format(PAPER[n][j])})".rjust(15))
        lines.append(f"{n:10s} " + " ".join(cells))
    return "\n".join(lines)


def _check(label: str, ok: bool, detail: str) -> dict:
    return {"claim": label, "pass": bool(ok), "detail": detail}


def conclusions(
    rows: dict, payload_final: dict, gains_final: dict, *, true_payload: float = TRUE_PAYLOAD
) -> list[dict]:
    r"""Check §7.4.3 (a)–(d) and the fairness claim on the simulated indexes (PASS/FAIL with numbers).

    Each check encodes the dissertation's own claim, with its own factor where it states one:
    (a) adaptation reduces the final and average errors "by about 2x" (checked: at least x1.5) and
    gives a better transient too, and the estimates converge to the true payload (checked: within
    0.5 kg of 1 kg at Tf); (b) the integrator improves every index "by more than 2x"; (c) desired
    compensation improves every index, with less chattering; (d) gain adaptation gives a poorer
    transient and gains that rise to end slightly above the fixed ones; fairness: the same effort and
    the same degree of chattering for all ten (checked: max/min below 1.25 for L[u1] and 1.5 for cu;
    the paper's cu spans 0.40-0.55, a ratio of 1.4). ``true_payload`` [kg] is the plant's payload
    of the convergence check (a Monte-Carlo plant's, :mod:`arc_pin.sweeps.monte_carlo`).
    """
    out = []

    def ratios(a, b, keys, factor=1.0):
        ok = all(rows[b][k] > factor * rows[a][k] for k in keys)
        return ok, ", ".join(
            f"{k} {rows[a][k]:.4f} vs {rows[b][k]:.4f} (x{rows[b][k] / max(rows[a][k], 1e-12):.2f})"
            for k in keys
        )

    for a, b in (("DCARC", "DCRC(I)"), ("DCAL", "DCRC(NI)")):
        ok, d = ratios(a, b, ("eF", "Lef", "L2e"), 1.5)
        out.append(
            _check(
                f"(a) adaptation reduces final/average errors (paper: ~x2; checked >= x1.5): {a} vs {b}",
                ok,
                d,
            )
        )
        ok, d = ratios(a, b, ("eM",))
        out.append(_check(f"(a) adaptation gives a better transient too: {a} vs {b}", ok, d))
    ok = all(abs(payload_final[n] - true_payload) < 0.5 for n in ADAPTIVE)
    truth = "1 kg" if true_payload == TRUE_PAYLOAD else "payload of the plant"
    out.append(
        _check(
            f"(a) payload estimates converge from 9 kg to the true {truth} (within 0.5 kg at Tf)",
            ok,
            ", ".join(f"{n} {payload_final[n]:.2f} kg" for n in ADAPTIVE),
        )
    )
    for a, b in (("DCRC(I)", "DCRC(NI)"), ("NPID(I)", "NPID(NI)")):
        ok, d = ratios(a, b, ("eM", "eF", "Lef", "L2e"), 2.0)
        out.append(
            _check(f"(b) the integrator improves every error index by more than x2: {a} vs {b}", ok, d)
        )
    for a, b in (("DCARC", "ASMC"), ("DCAL", "SLAC")):
        ok, d = ratios(a, b, ("eM", "eF", "Lef", "L2e", "cu"))
        out.append(
            _check(
                f"(c) desired compensation improves every error index, with less chattering (cu): {a} vs {b}",
                ok,
                d,
            )
        )
    for a, (b, fixed) in FIXED_GAINS.items():
        ok = rows[a]["eM"] > rows[b]["eM"]
        out.append(
            _check(
                f"(d) gain adaptation gives a poorer transient: eM {a} > {b}",
                ok,
                f"eM {rows[a]['eM']:.4f} vs {rows[b]['eM']:.4f}",
            )
        )
        K = gains_final[a]
        K0 = np.asarray(GAINS[a]["K0"], dtype=float)
        out.append(
            _check(
                f"(d) {a}'s K_sigma rises from its small initial value",
                bool(np.all(K > K0)),
                f"K_hat: {K0.tolist()} -> {np.round(K, 2).tolist()}",
            )
        )
        ratio = K / fixed
        # §7.4.3 (d): the gains rise from small initial values and end "slightly larger" than the fixed
        # ones (PIDAC: 180 and 12.6 vs NPID(I)'s 160 and 12). Checked as: within -25 % / +50 % of them.
        ok = bool(np.all(ratio > 0.75) and np.all(ratio < 1.5))
        out.append(
            _check(
                f"(d) {a}'s adapted K_sigma ends near (paper: slightly above) the fixed gains of {b}",
                ok,
                f"K_hat(Tf) = {np.round(K, 2).tolist()} vs {fixed.tolist()} "
                f"(ratio {np.round(ratio, 2).tolist()}; band 0.75-1.5)",
            )
        )
    lu1 = [r["Lu1"] for r in rows.values()]
    cu = [r["cu"] for r in rows.values()]
    out.append(
        _check(
            "fair comparison: similar effort L[u1] for all ten (max/min < 1.25)",
            max(lu1) / min(lu1) < 1.25,
            f"L[u1] in [{min(lu1):.1f}, {max(lu1):.1f}] N·m",
        )
    )
    out.append(
        _check(
            "fair comparison: similar degree of chattering cu for all ten (max/min < 1.5)",
            max(cu) / max(min(cu), 1e-12) < 1.5,
            f"cu in [{min(cu):.2f}, {max(cu):.2f}] (paper: 0.40-0.55)",
        )
    )
    return out


def reproduce(out_dir: Path | None = None, *, quick: bool = False, progress: bool = True) -> Report:
    """Simulate the ten controllers, print Table 7.1 beside the dissertation's, check (a)–(d), plot.

    Args:
        out_dir: folder for Figures 7.3–7.11 (PNG); ``None`` writes no figure.
        quick: short horizon (1.5 s) for tests and smoke runs (indexes are then not comparable).
        progress: a progress bar over the controllers (:mod:`arc_pin.progress`; only on a terminal).

    Returns:
        :class:`~arc_pin.experiments.report.Report` with ``data[name]`` = the indexes (``eM, eF,
        Lef, L2e, Lu1, Lu2, cu``, plus ``payload_final`` [kg] for the adaptive ones and ``K_final``
        for PIDAC/ARCAG), ``data["_conclusions"]`` and ``data["_meta"]``; ``results`` are the Results.
    """
    t_final = T_QUICK if quick else T_FINAL
    wall = time.perf_counter()
    results = run_all(PRESET_NAMES, t_final, workers=2, progress=progress)
    rows, payload_final, gains_final, checks = evaluate(results, t_final)
    data: dict = {}
    for n in results:
        entry = dict(rows[n])
        if n in payload_final:
            entry["payload_final"] = payload_final[n]
        if n in gains_final:
            entry["K_final"] = gains_final[n].tolist()
        entry["paper"] = dict(zip(KEYS, PAPER[n], strict=True))
        data[n] = entry
    elapsed = time.perf_counter() - wall
    data["_conclusions"] = checks
    data["_meta"] = {
        "t_final": t_final,
        "quick": quick,
        "true_payload_kg": TRUE_PAYLOAD,
        "theta0_kg": THETA0,
        "wall_s": elapsed,
        "plant": "ucb_nsk_scara + 1 kg, viscous [1.0, 0.3], Coulomb [3.0, 1.0]",
        "sensor": "153600 counts/rev, difference + 1st-order filter 100 Hz",
        "control_dt": CONTROL_DT,
    }
    lines = [
        f"Table 7.1 (simulation; dissertation's experiment in parentheses), Tf = {t_final} s"
        + ("  [QUICK: short horizon, not comparable]" if quick else ""),
        _fmt_table(rows),
        "",
        "payload estimate at Tf [kg] (true 1, start 9): "
        + ", ".join(f"{n} {v:.3f}" for n, v in payload_final.items()),
        "adapted K_sigma at Tf: "
        + ", ".join(f"{n} {np.round(v, 1).tolist()}" for n, v in gains_final.items()),
        "",
        "Conclusions of section 7.4.3:",
    ]
    for c in checks:
        lines.append(f"  [{'PASS' if c['pass'] else 'FAIL'}] {c['claim']}: {c['detail']}")
    lines.append(f"\n(wall time {elapsed:.1f} s)")
    figures = []
    if out_dir is not None:
        from arc_pin.plots.chapter7 import table_7_1_figures

        figures = table_7_1_figures(results, rows, Path(out_dir), paper=PAPER, workers=2)
    return Report(name=NAME, text="\n".join(lines), data=data, figures=figures, results=results)
