r"""One run of a sweep: :func:`run` builds robot, perturbed plant and controller, simulates, measures.

``run(spec)`` is a pure function of the :class:`~arc_pin.sweeps.spec.RunSpec`: the sensor noise and
the disturbance phases are seeded by ``spec.seed``, nothing else is random. It returns the run's
summary (JSON data: the spec, the §7.4.1 indexes of :func:`arc_pin.metrics.tracking_indexes` as
Table 7.1 reports them, the final payload estimate and adapted gains, the status) and its arrays
(``t``, ``e = q − q_d`` [rad], ``u`` [N·m], ``theta_hat``, every ``keep_every``-th sample).

A run that diverges (:class:`~arc_pin.errors.DivergenceError`) or whose controller refuses the set-up
(:class:`~arc_pin.errors.InfeasibleError`, :class:`~arc_pin.errors.GainError`, ...) is a result too:
its summary has ``status`` ``"diverged"`` or ``"error"`` and the message, and no indexes, so a
rerun does not try it again.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from arc_pin.errors import ArcPinError, DivergenceError, SweepSpecError
from arc_pin.sweeps.spec import RunSpec

__all__ = ["run", "INDEX_KEYS", "disturbance"]

#: the indexes every summary has (Table 7.1's columns)
INDEX_KEYS = ("eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu")


def disturbance(amplitude: float, hz: float, nv: int, seed: int):
    r"""The disturbance :math:`d_j(t) = d_A \sin(2\pi f_d t + \phi_j)` [N·m]; None if d_A = 0.

    The phases :math:`\phi_j \sim U(0, 2\pi)` are drawn from ``default_rng([seed, 1])``.
    """
    if amplitude == 0.0:
        return None
    phase = np.random.default_rng([seed, 1]).uniform(0.0, 2.0 * np.pi, nv)
    w = 2.0 * np.pi * hz

    def d(t, q, dq):
        return amplitude * np.sin(w * t + phase)

    return d


@functools.lru_cache(maxsize=4)
def _nominal(robot: str):
    """The controllers' nominal robot and trajectory of the table-7.1 set-up (built once per process)."""
    from arc_pin.experiments import table_7_1 as T

    if robot != "ucb_nsk_scara":
        raise SweepSpecError(
            f"setup 'table-7.1' runs on robot 'ucb_nsk_scara', got {robot!r}; use setup 'arm'"
        )
    return T.nominal_robot(), T.desired_trajectory()


def _scaled(scale, values) -> np.ndarray:
    return np.asarray(scale, dtype=float) * np.asarray(values, dtype=float)


def _table_7_1(spec: RunSpec):
    """(plant robot, controller, simulate keywords) of the Table 7.1 set-up with ``spec``'s perturbations."""
    from arc_pin.experiments import table_7_1 as T
    from arc_pin.robots import load_robot
    from arc_pin.simulation.sensors import Sensor

    nominal, traj = _nominal(spec.robot)
    mass = T.TRUE_PAYLOAD if spec.payload_kg is None else float(spec.payload_kg)
    plant = T.plant_robot(mass)
    if np.any(np.asarray(spec.friction_scale, dtype=float) != 1.0):
        plant = load_robot(
            spec.robot,
            payload_mass=mass,
            viscous=_scaled(spec.friction_scale, plant.viscous),
            coulomb=_scaled(spec.friction_scale, plant.coulomb),
        )
    box = {k: [v] for k, v in (("lower", spec.lower), ("upper", spec.upper)) if v is not None}
    ctrl = T.controller(spec.controller, robot=nominal, trajectory=traj, **box, **spec.gains)
    sensor = Sensor.from_robot(
        plant,
        cutoff_hz=T.VELOCITY_CUTOFF_HZ if spec.cutoff_hz is None else float(spec.cutoff_hz),
        position_noise_std=spec.position_noise_std or None,
        velocity_noise_std=spec.velocity_noise_std or None,
        seed=spec.seed,
    )
    options = dict(
        control_dt=T.CONTROL_DT, sensor=sensor, friction=True, coulomb_smoothing=None, saturate=True
    )
    return plant, ctrl, options


