r"""The one sampled-data closed loop of arc_pin: :func:`simulate` (chapter 7, Part I, chapter 8).

At the control instants :math:`t_k = t_0 + k\,\Delta T` (``control_dt``, 1 ms in §7.3):

.. code-block:: text

    y_k = sensor(plant.measure())        the controller sees the measured outputs
    u_k = controller.step(t_k, y_k)      held on [t_k, t_k+1) (zero-order hold)
    plant.step(t_k + j h, sat(u_k), h)   j = 0..n-1, h = control_dt / n = physics_dt

with any :class:`~arc_pin.protocols.Plant` (the free arm
:class:`~arc_pin.simulation.plants.pinocchio.PinocchioPlant`, built from a
:class:`~arc_pin.robots.Robot`; a Part I
:class:`~arc_pin.simulation.plants.statespace.StateSpacePlant`; the chapter-8 contact plants; a
MuJoCo plant) and any :class:`~arc_pin.protocols.Controller`. Every sample is recorded into one
:class:`~arc_pin.simulation.result.Result`; a divergence guard stops the run with
:class:`~arc_pin.errors.DivergenceError` naming the time and the signal; progress is a tqdm bar.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from arc_pin.errors import DivergenceError, NonFiniteError, ShapeError, SimulationError, TimingError
from arc_pin.progress import bar
from arc_pin.protocols import Controller, Measurement, Plant
from arc_pin.simulation.plants.pinocchio import PinocchioPlant
from arc_pin.simulation.records import CONTROLLER, PLANT, Recorder
from arc_pin.simulation.result import Result
from arc_pin.simulation.sensors import Sensor
from arc_pin.trajectories import as_trajectory

__all__ = ["simulate", "substeps", "progress_bar", "DIVERGENCE_LIMIT"]

#: Default divergence guard: a state, input or signal entry above this bound stops the run.
DIVERGENCE_LIMIT = 1e10
#: bound [bytes] on the joint reference evaluated for the whole horizon in one pass
GRID_LIMIT_BYTES = 64 << 20
#: Relative tolerance on "integer" ratios (control_dt/physics_dt, t_final/control_dt); the loop then
#: uses exactly control_dt / n, so a ratio off by rounding does not change the step.
_REL_TOL = 1e-6
#: simulate's options that configure the Pinocchio plant built from a Robot (and their defaults)
_ROBOT_OPTIONS = {
    "integrator": "rk4",
    "friction": True,
    "coulomb_smoothing": None,
    "disturbance": None,
    "saturate": True,
}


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
        The integer ratio control_dt / physics_dt (within a relative tolerance of 1e-6).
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


def progress_bar(total: int, desc: str, progress: bool | None = None):
    """The bar of a run of ``total`` steps: :func:`arc_pin.progress.bar` (``None`` when not drawn).

    Args:
        total: number of steps.
        desc: the bar's label.
        progress: True (always), False (never) or None (only when stderr is a terminal).
    """
    return bar(total, desc, progress=progress, unit="step")


def _diverged(name: str, v: np.ndarray, t: float, limit: float) -> None:
    """DivergenceError if ``v`` has a non-finite entry or one with magnitude above ``limit``."""
    m = float(np.abs(v).max(initial=0.0))
    if not (m <= limit):
        what = "non-finite" if not math.isfinite(m) else f"|{name}| = {m:.3g} > {limit:.0e}"
        raise DivergenceError(
            f"simulation diverged at t = {t:.6g} s: signal {name!r} is {what}", t=t, signal=name
        )


def _same_signals(vector: np.ndarray, packed: np.ndarray, pack) -> None:
    """SimulationError unless ``controller.signal_vector()`` is ``controller.signals()`` packed."""
    vector = np.asarray(vector, dtype=float).reshape(-1)
    if vector.shape != packed.shape or not np.array_equal(vector, packed, equal_nan=True):
        raise SimulationError(
            f"controller.signal_vector() must be controller.signals() packed in key order "
            f"({pack.width} values: {list(pack.keys)}); got {vector.shape[0]} values"
        )


class _ArmLaw:
    """Adapter of a controller with ``reset(t0, q, dq)``, ``step(t, q, dq)``, ``theta_hat``, ``state()``.

    The chapter-7 law before it took a :class:`~arc_pin.protocols.Measurement`; its ``signals()``
    are ``theta_hat`` (when it has one) followed by ``state()``.
    """

    def __init__(self, law):
        self.law = law
        self.control_dt = getattr(law, "control_dt", None)
        self._theta = hasattr(law, "theta_hat")
        self._state = getattr(law, "state", None)

    def reset(self, t0: float, y: Measurement) -> None:
        self.law.reset(t0, y.q, y.dq)

    def step(self, t: float, y: Measurement) -> np.ndarray:
        return self.law.step(t, y.q, y.dq)

    def signals(self) -> dict[str, np.ndarray]:
        out = {"theta_hat": np.asarray(self.law.theta_hat, dtype=float).reshape(-1)} if self._theta else {}
        if self._state is not None:
            out.update(self._state())
        return out


def _as_plant(plant, options: dict) -> tuple[Plant, bool]:
    """(the Plant, whether it was built from a Robot); robot options with a Plant are an error."""
    if isinstance(plant, Plant):
        bad = [k for k, d in _ROBOT_OPTIONS.items() if options[k] is not d]
        if bad:
            raise SimulationError(
                f"simulate options {bad} configure the Pinocchio plant built from a Robot; "
                f"{type(plant).__name__} is a ready Plant: pass them to its constructor"
            )
        return plant, False
    if not isinstance(getattr(plant, "model", plant), pin.Model):
        raise SimulationError(
            "simulate expects a Robot, a pinocchio.Model or an arc_pin Plant "
            f"(reset, saturate, step, measure, state, nu), got {type(plant).__name__}"
        )
    return PinocchioPlant(plant, **options), True


def _timing(controller, t_final, control_dt, physics_dt) -> tuple[float, int, int, float]:
    """(control_dt, substeps, number of periods, t_final) after the checks of :func:`simulate`."""
    cdt = getattr(controller, "control_dt", None)
    if control_dt is None:
        control_dt = 1e-3 if cdt is None else cdt
    n_sub = substeps(control_dt, physics_dt)
    control_dt = float(control_dt)
    if cdt is not None and abs(float(cdt) - control_dt) > _REL_TOL * control_dt:
        raise TimingError(
            f"controller.control_dt={cdt!r} s differs from simulate's "
            f"control_dt={control_dt!r} s; the controller integrates its own ODEs "
            "with its control_dt"
        )
    tf = _seconds(t_final)
    if tf is None or tf < 0:
        raise TimingError(f"t_final must be a finite time >= 0 [s], got {t_final!r}")
    n_steps = round(tf / control_dt)
    if abs(n_steps * control_dt - tf) > _REL_TOL * max(tf, control_dt) + 1e-12:
        raise TimingError(f"t_final={t_final!r} s must be a multiple of control_dt={control_dt!r} s")
    return control_dt, n_sub, int(n_steps), tf


def _record_every(m) -> int:
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise SimulationError(f"record_every must be an integer >= 1, got {m!r}")
    return int(m)


def _initial_state(plant, joint_traj, t0, q0, dq0, x0):
    """The ``state0`` given to ``plant.reset``: ``x0``, or ``(q0, dq0)`` defaulting to the reference."""
    if x0 is not None:
        if q0 is not None or dq0 is not None:
            raise SimulationError("pass either x0 (the plant's whole initial state) or q0/dq0, not both")
        return x0
    if q0 is None and dq0 is None and joint_traj is None:
        return None
    qd0, dqd0, _ = joint_traj(t0) if joint_traj is not None else (None, None, None)
    q = qd0 if q0 is None else q0
    if q is None:
        raise SimulationError("dq0 given without q0 and no joint trajectory to start on")
    v = dqd0 if dq0 is None else dq0
    return q, np.zeros(getattr(plant, "nv", plant.nu)) if v is None else v


def simulate(
    plant,
    controller,
    t_final: float,
    *,
    control_dt: float | None = None,
    physics_dt: float | None = None,
    t0: float = 0.0,
    q0=None,
    dq0=None,
    x0=None,
    trajectory=None,
    sensor: Sensor | None = None,
    progress: bool | None = None,
    divergence_limit: float = DIVERGENCE_LIMIT,
    stop_on_divergence: bool = True,
    integrator: str = "rk4",
    friction: bool = True,
    coulomb_smoothing: float | None = None,
    disturbance: Callable | None = None,
    saturate: bool = True,
    record_every: int = 1,
) -> Result:
    r"""Run the sampled-data closed loop and record every (``record_every``-th) control instant.

    At :math:`t_k = t_0 + k\,\Delta T`, k = 0..N-1 with :math:`N = T_f/\Delta T + 1`:

    1. the plant's true outputs are checked (the divergence guard, signal ``"q"``/``"dq"``, or
       ``"x"`` for a state-space plant) and the sensor turns them into the measurement
       :math:`y_k` (at k = 0 ``controller.reset(t_0, y_0)`` is called first);
    2. :math:`u_k` = ``controller.step(t_k, y_k)``, checked (``"u"``) with the controller's
       ``signals()``; the plant applies ``plant.saturate(u_k)``;
    3. the plant is integrated over :math:`[t_k, t_{k+1})` in ``control_dt/physics_dt`` steps with
       the input held (ZOH).

    The controller is also called at the last instant :math:`t_{N-1} = t_0 + T_f` so that the
    records have N samples; that last input is recorded but not applied.

    Args:
        plant: a :class:`~arc_pin.protocols.Plant`, or the **true** robot
            (:class:`~arc_pin.robots.Robot` or ``pin.Model``), wrapped in a
            :class:`~arc_pin.simulation.plants.pinocchio.PinocchioPlant` with ``integrator``,
            ``friction``, ``coulomb_smoothing``, ``disturbance`` and ``saturate``.
        controller: a :class:`~arc_pin.protocols.Controller`, or a chapter-7 law with
            ``reset(t0, q, dq)``, ``step(t, q, dq)``, optional ``theta_hat`` and ``state()``.
        t_final: duration T_f [s], a multiple of ``control_dt``.
        control_dt: control period ΔT [s]; default ``controller.control_dt`` (else 1 ms). A
            controller's own ``control_dt`` that differs is a TimingError.
        physics_dt: plant integration step [s], dividing ``control_dt`` (default ``control_dt``).
        t0: initial time [s].
        q0: initial true position (nq,) [rad] of an arm; default the joint reference at ``t0``
            (zero initial error, §7.4.1).
        dq0: initial true velocity (nv,) [rad/s]; default the reference's (or zero without one).
        x0: the plant's whole initial state as its ``reset`` takes it (a state-space plant's
            :math:`x_0`, a contact plant's ``(q, dq, u_held)``), instead of ``q0``/``dq0``.
        trajectory: the reference; default ``controller.trajectory``. A joint trajectory
            ``t -> (qd, dqd, ddqd)`` is recorded as ``qd, dqd``; a plant with a
            ``record(t, y, reference)`` method records against it what it defines.
        sensor: :class:`~arc_pin.simulation.sensors.Sensor` of the joint encoders (None = ideal).
        progress: a tqdm bar: True, False, or None (only when attached to a terminal).
        divergence_limit: magnitude above which a state, input or signal counts as diverged.
        stop_on_divergence: raise DivergenceError (default) or return the samples recorded before
            the divergence, with ``diverged_at``/``diverged_signal`` set in ``meta``.
        integrator: ``"rk4"``, ``"semi_implicit"`` or ``"euler"`` (Robot only).
        friction: apply the robot's viscous and Coulomb friction (Robot only).
        coulomb_smoothing: None (exact sign) or the tanh velocity scale [rad/s] (Robot only).
        disturbance: callable ``(t, q, dq) -> (nv,)`` [N·m] added to the torque (Robot only).
        saturate: clip the torque at the robot's effort limits (Robot only).
        record_every: record the instants k = 0, m, 2m, ... only (m = ``record_every``; the
            controller, the plant and the divergence guard still run every period), so a long run fits
            in bounded memory: records above
            :data:`~arc_pin.simulation.records.RECORD_LIMIT_BYTES` (2 GiB) are refused at the first
            sample with a :class:`~arc_pin.errors.SimulationError` suggesting ``record_every``.

    Returns:
        A :class:`~arc_pin.simulation.result.Result`.

    Raises:
        TimingError: a bad period, step or horizon.
        DivergenceError: a non-finite or huge state, input or signal (``.t`` [s], ``.signal``), or
            the controller raised :class:`~arc_pin.errors.NonFiniteError` (signal ``"u"``).
        SimulationError, ShapeError: bad plant, controller, trajectory, sensor or initial state.
    """
    wall0 = time.perf_counter()
    options = {
        "integrator": integrator,
        "friction": friction,
        "coulomb_smoothing": coulomb_smoothing,
        "disturbance": disturbance,
        "saturate": saturate,
    }
    true_robot = plant
    plant, from_robot = _as_plant(plant, options)
    law = controller if hasattr(controller, "signals") else _ArmLaw(controller)
    if not isinstance(law, Controller):
        raise SimulationError(
            f"controller must have control_dt, reset, step and signals; got {type(controller).__name__}"
        )
    control_dt, n_sub, n_steps, t_final = _timing(controller, t_final, control_dt, physics_dt)
    h = control_dt / n_sub
    t0 = float(t0)

    traj = trajectory if trajectory is not None else getattr(controller, "trajectory", None)
    recorder = getattr(plant, "record", None)
    joint_traj = None
    if recorder is None and traj is not None:
        nv = getattr(plant, "nv", plant.nu)
        joint_traj = as_trajectory(traj, nv)
        nq = getattr(plant, "nq", nv)
        if joint_traj.nq != nq:
            raise ShapeError(f"trajectory has nq={joint_traj.nq}, the plant has nq={nq}")
    if from_robot and joint_traj is None:
        raise SimulationError("no desired trajectory: pass trajectory= or give the controller a .trajectory")
    plant.reset(t0, _initial_state(plant, joint_traj, t0, q0, dq0, x0))
    sensor = Sensor.ideal() if sensor is None else sensor
    if not isinstance(sensor, Sensor):
        raise SimulationError(f"sensor must be an arc_pin Sensor or None, got {type(sensor).__name__}")

    N = n_steps + 1
    every = _record_every(record_every)
    rec = Recorder((N - 1) // every + 1, every)  # the records are allocated (and bounded) at k = 0
    grid = _grid(joint_traj, t0, N, control_dt)
    pre = getattr(controller, "precompute", None)
    if grid is not None and callable(pre) and traj is getattr(controller, "trajectory", None):
        grid = (*grid, lambda: pre(t0 + t_final, grid[:3]))  # after the controller's reset at t0
    name = getattr(controller, "name", type(controller).__name__)
    bar = progress_bar(N, f"simulate {name}", progress)
    diverged = None
    try:
        _run(
            plant,
            law,
            sensor,
            recorder,
            (joint_traj, grid),
            traj,
            (t0, N),
            n_sub,
            h,
            control_dt,
            divergence_limit,
            rec,
            bar,
        )
    except DivergenceError as exc:
        if stop_on_divergence or rec.k == 0:
            raise
        diverged = exc
    finally:
        if bar is not None:
            bar.close()
    meta = _meta(true_robot if from_robot else plant, controller, plant, sensor, from_robot)
    meta.update(t_final=t_final, control_dt=control_dt, physics_dt=float(h), substeps=n_sub)
    if every != 1:
        meta["record_every"] = every
    if diverged is not None:
        meta.update(diverged_at=diverged.t, diverged_signal=diverged.signal)
    result = _result(t0 + np.arange(rec.k) * every * control_dt, rec, meta)
    result.meta["wall_time_s"] = time.perf_counter() - wall0
    return result


def _result(T: np.ndarray, rec: Recorder, meta: dict) -> Result:
    """The :class:`Result` of the ``rec.k`` samples recorded (the named rows as fields, the rest internal)."""
    n_done = rec.k
    rows = rec.stacked(n_done)
    u, u_cmd = rows.pop("u"), rows.pop("u_cmd")
    meta.update(n_samples=n_done, n_saturated_samples=int(np.any(u != u_cmd, axis=1).sum()) if u.size else 0)
    q = rows.pop("q")
    dq = rows.pop("dq", np.zeros((n_done, 0)))
    return Result(
        t=T[:n_done],
        q=q,
        dq=dq,
        q_meas=rows.pop("q_meas"),
        dq_meas=rows.pop("dq_meas", np.zeros((n_done, 0))),
        qd=rows.pop("qd", np.full_like(q, np.nan)),
        dqd=rows.pop("dqd", np.full_like(dq, np.nan)),
        u=u,
        u_cmd=u_cmd,
        theta_hat=rows.pop("theta_hat", np.zeros((n_done, 0))).reshape(n_done, -1),
        force=rows.pop("force", None),
        internal={k[1:]: v for k, v in rows.items()},
        meta=meta,
    )


def _meta(source, controller, plant, sensor, from_robot: bool) -> dict:
    """What was simulated: the robot (or plant), the controller, the sensor and the plant's settings."""
    meta: dict = {}
    if from_robot:
        meta["robot"] = getattr(source, "name", type(source).__name__)
        meta["urdf_path"] = str(getattr(source, "urdf_path", "") or "")
    else:
        meta["plant"] = type(plant).__name__
    meta["controller"] = getattr(controller, "name", type(controller).__name__)
    meta["sensor"] = sensor.describe()
    for k, v in getattr(plant, "describe", dict)().items():
        meta.setdefault(k, v)
    return meta


