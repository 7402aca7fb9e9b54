"""The law is one source: the compiled functions equal their own Python originals (``py_func``), and a
whole controller run with numba equals the same run with ``ARC_PIN_NO_NUMBA=1`` (a subprocess)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from arc_pin._jit import NUMBA
from arc_pin.control import law
from arc_pin.control.gains import GainAdaptation, gain_feedback, gain_step
from arc_pin.control.presets import PRESET_NAMES, make_controller
from arc_pin.control.projection import box_clip, box_rate, smooth_project
from arc_pin.control.robust import (
    BoundaryLayer,
    TanhRobust,
    boundary_layer,
    modified_boundary_layer,
    tanh_robust,
)
from arc_pin.dynamics import polarize
from arc_pin.errors import NonFiniteError, ShapeError
from arc_pin.parameters import make_parameter_space, map_columns
from arc_pin.protocols import Controller, Measurement
from arc_pin.robots import load_robot
from arc_pin.trajectories import chapter7_trajectory

needs_numba = pytest.mark.skipif(not NUMBA, reason="numba not installed or ARC_PIN_NO_NUMBA set")

#: (robot, uncertain, preset, extra options, steps, off-grid times)
CASES = [("ucb_nsk_scara", "payload", name, {}, 150, False) for name in PRESET_NAMES]
CASES += [("panda", "links", name, {}, 60, False) for name in ("ASMC", "DCARC", "ARCAG", "PIDAC")]
CASES += [
    ("ucb_nsk_scara", "payload", name, {"adaptation": "smooth", "robust": rb}, 120, True)
    for name in ("ASMC", "DCARC")
    for rb in ("bl", "tanh")
]


def _trajectory(robot):
    if robot.name == "ucb_nsk_scara":
        return chapter7_trajectory()
    from arc_pin.experiments.run_arm import arm_trajectory

    return arm_trajectory(robot)


def rollout(robot_name, uncertain, name, extra, n_steps, offgrid) -> dict[str, np.ndarray]:
    """Torques, estimates and states of one preset stepped along seeded measured states."""
    robot = load_robot(robot_name, geometry=False)
    traj = _trajectory(robot)
    kw = dict(extra)
    if kw.get("robust") == "bl":
        kw["robust"] = BoundaryLayer(50.0, 0.5)
    elif kw.get("robust") == "tanh":
        kw["robust"] = TanhRobust(np.linspace(1.0, 3.0, robot.nv))
    # force: the SCARA with its friction needs 40 > 39.2 N·m on joint 2 at the 10 kg bound
    c = make_controller(name, robot, traj, uncertain, force=True, **kw)
    nv = robot.nv
    rng = np.random.default_rng(3)
    qd, dqd, _ = traj(0.0)
    c.reset(0.0, np.asarray(qd) + 0.02 * rng.standard_normal(nv), np.asarray(dqd))
    phase = np.arange(nv)
    out: dict[str, list] = {"u": [], "theta_hat": []}
    for k in range(n_steps):
        t = k * 1e-3 + (0.37e-3 if offgrid and k % 3 == 1 else 0.0)
        qd, dqd, _ = traj(t)
        q = np.asarray(qd) + 0.05 * np.sin(7.0 * t + phase) + 1e-3 * rng.standard_normal(nv)
        dq = np.asarray(dqd) + 0.3 * np.cos(5.0 * t + phase) + 1e-2 * rng.standard_normal(nv)
        out["u"].append(c.step(t, Measurement(q, dq)))
        out["theta_hat"].append(c.theta_hat)
        for key, v in c.state().items():
            out.setdefault(key, []).append(v)
    return {k: np.array(v) for k, v in out.items()}


def _key(case) -> str:
    robot, unc, name, extra, _, _ = case
    return f"{robot}|{unc}|{name}|{sorted(extra.items())}"


@pytest.fixture(scope="module")
def python_runs(tmp_path_factory):
    """Every case run by the same source uncompiled: ARC_PIN_NO_NUMBA=1 in a subprocess."""
    out = tmp_path_factory.mktemp("law") / "py.npz"
    env = dict(os.environ, ARC_PIN_NO_NUMBA="1")
    subprocess.run([sys.executable, str(Path(__file__)), str(out)], check=True, env=env, timeout=900)
    with np.load(out, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@needs_numba
@pytest.mark.parametrize("case", CASES, ids=_key)
def test_compiled_law_equals_python_law(python_runs, case):
    compiled = rollout(*case)
    for k, v in compiled.items():
        ref = python_runs[f"{_key(case)}|{k}"]
        # the same formulas; BLAS (NumPy) and numba's loops sum products in other orders
        np.testing.assert_allclose(
            v, ref, rtol=1e-11, atol=1e-11 * (1.0 + np.abs(ref).max(initial=0.0)), err_msg=k
        )


# --- each part function: compiled == its Python original ------------------------------------------------
def _both(fn, *args):
    return fn(*args), fn.py_func(*args)


@needs_numba
def test_part_functions_compiled_equal_python():
    rng = np.random.default_rng(0)
    lo, up, eps = -np.ones(6), np.ones(6), np.full(6, 0.1)
    th = 3.0 * rng.standard_normal(6)
    for a, b in (
        _both(smooth_project, th, lo, up, eps),
        (box_clip(th, lo, up, np.empty(6)), box_clip.py_func(th, lo, up, np.empty(6))),
        _both(box_rate, np.clip(th, -1, 1), rng.standard_normal(6), lo, up),
    ):
        np.testing.assert_array_equal(a, b)
    dq, dqr = rng.standard_normal((2, 6))
    uw = np.empty((4, 6))
    polarize(dq, dqr, uw[0], uw[1])
    polarize.py_func(dq, dqr, uw[2], uw[3])
    np.testing.assert_array_equal(uw[:2], uw[2:])
    np.testing.assert_allclose(uw[0] - uw[1], dqr, rtol=0, atol=1e-15)  # u - w = dqr, u + w = dq
    np.testing.assert_allclose(uw[0] + uw[1], dq, rtol=0, atol=1e-15)
    s = rng.standard_normal(3)
    Ks = np.diag([3.0, 2.0, 1.0])
    for h in (0.0, 1.0, 50.0):
        for a, b in (
            _both(boundary_layer, s, h, 0.3, 2.0),
            _both(tanh_robust, s, h, np.array([0.1, 0.2, 0.3])),
            _both(modified_boundary_layer, 1e-3 * s, h, Ks, 1.0, 1.0, 0.5),
            _both(modified_boundary_layer, s, h, Ks, 1.0, 1.0, 0.5),
        ):
            np.testing.assert_allclose(a, b, rtol=1e-15, atol=0)
    ga = GainAdaptation(
        3, [1.0, 2.0, 3.0], 5.0, 0.1, 2.0, 1.0, 0.1, fc0=np.zeros(3), rate_fc=1.0, leak_fc=0.1
    )
    x1, x2 = ga.initial_state(), ga.initial_state()
    gain_step(x1, s, 0.7, 1e-3, *ga.law_arrays())
    gain_step.py_func(x2, s, 0.7, 1e-3, *ga.law_arrays())
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(*_both(gain_feedback, x1, s, ga.T_matrix))


@needs_numba
@pytest.mark.parametrize("kind", ["payload", "links", "friction", "scara_p", "base"])
def test_map_columns_compiled_equals_python(kind):
    robot = load_robot("ucb_nsk_scara", geometry=False)
    space = make_parameter_space(robot, kind)
    rng = np.random.default_rng(1)
    Ysl = rng.standard_normal((robot.nv, 10 * space.nb))
    dq, ddqr = rng.standard_normal((2, robot.nv))
    a = map_columns(Ysl, dq, ddqr, *space.layout.args())
    b = map_columns.py_func(Ysl.copy(), dq, ddqr, *space.layout.args())
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-14, atol=1e-14)


# --- the controller's use of the compiled law -------------------------------------------------------------
@pytest.fixture(scope="module")
def scara():
    return load_robot("ucb_nsk_scara", geometry=False)


@needs_numba
def test_compiled_at_construction_not_in_step(scara):
    """No new compiled signature appears at the first steps (compiled or loaded when built)."""
    traj = chapter7_trajectory()
    ctrls = [make_controller(n, scara, traj, "payload", force=True) for n in ("ASMC", "DCARC", "PIDAC")]
    disp = (law.step, law.reference, law.torque, law.torque_sl)
    before = [len(d.signatures) for d in disp]
    for c in ctrls:
        assert c.uses_kernel
        qd, dqd, _ = traj(0.0)
        c.reset(0.0, qd, dqd)
        for k in range(3):
            c.step(k * 1e-3, np.asarray(qd) + 1e-3, np.asarray(dqd))
        # a strided (non-contiguous) measurement is copied, not compiled for
        c.step(3e-3, np.repeat(np.asarray(qd), 2)[::2], np.repeat(np.asarray(dqd), 2)[::2])
    assert [len(d.signatures) for d in disp] == before


def test_protocol_and_boundary_errors(scara):
    traj = chapter7_trajectory()
    for name in ("ASMC", "DCARC", "NPID(I)"):
        c = make_controller(name, scara, traj, "payload", force=True)
        assert isinstance(c, Controller)
        qd, dqd, _ = traj(0.0)
        c.reset(0.0, Measurement(qd, dqd))
        th = c.theta_hat
        with pytest.raises(NonFiniteError):
            c.step(0.0, np.array([np.nan, 0.0]), np.zeros(2))
        with pytest.raises(NonFiniteError):
            c.step(0.0, Measurement(np.zeros(2), np.array([0.0, np.inf])))
        with pytest.raises(NonFiniteError, match="t must be finite"):
            c.step(float("nan"), np.zeros(2), np.zeros(2))
        with pytest.raises(ShapeError):
            c.step(0.0, np.zeros(3), np.zeros(2))
        np.testing.assert_array_equal(c.theta_hat, th)  # a refused input changes no estimate
        u = c.step(0.0, [float(x) for x in qd], list(dqd))  # lists are converted
        assert u.shape == (2,) and np.all(np.isfinite(u))
        assert u is not c.step(1e-3, qd, dqd)  # a fresh array every step
        sig = c.signals()
        assert set(c.state()) <= set(sig) and (("theta_hat" in sig) == (c.p > 0))


def test_measurement_and_vector_forms_agree(scara):
    traj = chapter7_trajectory()
    a = make_controller("DCARC", scara, traj, "payload", force=True)
    b = make_controller("DCARC", scara, traj, "payload", force=True)
    qd, dqd, _ = traj(0.0)
    a.reset(0.0, qd, dqd)
    b.reset(0.0, Measurement(qd, dqd))
    for k in range(20):
        q, dq = np.asarray(qd) + 1e-3 * k, np.asarray(dqd)
        np.testing.assert_array_equal(a.step(k * 1e-3, q, dq), b.step(k * 1e-3, Measurement(q, dq, None)))


@pytest.mark.parametrize("name", ["ASMC", "SLAC"])
def test_reference_velocity_is_the_measured_velocity_minus_sigma(name):
    """q̇_r = q̇ − σ (7.6) for the actual-state laws: the velocity of their friction columns.

    parameters.map_columns takes the friction at q̇_r; its error F(q̇) − F(q̇_r) is dissipative along
    σ only because σ is exactly q̇ − q̇_r.
    """
    from arc_pin.control import law
    from arc_pin.control.presets import PARTS, make_controller
    from arc_pin.robots import load_robot
    from arc_pin.trajectories import chapter7_trajectory

    robot, traj = load_robot("ucb_nsk_scara"), chapter7_trajectory()
    c = make_controller(name, robot, traj, force=True)
    assert PARTS[name]["compensation"] == "actual"
    q0, dq0, _ = traj(0.0)
    c.reset(0.0, q0, dq0)
    rng = np.random.default_rng(4)
    for k in range(1, 40):
        qd, dqd, _ = traj(k * 1e-3)
        q, dq = qd + 1e-3 * rng.standard_normal(2), dqd + 1e-2 * rng.standard_normal(2)
        c.step(k * 1e-3, q, dq)
        st = c.law_state
        np.testing.assert_allclose(dq - st.ref[law.DQR], st.y[:2], atol=1e-12)


if __name__ == "__main__":  # the subprocess of ``python_runs``
    runs = {}
    for case in CASES:
        for k, v in rollout(*case).items():
            runs[f"{_key(case)}|{k}"] = v
    np.savez(sys.argv[1], **runs)
