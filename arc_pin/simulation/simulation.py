r"""Sampled-data closed-loop simulation, as the chapter-7 experiment was run.

The controller runs at the control instants :math:`t_k = k\,\Delta T` (``control_dt``, 1 ms in
§7.3) on the *measured* state (:class:`~arc_pin.simulation.sensors.Sensor`); its torque is held
constant (zero-order hold) on :math:`[t_k, t_{k+1})` while the *true* plant
(:class:`~arc_pin.simulation.plant.Plant`: ABA of the true robot, friction, disturbance,
saturation) is integrated with ``physics_dt``, which must divide ``control_dt`` exactly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from arc_pin.errors import DivergenceError, ShapeError, SimulationError, TimingError
from arc_pin.simulation.plant import Plant
from arc_pin.simulation.result import Result
from arc_pin.simulation.sensors import Sensor
from arc_pin.trajectories import as_trajectory

__all__ = ["simulate", "DIVERGENCE_LIMIT", "substeps"]

#: Any |state| above this bound is treated as a divergence (DivergenceError).
DIVERGENCE_LIMIT = 1e10
_LIMIT2 = DIVERGENCE_LIMIT**2
#: Relative tolerance on "integer" ratios (control_dt/physics_dt, t_final/control_dt); the loop then
#: uses exactly control_dt / n, so a ratio off by rounding does not change the step.
_REL_TOL = 1e-6


def _seconds(x) -> float | None:
    """``float(x)`` if x is a finite real number, else None."""
    if isinstance(x, (bool, np.bool_)):
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def substeps(control_dt: float, physics_dt: float | None) -> int:
    """Number of physics steps per control period; TimingError unless physics_dt divides control_dt.

    Args:
        control_dt: control period ΔT [s] (> 0).
        physics_dt: integration step [s] (> 0, ≤ control_dt) or None (= control_dt).

    Returns:
        The integer ratio control_dt / physics_dt (within a relative tolerance of 1e-9).
    """
    cdt = _seconds(control_dt)
    if cdt is None or cdt <= 0:
        raise TimingError(f"control_dt must be a positive finite time [s], got {control_dt!r}")
    if physics_dt is None:
        return 1
    pdt = _seconds(physics_dt)
    if pdt is None or pdt <= 0:
        raise TimingError(f"physics_dt must be a positive finite time [s], got {physics_dt!r}")
    ratio = cdt / pdt
    n = round(ratio)
    if n < 1 or abs(ratio - n) > _REL_TOL * max(ratio, 1.0):
        raise TimingError(
            f"physics_dt={physics_dt!r} s must divide control_dt={control_dt!r} s exactly "
            f"(ratio {ratio!r} is not an integer >= 1)"
        )
    return int(n)


def _vector(x, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (n,):
        raise ShapeError(f"{name}: expected shape ({n},), got {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        raise SimulationError(f"{name} must be finite, got {a}")
    return a


def _guard(q: np.ndarray, v: np.ndarray, t: float) -> None:
    """DivergenceError if q or v has a non-finite entry or an entry with |x| > DIVERGENCE_LIMIT."""
    # cheap test first: q·q + v·v <= L² implies every |x_i| <= L; NaN/inf fail the comparison
    if float(q @ q) + float(v @ v) <= _LIMIT2:
        return
    for name, x in (("q", q), ("dq", v)):
        m = float(np.abs(x).max(initial=0.0))
        if not (m <= DIVERGENCE_LIMIT):
            what = "non-finite" if not np.isfinite(m) else f"|{name}| = {m:.3g} > {DIVERGENCE_LIMIT:.0e}"
            raise DivergenceError(
                f"simulation diverged at t = {t:.6g} s: signal {name!r} is {what}", t=float(t), signal=name
            )


def simulate(
    plant_robot,
    controller,
    t_final: float,
    *,
    control_dt: float = 1e-3,
    physics_dt: float | None = None,
    integrator: str = "rk4",
    q0=None,
    dq0=None,
    trajectory=None,
    friction: bool = True,
    coulomb_smoothing: float | None = None,
    disturbance: Callable | None = None,
    sensor: Sensor | None = None,
    saturate: bool = True,
    progress: bool = False,
) -> Result:
    r"""Run the sampled-data closed loop and record every control instant.

    At :math:`t_k = k\,\Delta T`, k = 0..N-1 with :math:`N = T_f/\Delta T + 1`:

    1. the sensor samples the true state: :math:`(q_m, \dot q_m)_k`;
    2. the controller computes :math:`u_k` = ``controller.step(t_k, q_m, dq_m)`` (non-finite →
       DivergenceError naming ``"u"``); the plant applies :math:`\mathrm{sat}(u_k)`;
    3. the plant is integrated over :math:`[t_k, t_{k+1})` with ``control_dt/physics_dt`` steps of
       ``integrator`` and the torque held (ZOH); a non-finite state or :math:`|x| > 10^{10}` raises
       DivergenceError with the time and the signal (``"q"`` or ``"dq"``).

    The controller is also called at the last instant :math:`t_{N-1} = T_f` so that the
    records have N samples; that last torque is recorded but not applied.

    Args:
        plant_robot: the **true** robot (:class:`~arc_pin.robot.Robot` or ``pin.Model``).
        controller: object with ``reset(t0, q, dq)``, ``step(t, q, dq) -> (nv,)``, optional
            ``theta_hat`` (p,), ``state() -> dict``, ``trajectory``, ``control_dt``.
        t_final: duration T_f [s], a multiple of ``control_dt``.
        control_dt: control period ΔT [s] (1 ms in §7.3).
        physics_dt: plant integration step [s], dividing ``control_dt`` (default ``control_dt``).
        integrator: ``"rk4"``, ``"semi_implicit"`` or ``"euler"``.
        q0: initial true position (nq,) [rad]; default ``qd(0)`` (zero initial error, §7.4.1).
        dq0: initial true velocity (nv,) [rad/s]; default ``dqd(0)``.
        trajectory: desired trajectory recorded as ``qd, dqd``; default ``controller.trajectory``.
        friction: apply the robot's viscous and Coulomb friction.
        coulomb_smoothing: None (exact sign) or the tanh velocity scale [rad/s].
        disturbance: callable ``(t, q, dq) -> (nv,)`` [N·m] added to the plant torque.
        sensor: :class:`Sensor` (None = :meth:`Sensor.ideal`).
        saturate: clip the torque at the robot's effort limits.
        progress: show a tqdm progress bar.

    Returns:
        A :class:`~arc_pin.simulation.result.Result`.
    """
    wall0 = time.perf_counter()
    n_sub = substeps(control_dt, physics_dt)
    control_dt = float(control_dt)
    h = control_dt / n_sub
    tf = _seconds(t_final)
    if tf is None or tf < 0:
        raise TimingError(f"t_final must be a finite time >= 0 [s], got {t_final!r}")
    t_final = tf
    n_steps = round(t_final / control_dt)
    if abs(n_steps * control_dt - t_final) > _REL_TOL * max(t_final, control_dt) + 1e-12:
        raise TimingError(f"t_final={t_final!r} s must be a multiple of control_dt={control_dt!r} s")
    cdt = getattr(controller, "control_dt", None)
    if cdt is not None and abs(float(cdt) - control_dt) > _REL_TOL * control_dt:
        raise TimingError(
            f"controller.control_dt={cdt!r} s differs from simulate's "
            f"control_dt={control_dt!r} s; the controller integrates its own ODEs "
            "with its control_dt"
        )

    plant = Plant(
        plant_robot,
        friction=friction,
        coulomb_smoothing=coulomb_smoothing,
        disturbance=disturbance,
        saturate=saturate,
        integrator=integrator,
    )
    nq, nv = plant.nq, plant.nv
    traj = trajectory if trajectory is not None else getattr(controller, "trajectory", None)
    if traj is None:
        raise SimulationError("no desired trajectory: pass trajectory= or give the controller a .trajectory")
    traj = as_trajectory(traj, nv)
    if traj.nq != nq:
        raise ShapeError(f"trajectory has nq={traj.nq}, the plant robot has nq={nq}")
    qd0, dqd0, _ = traj(0.0)
    q = _vector(qd0 if q0 is None else q0, nq, "q0")
    v = _vector(dqd0 if dq0 is None else dq0, nv, "dq0")
    if nq != nv:  # normalize e.g. quaternions/unit complex numbers
        q = pin.normalize(plant.model, q)
    sensor = Sensor.ideal() if sensor is None else sensor
    if not isinstance(sensor, Sensor):
        raise SimulationError(f"sensor must be an arc_pin Sensor or None, got {type(sensor).__name__}")

    N = n_steps + 1
    T = np.arange(N) * control_dt
    Q, V = np.empty((N, nq)), np.empty((N, nv))
    QM, VM = np.empty((N, nq)), np.empty((N, nv))
    QD, VD = np.empty((N, nq)), np.empty((N, nv))
    U, UC = np.empty((N, nv)), np.empty((N, nv))

    qm, vm = sensor.reset(q, v, control_dt)
    controller.reset(0.0, qm.copy(), vm.copy())
    has_theta = hasattr(controller, "theta_hat")
    state_fn = getattr(controller, "state", None)
    TH = None
    internal: dict[str, np.ndarray] = {}
    step, measure, sat, traj_call = controller.step, sensor.measure, plant.saturate, traj.__call__
    plant_step = plant.step
    ideal = sensor.is_ideal

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=N,
            desc=f"simulate {getattr(controller, 'name', type(controller).__name__)}",
            unit="step",
            mininterval=0.5,
            leave=False,
        )
    n_sat = 0
    try:
        for k in range(N):
            t = T[k]
            if k:
                if ideal:
                    qm, vm = q, v
                else:
                    qm, vm = measure(q, v)
            u_cmd = np.asarray(step(t, qm.copy() if ideal else qm, vm.copy() if ideal else vm), dtype=float)
            if u_cmd.shape != (nv,):
                u_cmd = u_cmd.reshape(-1)
                if u_cmd.shape != (nv,):
                    raise ShapeError(f"controller.step must return shape ({nv},) [N·m], got {u_cmd.shape}")
            if not math.isfinite(u_cmd.sum()) and not np.all(np.isfinite(u_cmd)):
                raise DivergenceError(
                    f"simulation diverged at t = {t:.6g} s: controller torque 'u' is non-finite ({u_cmd})",
                    t=float(t),
                    signal="u",
                )
            u = sat(u_cmd)
            Q[k], V[k], QM[k], VM[k], U[k], UC[k] = q, v, qm, vm, u, u_cmd
            if u is not u_cmd and np.any(u != u_cmd):
                n_sat += 1
            QD[k], VD[k], _ = traj_call(t)
            if has_theta:
                th = np.asarray(controller.theta_hat, dtype=float).reshape(-1)
                if TH is None:
                    TH = np.empty((N, th.size))
                TH[k] = th
            if state_fn is not None:
                st = state_fn()
                if k == 0:
                    internal = {
                        str(name): np.empty((N, *np.shape(val)), dtype=float) for name, val in st.items()
                    }
                elif len(st) != len(internal):
                    raise SimulationError(
                        f"controller.state() changed its keys at t = {t} s: "
                        f"{sorted(st)} vs {sorted(internal)}"
                    )
                for name, val in st.items():
                    internal[name][k] = val
            if k == n_steps:
                break
            tk = t
            for _ in range(n_sub):
                q, v = plant_step(tk, q, v, u, h)
                tk += h
            t1 = T[k + 1]
            _guard(q, v, t1)
            if bar is not None and (k & 255) == 255:
                bar.update(256)
    finally:
        if bar is not None:
            bar.close()

    meta = {
        "robot": getattr(plant_robot, "name", type(plant_robot).__name__),
        "urdf_path": str(getattr(plant_robot, "urdf_path", "") or ""),
        "controller": getattr(controller, "name", type(controller).__name__),
        "t_final": float(t_final),
        "control_dt": float(control_dt),
        "physics_dt": float(h),
        "substeps": n_sub,
        "integrator": integrator,
        "friction": bool(friction),
        "coulomb_smoothing": coulomb_smoothing,
        "saturate": bool(saturate),
        "disturbance": disturbance is not None,
        "sensor": sensor.describe(),
        "n_samples": N,
        "n_saturated_samples": int(n_sat),
        "wall_time_s": time.perf_counter() - wall0,
    }
    return Result(
        t=T,
        q=Q,
        dq=V,
        q_meas=QM,
        dq_meas=VM,
        qd=QD,
        dqd=VD,
        u=U,
        theta_hat=TH if TH is not None else np.zeros((N, 0)),
        internal=internal,
        meta=meta,
        u_cmd=UC,
    )
