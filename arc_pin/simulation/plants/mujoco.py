r"""MuJoCo as an independent plant: the same arm compiled by MuJoCo from the same URDF.

:class:`MujocoPlant` implements the :class:`~arc_pin.protocols.Plant` protocol with MuJoCo's own
forward dynamics and its classical Runge–Kutta integrator (``mjINT_RK4``), so a controller can be
checked on a simulator that shares none of Pinocchio's code. ``MujocoPlant(robot)`` compiles the
robot's URDF with MuJoCo (``mujoco.MjSpec``; MuJoCo reads URDF) and maps onto it what an arc_pin
:class:`~arc_pin.robots.Robot` adds to the file:

* moving joints (``robot.joint_names``): the hinge/slide joints of the same names; every other
  moving joint of the URDF (the Panda's fingers, locked by ``load_robot``) is made ``fixed`` at its
  locked value (``robot.locked_joints``, default 0) before compiling, and ``<mimic>`` is dropped;
* link inertias: the URDF ``<inertial>`` as given (``inertiafromgeom="false"``,
  ``balanceinertia="false"``; visuals and collisions are dropped, so no mesh is read);
* ``robot.payload``: a body on the payload frame, fused into its link (``fusestatic``);
* armature :math:`J_a`: the joint ``armature`` (added to the diagonal of :math:`M(q)`, as in ABA);
* viscous friction :math:`F_v`: the joint ``damping`` (explicit inside RK4, as in the Pinocchio
  plant);
* Coulomb friction :math:`F_c`: the joint ``frictionloss`` (a *soft constraint*, see below);
* ``effortLimit``: one ``motor`` actuator per joint (gear 1) with ``ctrlrange = ±limit`` (a limit
  that is not finite and positive does not clip);
* ``model.gravity``: ``opt.gravity``.

Contacts and joint position limits are disabled (the Pinocchio plant has neither), and so is
MuJoCo's automatic reset on a bad acceleration, which would otherwise hide a divergence:
:meth:`MujocoPlant.step` raises :class:`~arc_pin.errors.DivergenceError` instead.

**Coulomb friction differs.** The Pinocchio plant applies :math:`-F_c\,\mathrm{sgn}(\dot q)`
exactly (no stiction, the velocity chatters by :math:`F_c\,\Delta t / M` around zero). MuJoCo's
``frictionloss`` is a constraint force :math:`|f| \le F_c` found by its solver with a
regularisation (``solref``/``solimp``): it *holds* a joint whose other torques stay below
:math:`F_c` (stiction, with a small creep) and equals :math:`-F_c\,\mathrm{sgn}(\dot q)` once
the joint slides. The two plants agree on a joint that keeps sliding, not near reversals.

**Time step.** The model's ``opt.timestep`` is ``physics_dt``; :meth:`MujocoPlant.step` with
``dt = n · physics_dt`` takes exactly ``n`` MuJoCo steps (the control input held) and any other
``dt`` is a :class:`~arc_pin.errors.TimingError`.

**Check on construction.** Because a ``Robot``'s ``pin.Model`` may have been edited after loading
(inertias, a locked joint at a non-zero position) and a URDF cannot carry that, ``verify=True``
compares MuJoCo's forward dynamics :math:`\ddot q(q, \dot q, u)` with Pinocchio's
``pin.aba`` (damping included, frictionloss off) at a seeded random state and raises
:class:`~arc_pin.errors.SimulationError` if they differ by more than ``1e-8`` (relative).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import pinocchio as pin

from arc_pin._checks import effort_limits
from arc_pin.errors import DivergenceError, NonFiniteError, ShapeError, SimulationError, TimingError
from arc_pin.protocols import Measurement

if TYPE_CHECKING:
    from arc_pin.robots import Robot

__all__ = ["MujocoPlant", "mujoco_spec"]

_MOVING = {"revolute", "continuous", "prismatic"}
_PAYLOAD_BODY = "arc_pin_payload"
_VERIFY_RTOL = 1e-8
_DSBL = mujoco.mjtDisableBit
_MAXVAL = 1e10  # MuJoCo's mjMAXVAL: a larger control, position, velocity or acceleration is "bad"
_W = mujoco.mjtWarning
_BADQPOS, _BADQVEL, _BADQACC = int(_W.mjWARN_BADQPOS), int(_W.mjWARN_BADQVEL), int(_W.mjWARN_BADQACC)


def _fix_joint(joint: ET.Element, value: float) -> None:
    """Make a moving URDF joint ``fixed`` at ``value`` [rad or m]: its origin times its motion there."""
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    xyz = np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
    rpy = np.array([float(x) for x in origin.get("rpy", "0 0 0").split()])
    axis_el = joint.find("axis")
    axis = np.array(
        [float(x) for x in (axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0").split()]
    )
    axis = axis / np.linalg.norm(axis)
    if joint.get("type") == "prismatic":
        motion = pin.SE3(np.eye(3), axis * value)
    else:
        motion = pin.SE3(pin.exp3(axis * value), np.zeros(3))
    placed = pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz) * motion
    origin.set("xyz", " ".join(repr(float(x)) for x in placed.translation))
    origin.set("rpy", " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(placed.rotation)))
    joint.set("type", "fixed")


def _urdf_xml(robot: Robot) -> str:
    """The robot's URDF without geometry, its locked joints fixed, with MuJoCo compiler options."""
    if robot.urdf_text is not None:  # the description as loaded (xacro expanded, meshes resolved)
        root = ET.fromstring(robot.urdf_text)
    elif robot.urdf_path is not None:
        root = ET.parse(robot.urdf_path).getroot()
    else:
        raise SimulationError(f"robot {robot.name!r} has no URDF (urdf_path); MujocoPlant compiles it")
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for tag in ("transmission", "gazebo", "mujoco"):
        for el in root.findall(tag):
            root.remove(el)
    keep = set(robot.joint_names)
    urdf_moving = {j.get("name") for j in root.findall("joint") if j.get("type") in _MOVING}
    missing = keep - urdf_moving
    if missing:
        raise SimulationError(
            f"joints {sorted(missing)} of robot {robot.name!r} are not moving joints of its URDF"
        )
    locked = robot.locked_joints
    for joint in root.findall("joint"):
        for mimic in joint.findall("mimic"):  # pin.buildModelFromUrdf ignores <mimic>: a free joint
            joint.remove(mimic)
        name = joint.get("name", "")
        if joint.get("type") in _MOVING and name not in keep:
            # a joint the Robot locked (pin.buildReducedModel), at its value (default 0, the neutral)
            _fix_joint(joint, float(np.ravel(locked.get(name, 0.0))[0]))
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(
        extension,
        "compiler",
        angle="radian",
        discardvisual="true",
        fusestatic="true",
        balanceinertia="false",
        inertiafromgeom="false",
        strippath="true",
    )
    return ET.tostring(root, encoding="unicode")