def _arm(spec: RunSpec):
    """(plant, controller, simulate keywords) of ``arc-pin run``'s set-up on any arm (payload box [0, m̄]).

    As :func:`arc_pin.experiments.run_arm.run` builds it (``tests/sweeps/test_run.py`` checks that
    the two give the same run): the exciting trajectory and m̄ of ``arm_setup``, the true payload
    min(2 kg, m̄/2) by default, physics sub-steps from the friction rate, the friction in θ's model;
    then ``spec``'s perturbations.
    """
    from arc_pin.control.presets import make_controller
    from arc_pin.experiments.run_arm import arm_setup, physics_substeps
    from arc_pin.parameters import make_parameter_space
    from arc_pin.robots import load_robot
    from arc_pin.simulation.sensors import Sensor

    nominal = load_robot(spec.robot)
    traj, bound = arm_setup(nominal, seed=spec.seed, payload_bound=spec.upper)
    mass = min(2.0, 0.5 * bound) if spec.payload_kg is None else float(spec.payload_kg)
    plant = nominal.with_payload_mass(mass) if mass else nominal
    if np.any(np.asarray(spec.friction_scale, dtype=float) != 1.0):
        plant = load_robot(
            spec.robot,
            payload_mass=mass or None,
            viscous=_scaled(spec.friction_scale, nominal.viscous),
            coulomb=_scaled(spec.friction_scale, nominal.coulomb),
        )
    n_sub = physics_substeps(nominal, traj(0.0)[0], 1e-3)
    lower = 0.0 if spec.lower is None else float(spec.lower)
    space = make_parameter_space(
        nominal,
        "payload",
        lower=lower,
        upper=bound,
        nominal=lower,
    )
    ctrl = make_controller(spec.controller, nominal, traj, space, control_dt=1e-3, **spec.gains)
    noisy = spec.cutoff_hz is not None or spec.position_noise_std or spec.velocity_noise_std
    sensor = None
    if noisy:
        sensor = Sensor.from_robot(
            plant,
            cutoff_hz=spec.cutoff_hz,
            position_noise_std=spec.position_noise_std or None,
            velocity_noise_std=spec.velocity_noise_std or None,
            seed=spec.seed,
        )
    return plant, ctrl, dict(control_dt=1e-3, physics_dt=1e-3 / n_sub, sensor=sensor)


def _final_gains(res) -> list[float] | None:
    k = res.internal.get("K_hat")
    return None if k is None else np.asarray(k[-1], dtype=float).tolist()


def run(spec: RunSpec) -> tuple[dict, dict[str, np.ndarray]]:
    """Simulate ``spec``; returns ``(summary, arrays)`` (see the module docstring).

    ``wall_s`` and ``cpu_s`` are the run's wall and CPU time [s] (the only fields that are not a
    function of ``spec``). The summary's indexes are those of
    :func:`~arc_pin.metrics.tracking_indexes` with the final window min(3 s, 0.3 T_f) of
    :func:`arc_pin.experiments.table_7_1.indexes`.
    """
    from arc_pin.experiments.table_7_1 import indexes
    from arc_pin.simulation import simulate

    wall, cpu = time.perf_counter(), time.process_time()
    summary: dict = {"key": spec.key(), "spec": spec.to_dict(), "status": "ok", "message": ""}
    arrays: dict[str, np.ndarray] = {}
    try:
        plant, ctrl, options = (_table_7_1 if spec.setup == "table-7.1" else _arm)(spec)
        dist = disturbance(spec.disturbance, spec.disturbance_hz, plant.nv, spec.seed)
        res = simulate(plant, ctrl, spec.t_final, disturbance=dist, progress=False, **options)
    except DivergenceError as exc:
        summary.update(status="diverged", message=str(exc), diverged_at=exc.t)
    except SweepSpecError:
        raise
    except ArcPinError as exc:
        summary.update(status="error", message=f"{type(exc).__name__}: {exc}")
    else:
        summary.update(indexes(res, spec.t_final))
        th = np.asarray(res.theta_hat, dtype=float)
        summary["theta_final"] = th[-1].tolist() if th.size else []
        summary["payload_final"] = float(th[-1, 0]) if th.size else None
        summary["K_final"] = _final_gains(res)
        summary["sim_wall_s"] = float(res.meta.get("wall_time_s", 0.0))
        s = slice(None, None, spec.keep_every)
        arrays = {
            "t": res.t[s],
            "e": (res.q - res.qd)[s],
            "u": res.u[s],
            "theta_hat": th[s],
        }
    summary["wall_s"] = time.perf_counter() - wall
    summary["cpu_s"] = time.process_time() - cpu
    return summary, arrays
