r"""The kinematic structure of a description: continuous, mimic and locked joints, bases.

:func:`build_kinematics` builds the Pinocchio model from the text of
:func:`arc_pin.robots.urdf.pinocchio_xml` and reduces it:

* a former ``continuous`` joint gets position limits :math:`\mp\infty`: a revolute joint on the
  unwrapped angle, :math:`n_q = n_v`, with the same :math:`M, C, G` and regressors as Pinocchio's
  (cos, sin) joint ``JointModelRUBX`` (tested);
* mimic joints and the joints they mimic are locked (Pinocchio 4.1's ``aba`` and
  ``computeJointTorqueRegressor`` refuse ``JointModelMimic``), as are the ``lock_joints``, by
  ``pin.buildReducedModel`` at the mimicked joint's neutral value clipped into its limits
  (the mimic joint at multiplier·q + offset): their bodies merge into their parents. A joint
  mimicked only by fixed joints (talos_arm's gripper drive) is locked too, as a gripper, unless
  ``keep_mimic=True``, which keeps it (and raises only for moving mimic joints);
* a floating or planar joint left unlocked (:class:`FloatingBaseError`), any other joint that is not
  1-DoF (:class:`JointError`) or nothing left moving (:class:`NoMovingJointError`) is refused.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from arc_pin.errors import (
    FloatingBaseError,
    JointError,
    MimicJointError,
    NoMovingJointError,
    NonFiniteError,
    ShapeError,
    URDFError,
)
from arc_pin.robots import urdf as _urdf

__all__ = ["ROOT_JOINT", "Kinematics", "build_kinematics"]

_log = logging.getLogger("arc_pin.robots")

#: name of the free-flyer root joint of an example-robot-data robot with a floating base
ROOT_JOINT = "root_joint"


@dataclass(frozen=True)
class Kinematics:
    """The full model Pinocchio parsed, the reduced model and how it was reduced.

    Attributes:
        full: the model of every joint (continuous ones unbounded).
        model: ``full`` with the locked joints removed (``pin.buildReducedModel``).
        locked: locked joint name -> value (the joint's nq numbers) [rad or m].
        lock_ids: joint indices of ``full`` that were locked.
        q_ref: the configuration of ``full`` the locked joints sit at.
        requested: the names of ``lock_joints`` (the rest of ``locked`` are mimic groups).
    """

    full: pin.Model
    model: pin.Model
    locked: dict[str, np.ndarray] = field(default_factory=dict)
    lock_ids: list[int] = field(default_factory=list)
    q_ref: np.ndarray = field(default_factory=lambda: np.zeros(0))
    requested: list[str] = field(default_factory=list)


def _build(xml: str, path: Path, free_flyer: bool) -> pin.Model:
    try:
        with _urdf.captured_stderr() as err:
            if free_flyer:
                model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer(), ROOT_JOINT)
            else:
                model = pin.buildModelFromXML(xml)
    except Exception as exc:  # Pinocchio raises plain RuntimeError/ValueError
        raise URDFError(
            f"Pinocchio cannot parse URDF {str(path)!r}: {exc}\n{err.getvalue().strip()}"
        ) from None
    if err.getvalue().strip():
        _log.info("URDF parser messages for %s:\n%s", path.name, err.getvalue().strip())
    return model


def _free_flyer_model() -> pin.Model:
    m = pin.Model()
    m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), ROOT_JOINT)
    return m


def _joint_q(model: pin.Model, name: str) -> slice:
    j = model.joints[model.getJointId(name)]
    return slice(j.idx_q, j.idx_q + j.nq)


def _user_locks(lock_joints) -> dict:
    """``lock_joints`` as a dict name -> value or ``None`` (neutral clipped into the limits)."""
    if lock_joints is None:
        return {}
    if isinstance(lock_joints, Mapping):
        return dict(lock_joints)
    if isinstance(lock_joints, str):
        return {lock_joints: None}
    return dict.fromkeys(lock_joints)


def _lock_values(
    model: pin.Model, desc: _urdf.Description, user: dict, keep_mimic: bool, what: str
) -> dict[str, np.ndarray]:
    """Name -> locked value (joint's nq) of every joint to remove, mimic groups included."""
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    neutral = np.clip(pin.neutral(model), lo, hi)
    values: dict[str, np.ndarray] = {}
    for name, value in user.items():
        if not model.existJointName(name) or name == "universe":
            raise JointError(
                f"{what}: cannot lock {name!r}, not a moving joint; joints: {list(model.names)[1:]}"
            )
        sl = _joint_q(model, name)
        if value is None:
            values[name] = neutral[sl].copy()
            continue
        v = np.atleast_1d(np.asarray(value, dtype=float))
        if v.shape != (sl.stop - sl.start,):
            raise ShapeError(
                f"{what}: lock value of {name!r} must have {sl.stop - sl.start} entries, got {v.shape}"
            )
        if not np.all(np.isfinite(v)):
            raise NonFiniteError(f"{what}: lock value of {name!r} must be finite, got {v}")
        if np.any(v < lo[sl]) or np.any(v > hi[sl]):
            raise JointError(
                f"{what}: lock value {v.tolist()} of {name!r} is outside its limits [{lo[sl]}, {hi[sl]}]"
            )
        values[name] = v
    mimic = _urdf.mimic_joints(desc)
    if keep_mimic:
        if mimic:
            pairs = ", ".join(f"{s} mimics {m}" for s, (m, _, _) in mimic.items())
            raise MimicJointError(
                f"{what} has mimic joints ({pairs}): Pinocchio 4.1 cannot simulate or regress mimic joints "
                "(aba and computeJointTorqueRegressor refuse JointModelMimic), and driving them as "
                "independent joints would be a different robot. Load without keep_mimic/keep_fingers (they "
                "are then locked at their neutral value) or lock them where you want: "
                "lock_joints={'<joint>': value}"
            )
        return values
    auto = []
    for master in _urdf.mimicked_joints(desc):  # a gripper's drive, also when only fixed joints mimic it
        if master not in values and model.existJointName(master):
            values[master] = neutral[_joint_q(model, master)].copy()
            auto.append(master)
    for slave, (master, mult, off) in mimic.items():
        if slave not in values and model.existJointName(slave):
            sl = _joint_q(model, slave)
            v = mult * values[master] + off if master in values else neutral[sl]
            values[slave] = np.clip(v, lo[sl], hi[sl])
            auto.append(slave)
    if auto:
        _log.info(
            "%s: mimic joints and the joints they mimic are locked (Pinocchio 4.1 cannot simulate them): %s",
            what,
            {n: values[n].tolist() for n in auto},
        )
    return values


def _check_joints(model: pin.Model, what: str, locked: Sequence[str]) -> None:
    for i in range(1, model.njoints):
        j, name = model.joints[i], model.names[i]
        short = j.shortname()
        if short in ("JointModelFreeFlyer", "JointModelPlanar"):
            kind = "floating (6-DoF free-flyer)" if short == "JointModelFreeFlyer" else "planar (3-DoF)"
            raise FloatingBaseError(
                f"{what}: joint {name!r} is a {kind} base; arc_pin simulates fixed-base arms. Bolt the base "
                f"to the world by locking it (lock_joints=[{name!r}] / --lock-joint {name}; a mobile "
                "manipulator's wheels and torso too), or load the arm's own URDF (its sub-chain)"
            )
        if j.nq != 1 or j.nv != 1:
            raise JointError(f"{what}: joint {name!r} ({short}, nq={j.nq}, nv={j.nv}) is not a 1-DoF joint")
    if model.njoints <= 1:
        raise NoMovingJointError(
            f"{what} has no moving joint (every joint is fixed or locked; locked: {sorted(locked)}); "
            "expected at least one revolute, continuous or prismatic joint"
        )


def build_kinematics(
    xml: str,
    desc: _urdf.Description,
    *,
    name: str,
    free_flyer: bool = False,
    lock_joints: Sequence[str] | Mapping[str, float | Sequence[float]] | None = None,
    keep_mimic: bool = False,
) -> Kinematics:
    """Build, unbound, lock and check (see the module docstring).

    Args:
        xml: the text of :func:`arc_pin.robots.urdf.pinocchio_xml`.
        desc: the description it came from (continuous and mimic joints).
        name: the robot's name for the messages.
        free_flyer: add a free-flyer root joint :data:`ROOT_JOINT` (example-robot-data's floating bases).
        lock_joints: names, or name -> value; see :func:`arc_pin.robots.load_robot`.
        keep_mimic: do not lock mimic groups; :class:`MimicJointError` if a moving joint mimics another.
    """
    what = f"robot {name!r}"
    user = _user_locks(lock_joints)
    requested = list(user)
    bolted: dict[str, np.ndarray] = {}
    identity = pin.neutral(_free_flyer_model())
    root = user.get(ROOT_JOINT)
    if (
        free_flyer
        and ROOT_JOINT in user
        and (root is None or np.array_equal(np.asarray(root, float), identity))
    ):
        # locking the free-flyer at the identity is building without it (and avoids a
        # buildReducedModel failure on files whose joint and link names coincide)
        free_flyer = False
        bolted[ROOT_JOINT] = identity
        del user[ROOT_JOINT]
    full = _build(xml, desc.path, free_flyer)
    for j in desc.robot.joints:  # the unwrapped angle of a continuous joint has no position limit
        if j.type == "continuous" and full.existJointName(j.name):
            sl = _joint_q(full, j.name)
            full.lowerPositionLimit[sl] = -np.inf
            full.upperPositionLimit[sl] = np.inf
    locks = _lock_values(full, desc, user, keep_mimic, what)
    lock_ids = sorted(full.getJointId(n) for n in locks)
    q_ref = np.clip(pin.neutral(full), full.lowerPositionLimit, full.upperPositionLimit)
    for n, v in locks.items():
        q_ref[_joint_q(full, n)] = v
    if not pin.isNormalized(full, q_ref, 1e-9):
        raise JointError(
            f"{what}: the lock values { ({n: v.tolist() for n, v in locks.items()}) } are not a valid "
            "configuration; expected a unit quaternion (x, y, z, qx, qy, qz, qw) for a free-flyer and a "
            "unit (cos, sin) for a planar joint"
        )
    try:
        model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full.copy()
    except ValueError as exc:  # e.g. a joint and a link with the same name
        raise JointError(f"{what}: Pinocchio cannot lock {sorted(locks)}: {exc}") from None
    _check_joints(model, f"{what} ({desc.path.name})", [*bolted, *locks])
    return Kinematics(full, model, {**bolted, **locks}, lock_ids, q_ref, requested)
