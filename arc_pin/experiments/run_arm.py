r"""One chapter-7 controller on any arm: an unknown payload carried along an exciting trajectory.

``arc-pin run --robot panda --controller DCARC --uncertain payload`` calls :func:`run`:

* the **payload box** is [0, m̄] with m̄ from :func:`arm_setup` (the largest of 10 ... 0.2 kg that
  is feasible and controllable on this arm); the **plant** carries the true payload, min(2 kg,
  m̄/2) by default, on the robot's payload law at its tip frame, with the friction of its model;
* the **controller** is :func:`~arc_pin.control.presets.make_controller` on the robot *without*
  payload, with θ from ``uncertain`` (``"payload"``: θ = m_p, estimate starting at 0 kg;
  ``"links"``: the standard inertial parameters, estimate starting at the payload-free values),
  the default gains (scaled with the arm's inertia, see :mod:`arc_pin.control.presets`) and the
  model's friction compensated as known, at the reference velocity (see :func:`friction_rate`);
* the **trajectory** is :func:`~arc_pin.trajectories.exciting_trajectory` (a seeded multi-sine
  feasible at m̄ by construction; persistently exciting for the payload), starting from zero
  tracking error; ``make_controller`` refuses an infeasible run unless ``force``;
* the report carries a **verdict** (:mod:`arc_pin.verdict`); a diverged run is a failed verdict;
* ideal sensing (no quantization) at 1 ms, torques saturated at the effort limits; physics
  sub-steps from :func:`physics_substeps`.

Gravity acts on these arms (unlike the horizontal SCARA), so the payload enters :math:`G(q)` and
the estimate is driven mostly by the gravity torque it has to hold.
"""

from __future__ import annotations

import hashlib
import threading
import time
from pathlib import Path

import numpy as np

from arc_pin._checks import symmetric
from arc_pin.experiments.report import Report

NAME = "run-arm"
DESCRIPTION = "one controller on any arm with an unknown payload along an exciting trajectory"


def friction_rate(robot, q) -> float:
    r"""The fastest viscous-friction rate :math:`\max\mathrm{Re}\,\lambda(M(q)^{-1}B)` [1/s] of the model.

    Some example-robot-data arms carry large viscous friction on links of tiny inertia and no
    armature (xArm7: :math:`B = 2` N·m·s/rad on :math:`1.4\cdot10^{-4}` kg·m²). With
    :math:`\lambda\Delta T \gtrsim 1` the plant needs sub-steps (RK4 is stable for
    :math:`h\lambda < 2.78`): :func:`physics_substeps`. The law itself is not at risk: its model
    takes the friction at the reference velocity :math:`\dot q_r`
    (:func:`arc_pin.parameters.map_columns`), so the friction is always in the model
    (docs/robots.md, "ASMC on z1 and xArm7").
    """
    import pinocchio as pin

    M = pin.crba(robot.model, robot.model.createData(), np.asarray(q, dtype=float))
    M = symmetric(M)
    B = np.diag(np.asarray(robot.viscous, dtype=float))
    return float(np.max(np.linalg.eigvals(np.linalg.solve(M, B)).real, initial=0.0))


#: the most physics sub-steps per control period :func:`physics_substeps` gives
MAX_SUBSTEPS = 50


def physics_substeps(robot, q, control_dt: float) -> int:
    r"""Physics sub-steps per control period: :math:`\lceil\lambda\Delta T\rceil`, at least 1.

    :math:`\lambda` is :func:`friction_rate` at ``q``; RK4 then steps at :math:`h\lambda \le 1`.

    Raises:
        StiffPlantError: more than :data:`MAX_SUBSTEPS` would be needed (the joint with the largest
            :math:`B_{ii}/M_{ii}` is named). A URDF without rotor inertia (armature) on a light link
            with viscous friction does this (tiago's ``arm_7_joint``: 1 N·m·s/rad on 4e-6 kg·m²).
    """
    import pinocchio as pin

    from arc_pin.errors import StiffPlantError

    lam = friction_rate(robot, q)
    n = int(max(1, np.ceil(lam * control_dt)))
    if n > MAX_SUBSTEPS:
        M = pin.crba(robot.model, robot.model.createData(), np.asarray(q, dtype=float))
        ratio = np.asarray(robot.viscous, dtype=float) / np.diag(M)
        j = int(np.argmax(ratio))
        raise StiffPlantError(
            f"{robot.name}: viscous friction {robot.viscous[j]:g} N·m·s/rad on joint "
            f"{robot.joint_names[j]!r} with inertia {np.diag(M)[j]:.3g} kg·m² gives a friction rate of "
            f"{lam:.3g} 1/s; RK4 needs {n} sub-steps per {control_dt * 1e3:g} ms period (h·λ ≤ 1), more "
            f"than the {MAX_SUBSTEPS} allowed. Give the joints their rotor inertia (armature=, or "
            f"<dynamics> in the URDF) or lock the joint (lock_joints=[{robot.joint_names[j]!r}])"
        )
    return n


