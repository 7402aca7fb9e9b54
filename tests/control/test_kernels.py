"""The optional numba kernel of ARCController.step gives the NumPy path's torques and estimates."""

import numpy as np
import pytest

import arc_pin.control.controller as controller_mod
from arc_pin.control.presets import PRESET_NAMES, make_controller, make_regressor
from arc_pin.control.robust import BoundaryLayer, ModifiedBoundaryLayer, TanhRobust
from arc_pin.errors import NonFiniteError, ShapeError
from arc_pin.parameters import make_parameter_space
from arc_pin.robot import load_robot
from arc_pin.trajectories import chapter7_trajectory


@pytest.fixture(scope="module")
def scara():
    return load_robot("ucb_nsk_scara", geometry=False)


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda", geometry=False)


def _panda_traj(robot):
    from arc_pin.experiments.run_arm import arm_trajectory

    return arm_trajectory(robot)


def _pair(monkeypatch, build):
    """(NumPy controller, kernel controller) built by ``build()`` with and without ARC_PIN_NO_NUMBA."""
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "1")
    a = build()
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "0")
    b = build()
    assert not a.uses_kernel
    return a, b


def _rollout_equal(a, b, traj, nv, n_steps=150, dt=1e-3, offgrid=False):
    """Step both controllers along the same measured states; compare torques, estimates, states."""
    qd, dqd, _ = traj(0.0)
    rng = np.random.default_rng(3)
    q0 = np.asarray(qd) + 0.02 * rng.standard_normal(nv)
    dq0 = np.asarray(dqd) + 0.2 * rng.standard_normal(nv)
    a.reset(0.0, q0, dq0)
    b.reset(0.0, q0, dq0)
    phase = np.arange(nv)
    for k in range(n_steps):
        t = k * dt + (0.37 * dt if offgrid and k % 3 == 1 else 0.0)
        qd, dqd, _ = traj(t)
        q = np.asarray(qd) + 0.05 * np.sin(7.0 * t + phase) + 1e-3 * rng.standard_normal(nv)
        dq = np.asarray(dqd) + 0.3 * np.cos(5.0 * t + phase) + 1e-2 * rng.standard_normal(nv)
        ua, ub = a.step(t, q, dq), b.step(t, q, dq)
        assert np.all(np.isfinite(ub))
        np.testing.assert_allclose(ub, ua, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(b.theta_hat, a.theta_hat, rtol=1e-12, atol=1e-12)
        sa, sb = a.state(), b.state()
        assert sa.keys() == sb.keys()
        for key in sa:
            np.testing.assert_allclose(sb[key], sa[key], rtol=1e-12, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_kernel_equals_numpy_scara_payload(monkeypatch, scara, name):
    pytest.importorskip("numba")
    traj = chapter7_trajectory()
    a, b = _pair(monkeypatch, lambda: make_controller(name, scara, traj, "payload"))
    assert b.uses_kernel
    _rollout_equal(a, b, traj, scara.nv)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_kernel_equals_numpy_panda_links(monkeypatch, panda, name):
    pytest.importorskip("numba")
    traj = _panda_traj(panda)
    a, b = _pair(monkeypatch, lambda: make_controller(name, panda, traj, "links"))
    assert b.uses_kernel
    if b.compensation == "actual":  # ASMC, SLAC: the two Pinocchio calls are made by the step itself
        assert b._fused is not None
    _rollout_equal(a, b, traj, panda.nv, n_steps=100)


@pytest.mark.parametrize("robust", [BoundaryLayer(50.0, 0.5), TanhRobust([3.0, 1.0]), None])
@pytest.mark.parametrize("name", ["ASMC", "DCARC"])
def test_kernel_equals_numpy_other_parts(monkeypatch, scara, name, robust):
    """Other robust terms, the smooth projection (3.54), off-grid times, a generic regressor."""
    pytest.importorskip("numba")
    traj = chapter7_trajectory()

    def build():
        kw = {"adaptation": "smooth"}
        if robust is not None:
            kw["robust"] = robust
        return make_controller(name, scara, traj, "payload", **kw)

    a, b = _pair(monkeypatch, build)
    assert b.uses_kernel
    _rollout_equal(a, b, traj, scara.nv, offgrid=True)


def test_generic_regressor_path_equals_fused_path(monkeypatch, scara):
    """A regressor callable the kernel cannot see into (no ``space``) goes through the generic path."""
    pytest.importorskip("numba")
    traj = chapter7_trajectory()
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "0")
    fused = make_controller("ASMC", scara, traj, "payload")
    space = make_parameter_space(scara, "payload")
    reg = make_regressor(space, scara.model)
    generic = make_controller("ASMC", scara, traj, "payload")
    generic.regressor = lambda q, dq, dqr, ddqr: reg(q, dq, dqr, ddqr)
    generic._kern = generic._fused = None
    generic._setup_kernel()
    assert fused._fused is not None and generic.uses_kernel and generic._fused is None
    _rollout_equal(fused, generic, traj, scara.nv, n_steps=100)


def test_switches_and_fallbacks(monkeypatch, scara):
    traj = chapter7_trajectory()
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "1")
    assert not make_controller("DCARC", scara, traj, "payload").uses_kernel
    # numba absent: the NumPy path
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "")
    monkeypatch.setattr(controller_mod, "_KERNELS", [None])
    assert not make_controller("ASMC", scara, traj, "payload").uses_kernel