def _grid(joint_traj, t0: float, N: int, control_dt: float):
    """The joint reference on the whole control grid ``(qd, dqd, ddqd)`` (N, n) in one pass, or None.

    None without a joint trajectory, or when the grid would take more than ``GRID_LIMIT_BYTES``
    (then the loop evaluates the trajectory once per recorded period instead).
    """
    if joint_traj is None or 24 * N * joint_traj.nv > GRID_LIMIT_BYTES:
        return None
    return tuple(joint_traj.sample(t0 + np.arange(N) * control_dt))  # = the loop's t_k, bit for bit


def _run(
    plant, law, sensor, recorder, reference_grid, reference, times, n_sub, h, control_dt, limit, rec, bar
) -> None:
    """The loop body of :func:`simulate` (records into ``rec``; ``rec.k`` = samples recorded)."""
    t0, N = times
    joint_traj, grid = reference_grid
    every = rec.every
    nu = plant.nu
    ideal = sensor.is_ideal
    measure, step, sat, signals, plant_step = plant.measure, law.step, plant.saturate, law.signals, plant.step
    vector = getattr(law, "signal_vector", None)  # signals() packed, without the dict (optional)
    lim2 = limit * limit
    for k in range(N):
        t = t0 + float(k) * control_dt  # = t0 + np.arange(N)[k] * control_dt, bit for bit
        y = measure()
        q, dq = y.q, y.dq
        # the guard: cheap test first (q·q + v·v <= L² implies every |x_i| <= L; NaN fails it); the
        # array method .dot costs about half of @ (NumPy's matmul dispatch) on these short vectors
        if not (float(q.dot(q)) + (0.0 if dq is None else float(dq.dot(dq))) <= lim2):
            _diverged("x" if dq is None else "q", q, t, limit)
            if dq is not None:
                _diverged("dq", dq, t, limit)
        if not ideal:
            if dq is None:
                raise SimulationError("a Sensor models joint encoders; this plant measures no (q, dq)")
            qm, vm = sensor.reset(q, dq, control_dt) if k == 0 else sensor.measure(q, dq)
            y = Measurement(qm, vm, y.force)
        if k == 0:
            law.reset(t, y)
            if grid is not None and len(grid) == 4:
                grid[3]()  # the controller's desired-trajectory cache, from the same grid
        try:
            u_cmd = np.asarray(step(t, y), dtype=float)
        except NonFiniteError as exc:  # the law itself became undefined (e.g. a singular gain)
            raise DivergenceError(f"controller failed at t = {t:.6g} s: {exc}", t=t, signal="u") from exc
        if u_cmd.shape != (nu,):
            u_cmd = u_cmd.reshape(-1)
            if u_cmd.shape != (nu,):
                raise ShapeError(f"controller.step must return shape ({nu},), got {u_cmd.shape}")
        if not (float(u_cmd.dot(u_cmd)) <= lim2):
            _diverged("u", u_cmd, t, limit)
        u = sat(u_cmd)
        if k == 0:
            sig = signals()
            sig_pack, sig_rows = rec.add(CONTROLLER, sig)
            packed = sig_pack.vector(sig, t)
            if vector is not None:
                _same_signals(vector(), packed, sig_pack)
        elif vector is None:
            sig = signals()
            packed = sig_pack.vector(sig, t)
        else:
            packed = vector()
            if type(packed) is not np.ndarray or packed.shape != sig_pack.shape:
                packed = np.asarray(packed, dtype=float).reshape(-1)  # a list, or the wrong size
                if packed.shape != sig_pack.shape:
                    _same_signals(packed, np.zeros(sig_pack.width), sig_pack)
        # the same guard on the signals, packed into one vector: its sum of squares, then entry by entry
        if not (float(packed.dot(packed)) <= lim2):
            for key, val in signals().items():
                _diverged(key, np.asarray(val, dtype=float), t, limit)
            _diverged("controller.signal_vector()", packed, t, limit)
        if k % every == 0:  # a recorded instant
            i = k // every  # the record index
            if k == 0:  # the rows, bound once; dq and force are there or not for the whole run
                own = {"q": q, "q_meas": y.q, "u": u, "u_cmd": u_cmd}
                if dq is not None:
                    own["dq"], own["dq_meas"] = dq, y.dq
                if y.force is not None:
                    own["force"] = y.force
                r_q, r_qm, r_u, r_uc, *r_more = rec.add_rows(own)
                r_v = (r_more[0], r_more[1]) if dq is not None else None
                r_f = r_more[-1] if y.force is not None else None
                if grid is not None:  # the reference's records are the grid's rows, copied once
                    r_qd, r_dqd = rec.add_rows({"qd": grid[0][0], "dqd": grid[1][0]})
                    r_qd[:] = grid[0][::every]
                    r_dqd[:] = grid[1][::every]
                elif joint_traj is not None:
                    qd, dqd, _ = joint_traj(t)
                    r_qd, r_dqd = rec.add_rows({"qd": qd, "dqd": dqd})
            r_q[i] = q
            r_qm[i] = y.q
            r_u[i] = u
            r_uc[i] = u_cmd
            if r_v is not None:
                r_v[0][i] = dq
                r_v[1][i] = y.dq
            if (r_f is None) != (y.force is None):
                raise SimulationError(f"the plant's measurement changed its force entry at t = {t} s")
            if r_f is not None:
                r_f[i] = y.force
            if grid is None and joint_traj is not None:
                qd, dqd, _ = joint_traj(t)
                r_qd[i] = qd
                r_dqd[i] = dqd
            if recorder is not None:
                extra = recorder(t, y, reference)
                if k == 0:
                    plant_pack, plant_rows = rec.add(PLANT, extra)
                plant_pack.check_keys(extra, t)
                plant_rows[i] = plant_pack.vector(extra, t)
            if vector is None:
                sig_pack.check_keys(sig, t)
            sig_rows[i] = packed
            rec.k = i + 1
        if k == N - 1:
            break
        for j in range(n_sub):
            plant_step(t + j * h, u, h)
        if bar is not None and (k & 255) == 255:
            bar.update(256)