#: a default trajectory is a real test (issue 8) when every joint's peak speed reaches SPEED_MIN of its
#: velocity limit (1 rad/s where none is given) and the most loaded joint EFFORT_MIN of its effort limit
SPEED_MIN, EFFORT_MIN = 1.0 / 3.0, 0.2

#: payload bounds [kg] tried from the top by :func:`arm_setup` (the SCARA's 10 kg first)
PAYLOAD_LADDER = (10.0, 5.0, 2.0, 1.0, 0.5, 0.2)


def moving_mass(robot) -> float:
    """The arm's own moving mass [kg]: the sum of the masses of the bodies its joints carry.

    ``pin.computeTotalMass``: Pinocchio has merged the fixed links into their parent bodies, and the
    world's body (a world-fixed base) does not count. :func:`arm_setup` never offers a payload bound
    above it.
    """
    import pinocchio as pin

    return float(pin.computeTotalMass(robot.model))


def arm_setup(robot, seed: int = 0, payload_bound: float | None = None, at_least: float = 0.0):
    """The run's payload box [0, m̄] and its exciting trajectory, feasible at m̄ by construction.

    m̄ is ``payload_bound`` or the largest of :data:`PAYLOAD_LADDER` that is **at most the arm's own
    moving mass** (:func:`moving_mass`) and for which

    * :func:`~arc_pin.trajectories.exciting_trajectory` finds a trajectory whose worst-case torque
      over [0, m̄] stays within 60 % of every effort limit (*feasible*), and
    * the default-gain rule (:func:`~arc_pin.control.defaults.gain_inertia`, at DCARC's rates)
      reaches the feedback stiffness that the model mismatch at m̄ asks on every joint within the
      sampling limit (*controllable*: no "stiffness below" note). If no feasible bound is
      controllable, the smallest feasible one is used (the run's verdict will tell).

    The mass cap is the rule for arms whose effort limits do not bound the payload: a URDF without
    effort limits (the double pendulums: none given, so nothing is *feasible* or not) or with
    generous ones (asr_twodof, 1.1 kg of links and 30 N·m) would otherwise keep 10 kg. A payload
    heavier than the arm changes M(q) by more than the payload-free model the default gains are
    shaped on (docs/robots.md, "The robot zoo"). A true payload ``at_least`` above every admissible
    rung gives the box [0, ``at_least``].

    Without ``payload_bound`` only rungs ``>= at_least`` [kg] are tried (the true payload the box
    must contain); a given ``payload_bound`` is used as it is.

    The result is kept per arm (its dynamic parameters, friction and limits) and arguments, so the
    three runs of a zoo row or the runs of a sweep search once per process.

    Returns:
        ``(trajectory, m̄)``.

    Raises:
        InfeasibleError: not even the smallest bound of the ladder (or the given one) is feasible.
    """
    key = (_fingerprint(robot), int(seed), payload_bound, float(at_least))
    with _SETUP_LOCK:
        hit = _SETUP_CACHE.get(key)
    if hit is None:
        hit = _arm_setup(robot, seed, payload_bound, at_least)
        with _SETUP_LOCK:
            if len(_SETUP_CACHE) >= 32:
                _SETUP_CACHE.clear()
            _SETUP_CACHE[key] = hit
    return hit


_SETUP_CACHE: dict = {}
_SETUP_LOCK = threading.Lock()


def _fingerprint(robot) -> str:
    """A digest of what :func:`arm_setup` reads of an arm: payload site, parameters, friction, limits."""
    from arc_pin.dynamics import dynamic_parameters

    m = robot.model
    h = hashlib.sha1(f"{robot.name}|{robot.tip_frame}|{robot.payload_law!r}".encode())
    for a in (
        dynamic_parameters(m),
        robot.viscous,
        robot.coulomb,
        robot.effort_limit,
        robot.velocity_limit,
        m.lowerPositionLimit,
        m.upperPositionLimit,
    ):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