def test_unknown_robust_subclass_uses_numpy_path(monkeypatch, scara):
    pytest.importorskip("numba")

    class MyRobust(ModifiedBoundaryLayer):
        def __call__(self, sigma, h_s):
            return 0.5 * super().__call__(sigma, h_s)

    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "0")
    c = make_controller(
        "DCARC", scara, chapter7_trajectory(), "payload", robust=MyRobust(np.diag([60.0, 4.0]), 200.0)
    )
    assert not c.uses_kernel


def test_compiled_at_construction_not_in_step(monkeypatch, scara):
    """No new compiled signature appears at the first steps (the kernel was compiled by __init__)."""
    pytest.importorskip("numba")
    from arc_pin.control import _kernels as K

    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "0")
    traj = chapter7_trajectory()
    ctrls = [make_controller(n, scara, traj, "payload") for n in ("ASMC", "DCARC", "PIDAC")]
    disp = (K.prologue, K.finish_fused, K.finish_generic, K.step)
    before = [len(d.signatures) for d in disp]
    for c in ctrls:
        qd, dqd, _ = traj(0.0)
        c.reset(0.0, qd, dqd)
        for k in range(3):
            c.step(k * 1e-3, np.asarray(qd) + 1e-3, np.asarray(dqd))
        # a strided (non-contiguous) measurement is copied, not compiled for
        c.step(3e-3, np.repeat(np.asarray(qd), 2)[::2], np.repeat(np.asarray(dqd), 2)[::2])
    assert [len(d.signatures) for d in disp] == before


def test_kernel_boundary_errors(monkeypatch, scara):
    pytest.importorskip("numba")
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "0")
    traj = chapter7_trajectory()
    for name in ("ASMC", "DCARC", "NPID(I)"):
        c = make_controller(name, scara, traj, "payload")
        assert c.uses_kernel
        qd, dqd, _ = traj(0.0)
        c.reset(0.0, qd, dqd)
        th = c.theta_hat
        with pytest.raises(NonFiniteError):
            c.step(0.0, np.array([np.nan, 0.0]), np.zeros(2))
        with pytest.raises(NonFiniteError):
            c.step(0.0, np.zeros(2), np.array([0.0, np.inf]))
        with pytest.raises(ShapeError):
            c.step(0.0, np.zeros(3), np.zeros(2))
        np.testing.assert_array_equal(c.theta_hat, th)  # a refused input changes no estimate
        u = c.step(0.0, [float(x) for x in qd], list(dqd))  # lists are converted
        assert u.shape == (2,) and np.all(np.isfinite(u))
        assert u is not c.step(1e-3, qd, dqd)  # a fresh array every step


def test_slotine_li_polarization_kernel_is_exact(monkeypatch, panda):
    """The compiled polarization gives the NumPy expression's regressor bit for bit; odd inputs fall back."""
    pytest.importorskip("numba")
    import pinocchio as pin

    from arc_pin.dynamics import clear_cache, slotine_li_regressor

    model = panda.model.copy()
    data = model.createData()
    rng = np.random.default_rng(7)
    states = [(pin.randomConfiguration(model), *rng.standard_normal((3, model.nv))) for _ in range(5)]
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "1")
    clear_cache(model)
    ref = [slotine_li_regressor(model, data, *s, check=False) for s in states]
    monkeypatch.setenv("ARC_PIN_NO_NUMBA", "0")
    clear_cache(model)
    for s, Y in zip(states, ref, strict=True):
        np.testing.assert_array_equal(slotine_li_regressor(model, data, *s, check=False), Y)
        q, dq, dqr, ddqr = s
        strided = np.repeat(dq, 2)[::2]  # not C-contiguous: NumPy expressions
        Ys = slotine_li_regressor(model, data, q, strided, dqr, ddqr, check=False)
        np.testing.assert_array_equal(Ys, Y)
    clear_cache(model)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_kernel_equals_numpy_in_closed_loop(monkeypatch, scara, name):
    """simulate() with the true plant (payload, friction, saturation): same torques and estimates."""
    pytest.importorskip("numba")
    from arc_pin.simulation import simulate

    traj = chapter7_trajectory()
    nominal = load_robot("ucb_nsk_scara", geometry=False, viscous=0.0, coulomb=0.0)
    plant = scara.with_payload_mass(1.0)
    a, b = _pair(monkeypatch, lambda: make_controller(name, nominal, traj, "payload"))
    ra, rb = simulate(plant, a, 0.25), simulate(plant, b, 0.25)
    np.testing.assert_allclose(rb.u, ra.u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rb.theta_hat, ra.theta_hat, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rb.q, ra.q, rtol=1e-12, atol=1e-12)