def _add_payload(spec: mujoco.MjSpec, robot: Robot) -> None:
    """The payload as a body on its frame, a child of the body of the frame's parent joint."""
    payload = robot.payload
    if payload is None or payload.mass == 0.0:
        return
    model = robot.model
    frame = model.frames[robot.frame_id(payload.frame or robot.tip_frame)]
    joint_name = model.names[frame.parentJoint]
    if frame.parentJoint == 0:
        raise SimulationError(f"payload frame {frame.name!r} is fixed to the world; nothing carries it")
    placement = frame.placement  # frame in the parent joint's frame = the joint's child link frame
    quat = pin.Quaternion(placement.rotation)
    body = spec.joint(joint_name).parent.add_body(
        name=_PAYLOAD_BODY,
        pos=placement.translation.copy(),
        quat=[quat.w, quat.x, quat.y, quat.z],
    )
    I = np.asarray(payload.inertia, float)
    body.explicitinertial = True
    body.mass = payload.mass
    body.ipos = np.asarray(payload.com, float).copy()
    if np.any(I - np.diag(np.diag(I))):
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    else:  # diagonal (a point mass too, which fullinertia refuses)
        body.inertia = np.diag(I).copy()


def mujoco_spec(robot: Robot, *, physics_dt: float = 1e-3, friction: bool = True) -> mujoco.MjSpec:
    r"""The ``mujoco.MjSpec`` of a Robot: its URDF plus payload, armature, friction, limits, gravity.

    Args:
        robot: an arc_pin :class:`~arc_pin.robots.Robot` loaded from a URDF.
        physics_dt: ``opt.timestep`` [s].
        friction: map viscous (``damping``) and Coulomb (``frictionloss``) friction; else both 0.

    Returns:
        the spec (edit it, then ``spec.compile()``), with one motor actuator per robot joint in the
        order of ``robot.joint_names``.
    """
    spec = mujoco.MjSpec.from_string(_urdf_xml(robot))
    _add_payload(spec, robot)
    viscous = robot.viscous if friction else np.zeros(robot.nv)
    coulomb = robot.coulomb if friction else np.zeros(robot.nv)
    limit = effort_limits(robot.effort_limit)  # <= 0 or not finite: no limit
    for i, name in enumerate(robot.joint_names):
        joint = spec.joint(name)
        joint.armature = float(robot.armature[i])
        joint.damping = [float(viscous[i])] + [0.0] * (len(joint.damping) - 1)
        joint.frictionloss = float(coulomb[i])
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        # MuJoCo's URDF reader turns <limit effort> into a joint force range; the actuator holds it
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act = spec.add_actuator(name=f"motor_{name}", target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_motor()
        if math.isfinite(limit[i]):
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-float(limit[i]), float(limit[i])]
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    spec.option.timestep = float(physics_dt)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = np.asarray(robot.model.gravity.linear, float).copy()
    spec.option.disableflags |= _DSBL.mjDSBL_CONTACT | _DSBL.mjDSBL_LIMIT | _DSBL.mjDSBL_AUTORESET
    return spec


