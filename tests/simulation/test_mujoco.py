"""MujocoPlant: the same arm compiled by MuJoCo from the URDF, against Pinocchio and closed forms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

mujoco = pytest.importorskip("mujoco")

import arc_pin  # noqa: E402
from arc_pin.errors import (  # noqa: E402
    DivergenceError,
    NonFiniteError,
    ShapeError,
    SimulationError,
    TimingError,
)
from arc_pin.protocols import Plant as PlantProtocol  # noqa: E402
from arc_pin.robots.load import EXAMPLE_ROBOT_DATA_ARMS  # noqa: E402
from arc_pin.simulation.plants.mujoco import MujocoPlant  # noqa: E402
from arc_pin.simulation.plants.pinocchio import PinocchioPlant  # noqa: E402
from arc_pin.trajectories import Sinusoid, chapter7_trajectory  # noqa: E402

DT = 1e-3


@pytest.fixture(scope="module")
def scara():
    return arc_pin.load_robot("ucb_nsk_scara", geometry=False)


@pytest.fixture(scope="module")
def panda():
    return arc_pin.load_robot("panda", geometry=False)


@pytest.mark.parametrize("name", ["ucb_nsk_scara", "panda"])
def test_dcarc_gives_the_pinocchio_plants_trajectory(name):
    """Issue 9's acceptance test: DCARC, true payload 1 kg, 2 s, the two plants agree to 1e-6 rad.

    SCARA: viscous friction on (MuJoCo's joint damping), Coulomb off; Panda: friction off.
    """
    if name == "ucb_nsk_scara":
        true = arc_pin.load_robot(name, payload_mass=1.0, coulomb=0.0, geometry=False)
        friction, traj = True, chapter7_trajectory()
    else:
        true = arc_pin.load_robot(name, payload_mass=1.0, geometry=False)
        # 0.3 rad at 0.5 Hz about a pose away from the limits, gravity loading every joint
        traj = Sinusoid(np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]), 0.3, 0.5)
        friction = False
    nominal = arc_pin.load_robot(name, geometry=False)

    def dcarc():
        # force: at the worst payload of the box (10 kg) the arms would need more than their effort
        # limits (SCARA joint 2: 40 N·m > 39.2 N·m); the true payload here is 1 kg
        return arc_pin.make_controller("DCARC", nominal, traj, uncertain="payload", force=True)

    on_pin = arc_pin.simulate(true, dcarc(), 2.0, friction=friction, progress=False)
    on_mujoco = arc_pin.simulate(MujocoPlant(true, friction=friction), dcarc(), 2.0, progress=False)
    assert on_pin.q.shape == on_mujoco.q.shape == (2001, true.nv)
    # the arm really moves (over 0.1 rad) and tracks its reference; then the two plants agree
    assert np.ptp(on_pin.q, axis=0).max() > 0.1
    assert np.abs(on_pin.q - on_pin.qd).max() < 0.05
    assert np.abs(on_mujoco.q - on_pin.q).max() < 1e-6


def test_protocol_and_mapping(scara):
    plant = MujocoPlant(scara)
    assert isinstance(plant, PlantProtocol)
    assert plant.nu == plant.nv == scara.nv
    assert plant.joint_names == scara.joint_names
    m = plant.model
    np.testing.assert_array_equal(m.dof_armature, scara.armature)
    np.testing.assert_array_equal(m.dof_damping, scara.viscous)
    np.testing.assert_array_equal(m.dof_frictionloss, scara.coulomb)
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], scara.effort_limit)
    np.testing.assert_array_equal(m.opt.gravity, scara.model.gravity.linear)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep == DT
    off = MujocoPlant(scara, friction=False).model
    assert not off.dof_damping.any() and not off.dof_frictionloss.any()


@pytest.mark.filterwarnings("ignore:.*no effort limit")  # the double pendulum: unlimited, not clipped
@pytest.mark.parametrize("name", ["ucb_nsk_scara", *EXAMPLE_ROBOT_DATA_ARMS])
def test_every_arm_compiles_to_the_same_mass_matrix_and_gravity(name):
    """M(q) (armature included) and G(q) of MuJoCo's model are Pinocchio's, payload 2 kg on the tip."""
    robot = arc_pin.load_robot(name, geometry=False).with_payload_mass(2.0)
    plant = MujocoPlant(robot)
    m, d = plant.model, plant.data
    rng = np.random.default_rng(7)
    pdata = robot.model.createData()
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, robot.nq)
        plant.reset(0.0, (q, np.zeros(robot.nv)))
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        M_pin = pin.crba(robot.model, pdata, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(M, M_pin, rtol=0, atol=1e-10 * np.abs(M_pin).max())
        G = pin.computeGeneralizedGravity(robot.model, pdata, q)
        np.testing.assert_allclose(d.qfrc_bias, G, rtol=0, atol=1e-10 * max(1.0, np.abs(G).max()))


def test_substeps_are_pinocchio_rk4_substeps(panda):
    """step(dt = 4 h) with physics_dt = h is four RK4 steps of h (gravity acts on the Panda)."""
    h = DT / 4
    plant = MujocoPlant(panda, physics_dt=h)
    pin_plant = PinocchioPlant(panda)
    q0 = np.array([0.3, -0.5, 0.2, -2.0, 0.1, 1.5, 0.4])
    dq0 = np.linspace(-0.5, 0.5, 7)
    u = np.linspace(-2.0, 2.0, 7)
    plant.reset(0.0, (q0, dq0))
    q_fine, dq_fine, q_coarse, dq_coarse = q0, dq0, q0, dq0
    for k in range(50):
        plant.step(k * DT, u, DT)
        for i in range(4):
            q_fine, dq_fine = pin_plant.advance(k * DT + i * h, q_fine, dq_fine, u, h)
        q_coarse, dq_coarse = pin_plant.advance(k * DT, q_coarse, dq_coarse, u, DT)
    y = plant.measure()
    fine = np.abs(y.q - q_fine).max()
    assert fine < 1e-10
    assert np.abs(y.q - q_coarse).max() > 10 * fine  # one step of 1 ms would be told apart
    assert plant.time == pytest.approx(50 * DT)
    np.testing.assert_array_equal(plant.state, np.concatenate([y.q, y.dq]))


def test_dt_must_be_whole_steps(scara):
    plant = MujocoPlant(scara, physics_dt=5e-4)
    plant.reset(0.0)
    with pytest.raises(TimingError, match="whole number"):
        plant.step(0.0, np.zeros(2), 1.2e-3)
    with pytest.raises(TimingError, match="physics_dt"):
        MujocoPlant(scara, physics_dt=0.0)


def test_saturation_is_mujocos_ctrlrange(scara):
    """saturate(u) is the torque MuJoCo's motors deliver for ctrl = u (its own clamp)."""
    plant = MujocoPlant(scara)
    u = np.array([400.0, -50.0])
    plant.data.ctrl[:] = u
    mujoco.mj_forward(plant.model, plant.data)
    np.testing.assert_array_equal(plant.saturate(u), plant.data.actuator_force)
    np.testing.assert_array_equal(plant.saturate(u), [245.0, -39.2])
    raw = MujocoPlant(scara, saturate=False)
    assert raw.saturate(u) is u
    raw.data.ctrl[:] = u
    mujoco.mj_forward(raw.model, raw.data)
    np.testing.assert_array_equal(raw.data.actuator_force, u)  # MuJoCo does not clamp either
    unlimited = scara.copy()
    unlimited.model.effortLimit[:] = [np.inf, 0.0]  # the effort-limit rule: inf and 0 do not clip
    free = MujocoPlant(unlimited)
    assert not free.model.actuator_ctrllimited.any()
    np.testing.assert_array_equal(free.saturate(u), u)


def test_coulomb_frictionloss_holds_below_and_slides_above(scara):
    """frictionloss vs the Pinocchio plant's exact sgn (gravity does not act on the SCARA's joints).

    Below F_c = (3, 1) N·m MuJoCo holds the joints (within its soft constraint's creep, < 2 % of the
    frictionless motion); well above, the two plants remove the same friction while sliding (their
    difference is < 1 % of what friction changes).
    """
    robot = arc_pin.load_robot("ucb_nsk_scara", viscous=0.0, geometry=False)
    rest = (np.zeros(2), np.zeros(2))

    def run_mujoco(u, friction):
        plant = MujocoPlant(robot, friction=friction)
        plant.reset(0.0, rest)
        for k in range(300):
            plant.step(k * DT, u, DT)
        return plant.measure().q

    held = np.array([2.0, 0.5])
    assert np.all(np.abs(run_mujoco(held, True)) < 0.02 * np.abs(run_mujoco(held, False)))
    push = np.array([30.0, 8.0])
    q, dq = rest
    pin_plant = PinocchioPlant(robot)
    for k in range(300):
        q, dq = pin_plant.advance(k * DT, q, dq, push, DT)
    mj_q, free_q = run_mujoco(push, True), run_mujoco(push, False)
    assert np.all(np.abs(mj_q - q) < 0.01 * np.abs(free_q - q))


def test_edited_model_is_refused(scara):
    edited = scara.copy()
    inertia = edited.model.inertias[2]
    edited.model.inertias[2] = pin.Inertia(2.0 * inertia.mass, inertia.lever, inertia.inertia)
    with pytest.raises(SimulationError, match="differs from its pin.Model"):
        MujocoPlant(edited)
    MujocoPlant(edited, verify=False)  # on request, the URDF's model


def test_locked_joints_are_fixed_where_locked(panda):
    """The 7-DoF Panda fixes the URDF's finger joints; a joint locked at 0.7 rad is fixed there.

    Both pass the construction check against pin.aba; with joint 4 fixed at 0 instead the check
    fails, so the locked value is what the MuJoCo model carries.
    """
    assert MujocoPlant(panda).model.nq == 7
    locked = arc_pin.load_robot("panda", lock_joints={"panda_joint4": -0.7}, geometry=False)
    plant = MujocoPlant(locked)
    assert plant.nu == plant.model.nq == 6
    assert "panda_joint4" not in plant.joint_names
    at_zero = locked.copy()
    at_zero.locked_joints = {}
    with pytest.raises(SimulationError, match="differs"):
        MujocoPlant(at_zero)


def test_bad_inputs(scara):
    plant = MujocoPlant(scara)
    plant.reset(0.0)
    with pytest.raises(ShapeError):
        plant.step(0.0, np.zeros(3), DT)
    with pytest.raises(NonFiniteError):
        plant.step(0.0, np.array([np.nan, 0.0]), DT)
    with pytest.raises(NonFiniteError):
        plant.step(0.0, np.array([1e11, 0.0]), DT)  # MuJoCo would zero it silently
    with pytest.raises(ShapeError):
        plant.reset(0.0, (np.zeros(3), np.zeros(2)))
    with pytest.raises(NonFiniteError):
        plant.reset(0.0, (np.array([np.inf, 0.0]), np.zeros(2)))
    bare = type(scara)("no_urdf", scara.model.copy(), tip_frame=scara.tip_frame)
    with pytest.raises(SimulationError, match="no URDF"):
        MujocoPlant(bare)


def test_divergence_is_raised_not_reset(scara, tmp_path, monkeypatch):
    """MuJoCo would reset a huge acceleration silently; the plant raises DivergenceError."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to ./MUJOCO_LOG.TXT
    plant = MujocoPlant(scara, saturate=False)
    plant.reset(0.0)
    with pytest.raises(DivergenceError) as info:  # q̈ ≈ 1e10 / 0.1 exceeds MuJoCo's mjMAXVAL
        for k in range(5):
            plant.step(k * DT, np.array([0.0, 1e10]), DT)
    assert info.value.t is not None


_MJCF = """
<mujoco>
  <option timestep="0.0005" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <body name="a">
      <joint name="ja" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.2 0.2 {Ia}"/>
      <body name="b" pos="0 0 1">
        <joint name="jb" type="slide" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="{mb}" diaginertia="0.01 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="ja"/><motor joint="jb" ctrlrange="-1 1"/></actuator>
</mujoco>
"""


def test_from_mjcf_closed_form():
    """A hinge (inertia I_a + b's) and a slide along it, no gravity: q = u t² / (2 I) exactly (RK4).

    The slide moves b along the hinge axis, so the two joints are decoupled: I = I_a + I_b,zz for
    the hinge and the mass m_b for the slide. Joints are listed in reverse to check the mapping.
    """
    Ia, mb = 0.3, 2.0
    model = mujoco.MjModel.from_xml_string(_MJCF.format(Ia=Ia, mb=mb))
    plant = MujocoPlant.from_model(model, ["jb", "ja"])
    plant.reset(0.0)
    u = np.array([0.5, 3.0])  # ctrl order: the actuators' (ja, jb); jb saturates at 1 N
    applied = plant.saturate(u)
    np.testing.assert_array_equal(applied, [0.5, 1.0])
    for k in range(10):
        plant.step(k * DT, applied, DT)
    t = 10 * DT
    y = plant.measure()
    expected = np.array([1.0 / mb, 0.5 / (Ia + 0.01)]) * t**2 / 2  # (jb, ja)
    np.testing.assert_allclose(y.q, expected, rtol=1e-12)
    np.testing.assert_allclose(y.dq, 2 * expected / t, rtol=1e-12)