def _arm_setup(robot, seed, payload_bound, at_least):
    """:func:`arm_setup` without its cache."""
    from arc_pin.control.defaults import SCARA_M11, gain_inertia
    from arc_pin.errors import InfeasibleError
    from arc_pin.parameters import make_parameter_space
    from arc_pin.trajectories import exciting_trajectory

    if payload_bound is not None:
        ladder: tuple[float, ...] = (float(payload_bound),)
    else:
        cap = max(moving_mass(robot), PAYLOAD_LADDER[-1])
        ladder = tuple(m for m in PAYLOAD_LADDER if at_least <= m <= cap) or (
            float(max(at_least, PAYLOAD_LADDER[-1])),
        )
    err, fallback = None, None
    for m in ladder:
        space = make_parameter_space(robot, "payload", lower=0.0, upper=m, nominal=0.0)
        try:
            traj = exciting_trajectory(robot, space=space, seed=seed)
        except InfeasibleError as exc:
            err = exc
            continue
        if payload_bound is not None:
            return traj, m
        gi = gain_inertia(robot, traj, space, rate=160.0 / SCARA_M11, kp=40.0)
        fallback = (traj, m)
        if np.all(gi.stiffness >= 0.95 * gi.stiffness_needed):
            return traj, m
    if fallback is not None:
        return fallback
    raise InfeasibleError(
        f"{robot.name} cannot carry even {ladder[-1]} kg along an exciting trajectory: {err}"
    )  # noqa: E501


def arm_trajectory(robot, seed: int = 0):
    """The exciting multi-sine of :func:`run` (:func:`arm_setup`'s trajectory)."""
    return arm_setup(robot, seed)[0]


def run(
    robot="panda",
    controller: str = "DCARC",
    uncertain: str = "payload",
    t_final: float = 10.0,
    payload_mass: float | None = None,
    out_dir: Path | None = None,
    progress: bool = True,
    *,
    payload_bound: float | None = None,
    force: bool = False,
    control_dt: float = 1e-3,
    seed: int = 0,
    **gains,
) -> Report:
    """Simulate ``controller`` on ``robot`` carrying an unknown payload; the report has a verdict.

    Args:
        robot: a bundled / example-robot-data name, a URDF path, or a :class:`~arc_pin.robots.Robot`
            (then taken as the payload-free nominal model).
        controller: preset name (:data:`~arc_pin.control.presets.PRESET_NAMES`).
        uncertain: ``"payload"`` or ``"links"`` (or any name of
            :func:`~arc_pin.parameters.make_parameter_space`).
        t_final: horizon [s].
        payload_mass: true payload [kg] of the plant (default: min(2 kg, m̄/2)).
        out_dir: if given, the tracking-error and torque figures are written there.
        progress: print a progress line.
        payload_bound: m̄ [kg], the upper payload bound (default: from :func:`arm_setup`).
        force: run even if the feasibility check fails.
        control_dt: control period [s].
        seed: seed of the exciting trajectory.
        **gains: gain overrides passed to ``make_controller``.

    Returns:
        a :class:`~arc_pin.experiments.report.Report` with the indexes, ``payload_final``,
        ``verdict`` (``{"ok", "reasons", "checks"}``) and the Result under ``results[controller]``
        (absent if the run diverged).
    """
    from arc_pin.control.presets import PARTS, make_controller
    from arc_pin.errors import DivergenceError
    from arc_pin.parameters import make_parameter_space
    from arc_pin.robots import Robot, load_robot
    from arc_pin.simulation import simulate
    from arc_pin.verdict import diverged, judge

    wall = time.perf_counter()
    nominal = robot if isinstance(robot, Robot) else load_robot(robot)
    traj, bound = arm_setup(nominal, seed=seed, payload_bound=payload_bound, at_least=payload_mass or 0.0)
    if payload_mass is None:
        payload_mass = min(2.0, 0.5 * bound)
    plant = nominal.with_payload_mass(payload_mass) if payload_mass else nominal
    n_sub = physics_substeps(nominal, traj(0.0)[0], control_dt)
    box = {"lower": 0.0, "upper": bound, "nominal": 0.0} if uncertain == "payload" else {}
    space = make_parameter_space(nominal, uncertain, **box)
    ctrl = make_controller(controller, nominal, traj, space, control_dt=control_dt, force=force, **gains)
    if progress:
        print(
            f"run: {controller} on {nominal.name} (nv={nominal.nv}), uncertain={uncertain} (p={ctrl.p}), "
            f"true payload {payload_mass} kg in [0, {bound}] kg, {t_final} s ...",
            flush=True,
        )
    data = {
        "robot": nominal.name,
        "nv": nominal.nv,
        "controller": controller,
        "uncertain": uncertain,
        "t_final": t_final,
        "payload_true": payload_mass,
        "payload_bound": bound,
        "trajectory": {k: v for k, v in traj.info.items() if k != "payload_box"},
        "physics_substeps": n_sub,
        "notes": _bound_notes(nominal, bound, payload_bound) + _load_notes(traj),
    }
    head = (
        f"{controller} on {nominal.name} ({nominal.nv} joints), uncertain = {uncertain}, "
        f"true payload {payload_mass} kg in [0, {bound}] kg, Tf = {t_final} s"
    )
    try:
        res = simulate(plant, ctrl, t_final, control_dt=control_dt, physics_dt=control_dt / n_sub)
    except DivergenceError as exc:
        v = diverged(exc.t, str(exc))
        data["verdict"] = v.to_dict()
        data["wall_s"] = time.perf_counter() - wall
        return Report(name=NAME, text=head + "\n  FAILED: " + "; ".join(v.reasons), data=data, results={})
    lines = [head, *[f"  note: {n}" for n in data["notes"]]]
    lines += _index_lines(res, t_final, data)
    if ctrl.p:
        th = res.theta_hat[-1]
        if uncertain == "payload":
            data["payload_final"] = float(th[0])
            lines.append(
                f"  payload estimate: {res.theta_hat[0, 0]:.3f} kg -> {th[0]:.3f} kg at Tf "
                f"(true {payload_mass} kg)"
            )
        else:
            total = float(np.sum(th[[i for i, n in enumerate(space.names) if n.endswith(".m")]]))
            data["mass_sum_final"] = total
            lines.append(f"  sum of estimated link masses at Tf: {total:.3f} kg")
        data["theta_final"] = th.tolist()
    adapts = ctrl.p and PARTS[controller]["adaptation"] != "off" and "adaptation" not in gains
    v = judge(
        res,
        joint_names=nominal.joint_names,
        lower=space.lower if adapts else None,
        upper=space.upper if adapts else None,
        effort_limit=nominal.effort_limit,
    )
    data["verdict"] = v.to_dict()
    lines.append("  verdict: ok" if v.ok else "  verdict: FAILED: " + "; ".join(v.reasons))
    data["wall_s"] = time.perf_counter() - wall
    figures = []
    if out_dir is not None:
        from arc_pin.plots.chapter7 import errors_and_torques

        out_dir = Path(out_dir)
        figures = errors_and_torques(
            res,
            out_dir / f"{controller}_{nominal.name}_errors.png",
            out_dir / f"{controller}_{nominal.name}_torques.png",
            name=controller,
        )
    return Report(
        name=NAME, text="\n".join(lines), data=data, figures=figures, results={controller: res}, robot=plant
    )