class MujocoPlant:
    r"""A MuJoCo model driven by joint torques: the :class:`~arc_pin.protocols.Plant` protocol.

    Args:
        robot: an arc_pin :class:`~arc_pin.robots.Robot` (compiled from its URDF, see the module).
        physics_dt: MuJoCo's ``opt.timestep`` [s] (> 0); :meth:`step` takes ``dt / physics_dt``
            steps, which must be an integer.
        friction: map the robot's viscous and Coulomb friction (else both are 0).
        saturate: clip the commanded torque to ``±effortLimit`` (entries that are not finite and
            positive are not clipped); ``False`` also stops MuJoCo's own clamp
            (``mjDSBL_CLAMPCTRL``).
        verify: compare MuJoCo's and Pinocchio's forward dynamics once (see the module).

    Attributes:
        model: the compiled ``mujoco.MjModel`` (edit its options freely).
        data: its ``mujoco.MjData``.
        nu: number of inputs, one torque [N·m] per joint (in ``joint_names`` order).
        joint_names: the joints, in the order of ``q``, ``dq`` and ``u``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        physics_dt: float = 1e-3,
        friction: bool = True,
        saturate: bool = True,
        verify: bool = True,
    ):
        if not (isinstance(physics_dt, (int, float)) and math.isfinite(physics_dt) and physics_dt > 0):
            raise TimingError(f"physics_dt must be a positive finite time [s], got {physics_dt!r}")
        try:
            model = mujoco_spec(robot, physics_dt=physics_dt, friction=friction).compile()
        except ValueError as exc:  # MuJoCo's compiler errors
            raise SimulationError(f"MuJoCo cannot compile robot {robot.name!r}: {exc}") from None
        self._setup(model, robot.joint_names, saturate)
        self._q0 = robot.neutral()
        if verify:
            self._verify(robot, friction)

    @classmethod
    def from_model(
        cls, model: mujoco.MjModel, joint_names: Sequence[str] | None = None, *, saturate: bool = True
    ) -> MujocoPlant:
        r"""A plant over an existing ``MjModel`` (e.g. ``mujoco.MjModel.from_xml_path("arm.xml")``).

        The input ``u`` is ``data.ctrl`` (the model's actuators, in their order; saturated to the
        limited ``ctrlrange`` entries); ``q``, ``dq`` are the 1-DoF joints ``joint_names`` (default:
        all joints of the model, which must then all be hinges or slides). The model's own options
        (integrator, time step, contacts) are kept; ``saturate=False`` sets ``mjDSBL_CLAMPCTRL``
        on it.
        """
        names = joint_names
        if names is None:
            names = [model.joint(i).name for i in range(model.njnt)]
        plant = cls.__new__(cls)
        plant._setup(model, list(names), saturate)
        plant._q0 = plant._q_of(model.qpos0)
        return plant

    # -- construction ---------------------------------------------------------------------------
    def _setup(self, model: mujoco.MjModel, joint_names: list[str], saturate: bool) -> None:
        hinge_slide = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        ids = []
        for name in joint_names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise SimulationError(f"joint {name!r} is not in the MuJoCo model")
            if int(model.jnt_type[jid]) not in hinge_slide:
                raise SimulationError(f"joint {name!r} is not a hinge or slide joint (1 DoF)")
            ids.append(jid)
        self.model = model
        self.data = mujoco.MjData(model)
        self.joint_names = list(joint_names)
        self.nu = int(model.nu)
        self.nq = self.nv = len(ids)
        qadr = np.array([model.jnt_qposadr[j] for j in ids], dtype=int)
        vadr = np.array([model.jnt_dofadr[j] for j in ids], dtype=int)
        identity = model.nq == model.nv == len(ids) and np.array_equal(qadr, np.arange(len(ids)))
        identity = identity and np.array_equal(vadr, qadr)
        self._qadr: np.ndarray | None = None if identity else qadr
        self._vadr: np.ndarray | None = None if identity else vadr
        lo, hi = model.actuator_ctrlrange[:, 0].copy(), model.actuator_ctrlrange[:, 1].copy()
        limited = model.actuator_ctrllimited.astype(bool)
        self.effort_limit = np.where(limited, hi, np.inf)
        self._lo, self._hi = np.where(limited, lo, -np.inf), np.where(limited, hi, np.inf)
        self._clip = bool(saturate) and bool(limited.any())
        if not saturate:  # MuJoCo must not clamp either: the command is delivered as is
            model.opt.disableflags |= _DSBL.mjDSBL_CLAMPCTRL
        self._ushape = (self.nu,)
        self._last_dt, self._nstep = math.nan, 0
        self._warnings = self.data.warning.number  # a live view of MuJoCo's warning counters
        self._t = 0.0

    def _q_of(self, qpos: np.ndarray) -> np.ndarray:
        return qpos.copy() if self._qadr is None else qpos[self._qadr]

    def _dq_of(self, qvel: np.ndarray) -> np.ndarray:
        return qvel.copy() if self._vadr is None else qvel[self._vadr]

    def _set(self, q: np.ndarray, dq: np.ndarray) -> None:
        if self._qadr is None:
            self.data.qpos[:] = q
            self.data.qvel[:] = dq
        else:
            self.data.qpos[self._qadr] = q
            self.data.qvel[self._vadr] = dq

    def _verify(self, robot: Robot, friction: bool) -> None:
        """MuJoCo's q̈(q, q̇, u) against ``pin.aba`` at a seeded random state (frictionloss off)."""
        rng = np.random.default_rng(0)
        q = rng.uniform(-1.0, 1.0, self.nq)
        dq = rng.uniform(-1.0, 1.0, self.nv)
        u = rng.uniform(-1.0, 1.0, self.nu)
        viscous = robot.viscous if friction else np.zeros(self.nv)
        ref = pin.aba(robot.model, robot.model.createData(), q, dq, u - viscous * dq)
        saved = self.model.opt.disableflags
        self.model.opt.disableflags = saved | _DSBL.mjDSBL_FRICTIONLOSS
        try:
            self._set(q, dq)
            self.data.ctrl[:] = u
            mujoco.mj_forward(self.model, self.data)
            acc = self._dq_of(self.data.qacc)
        finally:
            self.model.opt.disableflags = saved
            mujoco.mj_resetData(self.model, self.data)
        err = float(np.abs(acc - ref).max())
        if not err <= _VERIFY_RTOL * max(1.0, float(np.abs(ref).max())):
            raise SimulationError(
                f"MuJoCo's model of robot {robot.name!r} differs from its pin.Model: joint "
                f"accelerations differ by {err:.3g} rad/s² at a random state (expected the URDF "
                f"{robot.urdf_path} to describe the model; inertias or locked joints edited in Python "
                "are not carried over). Pass verify=False to use the MuJoCo model anyway."
            )

    # -- the Plant protocol ---------------------------------------------------------------------
    def reset(self, t0: float, state0: object = None) -> None:
        """Set time ``t0`` [s] and state ``state0 = (q, dq)`` [rad, rad/s]; ``None``: neutral, at rest."""
        mujoco.mj_resetData(self.model, self.data)
        if state0 is None:
            q, dq = self._q0, np.zeros(self.nv)
        else:
            try:
                pair: tuple[object, ...] = tuple(state0)  # type: ignore[arg-type]
            except TypeError:
                raise ShapeError("state0 must be None or a pair (q, dq)") from None
            if len(pair) != 2:
                raise ShapeError(f"state0 must be None or a pair (q, dq), got {len(pair)} items")
            q, dq = np.asarray(pair[0], dtype=np.float64), np.asarray(pair[1], dtype=np.float64)
            if q.shape != (self.nq,) or dq.shape != (self.nv,):
                raise ShapeError(
                    f"state0 must be (q ({self.nq},), dq ({self.nv},)), got {q.shape} and {dq.shape}"
                )
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
                raise NonFiniteError(f"state0 must be finite, got q={q}, dq={dq}")
        self._set(q, dq)
        self._t = self.data.time = float(t0)

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """Torque actually applied: ``clip(u, ctrlrange)`` [N·m] (``u`` itself if not limited)."""
        if not self._clip:
            return u
        return np.minimum(np.maximum(u, self._lo), self._hi)

    def _steps(self, dt: float) -> int:
        if dt != self._last_dt:
            h = self.model.opt.timestep
            n = round(dt / h)
            if n < 1 or abs(n * h - dt) > 1e-9 * dt:
                raise TimingError(f"dt = {dt!r} s must be a whole number of MuJoCo steps of {h!r} s")
            self._last_dt, self._nstep = dt, n
        return self._nstep

    def step(self, t: float, u: np.ndarray, dt: float) -> None:
        """Integrate over ``[t, t + dt]`` with ``u`` [N·m] held: ``dt / physics_dt`` RK4 steps.

        Raises:
            ShapeError: ``u`` is not of shape (nu,).
            NonFiniteError: ``u`` is not finite or its norm exceeds MuJoCo's ``mjMAXVAL`` (1e10
                N·m; MuJoCo would silently replace a larger entry by 0).
            DivergenceError: MuJoCo reports a position, velocity or acceleration that is not finite
                or exceeds ``mjMAXVAL``.
            TimingError: ``dt`` is not a whole number of ``physics_dt``.
        """
        n = self._steps(dt)
        if u.shape != self._ushape:
            raise ShapeError(f"u must have shape ({self.nu},) [N·m], got {u.shape}")
        if not u @ u <= _MAXVAL * _MAXVAL:  # False for NaN and inf too
            raise NonFiniteError(f"u must be finite with |u| <= {_MAXVAL:g} N·m at t = {t} s, got {u}")
        d = self.data
        d.time = t
        d.ctrl[:] = u
        mujoco.mj_step(self.model, d, n)
        w = self._warnings
        if w[_BADQPOS] or w[_BADQVEL] or w[_BADQACC]:
            raise DivergenceError(
                f"MuJoCo reports a non-finite or huge (> {_MAXVAL:g}) position, velocity or "
                f"acceleration between t = {t} s and {t + dt} s",
                t=t,
                signal="dq",
            )
        self._t = t + dt

    def measure(self) -> Measurement:
        """The true joint positions [rad] and velocities [rad/s] (copies)."""
        return Measurement(self._q_of(self.data.qpos), self._dq_of(self.data.qvel))

    @property
    def state(self) -> np.ndarray:
        """The true state ``[q, dq]`` (nq + nv,) as a flat copy."""
        return np.concatenate((self._q_of(self.data.qpos), self._dq_of(self.data.qvel)))

    @property
    def time(self) -> float:
        """Time [s] at the end of the last step (or of the reset)."""
        return self._t