def _bound_notes(robot, bound: float, given: float | None) -> list[str]:
    """What the payload bound rests on: joints without an effort limit, and the moving-mass cap."""
    from arc_pin.robots.feasibility import given_limit

    lim = given_limit(robot.effort_limit)
    notes = []
    if np.any(np.isnan(lim)):
        names = ", ".join(n for n, x in zip(robot.joint_names, lim, strict=True) if np.isnan(x))
        notes.append(
            f"effort limit not given (0 or missing in the URDF) for {names}: not checked; "
            "give limits (or --payload-bound) to size the payload box"
        )
    mass = moving_mass(robot)
    if (
        given is None
        and mass < PAYLOAD_LADDER[0]
        and bound == max(m for m in PAYLOAD_LADDER if m <= max(mass, PAYLOAD_LADDER[-1]))
    ):
        notes.append(
            f"payload bound {bound:g} kg: bounds above the arm's moving mass ({mass:.3g} kg) not tried"
        )
    return notes


def _load_notes(traj) -> list[str]:
    """A note when the trajectory loads no joint to :data:`EFFORT_MIN` of its effort limit."""
    use = np.asarray(traj.info.get("effort_use", []), dtype=float) if hasattr(traj, "info") else np.array([])
    use = use[np.isfinite(use)]
    if use.size == 0 or use.max() >= EFFORT_MIN:
        return []
    return [
        f"the trajectory loads its most loaded joint to {use.max():.2f} of its effort limit (below "
        f"{EFFORT_MIN:g}): the URDF's effort limits are generous for this arm at its payload bound, so "
        "the run does not test the feedback against them"
    ]


def _index_lines(res, t_final: float, data: dict) -> list[str]:
    """The §7.4.1 indexes into ``data`` and as two text lines."""
    from arc_pin.metrics import tracking_indexes

    ix = tracking_indexes(res, t_final_window=min(3.0, 0.3 * t_final))
    for k in ("eM", "eF", "Lef", "L2e", "cu"):
        data[k] = float(ix[k])
    data["Lu"] = [float(x) for x in np.atleast_1d(ix["Lu"])]
    data["e_max_per_joint"] = np.abs(res.q - res.qd).max(axis=0).tolist()
    return [
        f"  eM = {ix['eM']:.5f} rad, eF = {ix['eF']:.5f} rad, L[ef] = {ix['Lef']:.5f} rad, "
        f"L2[e] = {ix['L2e']:.5f} rad, cu = {ix['cu']:.3f}",
        "  L[u] = " + ", ".join(f"{x:.2f}" for x in data["Lu"]) + " N·m",
    ]
