r"""Robot models: any URDF arm through Pinocchio, with payload, armature, friction and validation.

A :class:`Robot` wraps a ``pin.Model`` (the rigid-body description plus ``model.armature`` [kg·m²],
viscous friction ``model.damping`` [N·m·s/rad], Coulomb friction ``model.friction`` [N·m] and
``model.effortLimit`` [N·m]) and the geometry models a viewer needs. Each consumer makes its own
``pin.Data``: a Robot never hands out a shared one.

:func:`load_robot` accepts a bundled name (``urdf/``, e.g. ``"ucb_nsk_scara"``), an
example-robot-data arm (``"panda"``, ``"ur5"``, ...) or a URDF path. Every model is validated on load
(malformed file, non-finite or negative masses, physically inconsistent inertias, zero joint axes,
lower limit above upper); see :func:`validate_urdf` and :func:`check_model_inertias`.

The chapter-7 SCARA (Yao 1996, Fig. 7.1, eq. (7.80)) is ``load_robot("ucb_nsk_scara",
payload_mass=mp)``: its inertia matrix, armature included, is

.. math::

    M(q) = \begin{bmatrix} p_1 + 2 p_3 \cos q_2 & p_2 + p_3 \cos q_2 \\
                            p_2 + p_3 \cos q_2 & p_2 \end{bmatrix},\quad
    p_1 = 3.1623 + 0.194 m_p,\; p_2 = 0.1062 + 0.0644 m_p,\; p_3 = 0.17285 + 0.0864 m_p.
"""

from __future__ import annotations

import json
import math
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from arc_pin._paths import bundled_urdf_dir
from arc_pin.errors import (
    FrameError,
    InertiaError,
    JointError,
    NonFiniteError,
    ParameterError,
    RobotNotFoundError,
    ShapeError,
    URDFError,
)

__all__ = [
    "Payload",
    "Robot",
    "available_robots",
    "check_model_inertias",
    "load_robot",
    "pseudo_inertia_min_eigenvalue",
    "validate_urdf",
]

#: example-robot-data arms that load as fixed-base, nq == nv revolute chains (name -> default tip frame).
EXAMPLE_ROBOT_DATA_ARMS: dict[str, str] = {
    "panda": "panda_hand_tcp",
    "ur3": "tool0",
    "ur5": "tool0",
    "ur10": "tool0",
    "xarm7": "link_eef",
    "z1": "gripperMover",
    "talos_arm": "gripper_left_motor_single_link",
    "double_pendulum": "link2",
}

_PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
_JOINT_VECTORS = (
    "armature",
    "damping",
    "friction",
    "effortLimit",
    "velocityLimit",
    "lowerPositionLimit",
    "upperPositionLimit",
)
_MOVING_TYPES = {"revolute", "continuous", "prismatic"}
_INERTIA_TOL = 1e-12


# --------------------------------------------------------------------------------------------
# Payload
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Payload:
    """A rigid body carried by the robot, merged into the inertia of its frame's parent joint.

    Attributes:
        mass: mass [kg], finite and >= 0 (0 means no payload).
        com: centre of mass (3,) [m], expressed in ``frame``.
        inertia: rotational inertia (3, 3) [kg·m²] about the centre of mass, axes of ``frame``.
        frame: name of a frame of the model; ``None`` means the robot's ``tip_frame``.
    """

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    frame: str | None = None

    def __post_init__(self):
        mass = float(self.mass)
        if not math.isfinite(mass):
            raise InertiaError(f"payload mass must be finite, got {self.mass!r}")
        if mass < 0.0:
            raise InertiaError(f"payload mass must be >= 0 kg, got {mass} kg")
        com = np.array(self.com, dtype=float)
        if com.shape != (3,):
            raise ShapeError(f"payload com must have shape (3,), got {com.shape}")
        inertia = np.array(self.inertia, dtype=float)
        if inertia.shape != (3, 3):
            raise ShapeError(f"payload inertia must have shape (3, 3), got {inertia.shape}")
        if not (np.all(np.isfinite(com)) and np.all(np.isfinite(inertia))):
            raise NonFiniteError("payload com and inertia must be finite")
        if np.abs(inertia - inertia.T).max() > 1e-12 * max(1.0, np.abs(inertia).max()):
            raise InertiaError(f"payload inertia must be symmetric, got\n{inertia}")
        # physical consistency (semi-definite: a point mass is allowed): eig(I) >= 0 and the
        # triangle inequalities, i.e. Sigma = tr(I)/2 * 1 - I >= 0.
        sigma = 0.5 * np.trace(inertia) * np.eye(3) - inertia
        tol = 1e-12 * max(1.0, np.abs(inertia).max())
        if np.linalg.eigvalsh(inertia).min() < -tol or np.linalg.eigvalsh(sigma).min() < -tol:
            raise InertiaError(
                "payload inertia is not physically consistent (expected a positive semi-definite "
                f"inertia satisfying the triangle inequalities), got\n{inertia}"
            )
        if mass == 0.0 and np.abs(inertia).max() > 0.0:
            raise InertiaError("a payload of zero mass must have zero inertia")
        com.setflags(write=False)
        inertia.setflags(write=False)
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "inertia", inertia)

    def to_inertia(self) -> pin.Inertia:
        """The payload as a ``pin.Inertia`` expressed in its frame."""
        return pin.Inertia(self.mass, self.com.copy(), self.inertia.copy())

    def dynamic_parameters(self) -> np.ndarray:
        """Pinocchio's 10 dynamic parameters of the payload in its frame (m, mc, I about the frame)."""
        return np.asarray(self.to_inertia().toDynamicParameters(), dtype=float).ravel()

    def scaled(self, mass: float) -> Payload:
        """The same body law (com, inertia per kilogram) with another mass [kg]."""
        if self.mass > 0:
            inertia = self.inertia * (float(mass) / self.mass)
        else:
            inertia = np.zeros((3, 3))
        return Payload(float(mass), self.com, inertia, self.frame)


# --------------------------------------------------------------------------------------------
# Robot
# --------------------------------------------------------------------------------------------
class Robot:
    """A robot arm: a ``pin.Model`` with friction, armature, effort limits, geometry and metadata.

    Attributes:
        name: robot name.
        model: the ``pin.Model`` (payload, if any, already merged into the inertias; armature in
            ``model.armature`` [kg·m²], viscous friction in ``model.damping`` [N·m·s/rad], Coulomb
            friction in ``model.friction`` [N·m], effort limits in ``model.effortLimit`` [N·m]).
        urdf_path: the URDF file, or ``None``.
        package_dirs: folders used to resolve ``package://`` URIs of the meshes.
        tip_frame: default end-effector frame (the default payload site).
        payload: the payload merged into ``model``, or ``None``.
        bare_model: the same model without payload (used by parameter spaces for φ0).
        payload_law: the default payload body (per kilogram) used by ``payload_mass=`` and by the
            ``"payload"`` parameter space: a :class:`Payload` of mass 1 kg.
        metadata: JSON-able data the URDF cannot carry (e.g. ``encoder_counts_per_rev``).
    """

    def __init__(
        self,
        name: str,
        model: pin.Model,
        *,
        urdf_path: Path | None = None,
        package_dirs: Sequence[str] = (),
        tip_frame: str | None = None,
        payload: Payload | None = None,
        bare_model: pin.Model | None = None,
        payload_law: Payload | None = None,
        metadata: dict | None = None,
        geometry_factory: Callable[[pin.Model], tuple] | None = None,
    ):
        self.name = name
        self.model = model
        self.urdf_path = urdf_path
        self.package_dirs = list(package_dirs)
        self.tip_frame = tip_frame if tip_frame is not None else _default_tip_frame(model)
        if not model.existFrame(self.tip_frame):
            raise FrameError(
                f"tip frame {self.tip_frame!r} is not a frame of robot {name!r}; "
                f"frames: {[f.name for f in model.frames]}"
            )
        self.payload = payload
        self.bare_model = bare_model if bare_model is not None else model.copy()
        self.payload_law = payload_law if payload_law is not None else Payload(1.0, frame=self.tip_frame)
        self.metadata = dict(metadata or {})
        self._geometry_factory = geometry_factory
        self._geometry: tuple | None = None

    # --- sizes and names --------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Configuration size."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Velocity size (number of actuated joints for the arms we target)."""
        return self.model.nv

    @property
    def nb(self) -> int:
        """Number of moving bodies, ``njoints - 1``."""
        return self.model.njoints - 1

    @property
    def joint_names(self) -> list[str]:
        """Names of the moving joints, in Pinocchio's order."""
        return [self.model.names[i] for i in range(1, self.model.njoints)]

    @property
    def effort_limit(self) -> np.ndarray:
        """Torque limits (nv,) [N·m], ``model.effortLimit``."""
        return np.array(self.model.effortLimit, dtype=float)

    @property
    def velocity_limit(self) -> np.ndarray:
        """Speed limits (nv,) [rad/s], ``model.velocityLimit``."""
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertias reflected to the joints (nv,) [kg·m²]."""
        return np.array(self.model.armature, dtype=float)

    @property
    def viscous(self) -> np.ndarray:
        """Viscous friction coefficients (nv,) [N·m·s/rad]."""
        return np.array(self.model.damping, dtype=float)

    @property
    def coulomb(self) -> np.ndarray:
        """Coulomb friction levels (nv,) [N·m]."""
        return np.array(self.model.friction, dtype=float)

    def neutral(self) -> np.ndarray:
        """The neutral configuration (nq,) [rad]."""
        return pin.neutral(self.model)

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``; :class:`FrameError` listing the frames if it does not exist."""
        if not self.model.existFrame(name):
            raise FrameError(
                f"frame {name!r} does not exist in robot {self.name!r}; "
                f"frames: {[f.name for f in self.model.frames]}"
            )
        return self.model.getFrameId(name)

    # --- geometry (built lazily: meshes are slow to load) -----------------------------------
    def _load_geometry(self) -> tuple:
        if self._geometry is None:
            if self._geometry_factory is None:
                self._geometry = (None, None)
            else:
                self._geometry = self._geometry_factory(self.model)
        return self._geometry

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """Visual ``pin.GeometryModel`` (built on first access), or ``None``."""
        return self._load_geometry()[0]

    @property
    def collision_model(self) -> pin.GeometryModel | None:
        """Collision ``pin.GeometryModel`` (built on first access), or ``None``."""
        return self._load_geometry()[1]

    # --- payload ----------------------------------------------------------------------------
    def with_payload(self, payload: Payload | None) -> Robot:
        """A new Robot (own ``pin.Model`` copy) carrying ``payload`` instead of the current one.

        The new model is ``bare_model`` plus the payload, with the armature, friction, limits and
        gravity of the current ``model`` (edits of those on ``model`` carry over; edits of link
        inertias on ``model`` do not: edit ``bare_model`` for those).

        Args:
            payload: the payload body; ``None`` (or zero mass) gives the bare robot.
        """
        model = self.bare_model.copy()
        # joint-wise data edited on self.model since loading carry over (inertias come from bare_model)
        for attr in _JOINT_VECTORS:
            getattr(model, attr)[:] = getattr(self.model, attr)
        model.gravity = pin.Motion(self.model.gravity)
        if payload is not None:
            frame = payload.frame or self.tip_frame
            payload = Payload(payload.mass, payload.com, payload.inertia, frame)
            _attach_payload(model, payload)
        new = Robot(
            self.name,
            model,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
            tip_frame=self.tip_frame,
            payload=payload,
            bare_model=self.bare_model.copy(),
            payload_law=self.payload_law,
            metadata=self.metadata,
            geometry_factory=self._geometry_factory,
        )
        new._geometry = self._geometry
        return new

    def with_payload_mass(self, mass: float) -> Robot:
        """A new Robot carrying this robot's payload law scaled to ``mass`` [kg]."""
        return self.with_payload(self.payload_law.scaled(mass))

    def copy(self) -> Robot:
        """A deep copy (own ``pin.Model``)."""
        return self.with_payload(self.payload)

    def __repr__(self) -> str:
        mp = None if self.payload is None else self.payload.mass
        return f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, tip_frame={self.tip_frame!r}, payload={mp})"


def _attach_payload(model: pin.Model, payload: Payload) -> None:
    if not model.existFrame(payload.frame):
        raise FrameError(
            f"payload frame {payload.frame!r} does not exist; frames: {[f.name for f in model.frames]}"
        )
    fid = model.getFrameId(payload.frame)
    frame = model.frames[fid]
    placement = frame.placement
    model.appendBodyToJoint(frame.parentJoint, payload.to_inertia(), placement)
    if not model.existFrame("payload"):
        model.addBodyFrame("payload", frame.parentJoint, placement, fid)


def _default_tip_frame(model: pin.Model) -> str:
    last = model.njoints - 1
    best = model.names[last]
    for f in model.frames:
        if f.parentJoint == last and f.type == pin.FrameType.BODY:
            best = f.name
    return best


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------
def pseudo_inertia_min_eigenvalue(inertia: pin.Inertia | tuple) -> float:
    r"""Smallest eigenvalue of the 4×4 pseudo-inertia matrix [kg·m²]; > 0 means physically consistent.

    .. math::

        J = \begin{bmatrix} \Sigma & m c \\ m c^T & m \end{bmatrix},\quad
        \Sigma = \tfrac12 \operatorname{tr}(\bar I)\,1 - \bar I

    with :math:`\bar I` the rotational inertia about the frame origin (Wensing et al. 2017, the
    matrix of ``pin.PseudoInertia``); :math:`J \succ 0` iff the mass is positive and the rotational
    inertia is positive definite and satisfies the triangle inequalities.

    Args:
        inertia: a ``pin.Inertia`` or a tuple ``(mass [kg], com (3,) [m], inertia about com (3, 3))``
            (the tuple form accepts inertias ``pin.Inertia`` refuses to build).
    """
    if isinstance(inertia, pin.Inertia):
        return float(np.linalg.eigvalsh(pin.PseudoInertia.FromInertia(inertia).toMatrix()).min())
    mass, com, Ic = inertia
    com = np.asarray(com, float)
    Io = np.asarray(Ic, float) + mass * (com @ com * np.eye(3) - np.outer(com, com))
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(Io) * np.eye(3) - Io
    J[:3, 3] = J[3, :3] = mass * com
    J[3, 3] = mass
    return float(np.linalg.eigvalsh(J).min())


def _report(problems: list[str], strict: bool, what: str) -> None:
    if not problems:
        return
    msg = (
        f"{what}: {len(problems)} inertia(s) are not physically consistent (expected a positive "
        "definite pseudo-inertia: mass > 0, rotational inertia positive definite and satisfying the "
        "triangle inequalities):\n  " + "\n  ".join(problems)
    )
    if strict:
        raise InertiaError(msg + "\n(pass strict=False to load with a warning)")
    warnings.warn(msg, stacklevel=3)


def _floats(text: str | None, n: int, what: str) -> list[float]:
    if text is None:
        raise URDFError(f"{what}: missing value, expected {n} number(s)")
    try:
        vals = [float(x) for x in text.split()]
    except ValueError:
        raise URDFError(f"{what}: expected {n} number(s), got {text!r}") from None
    if len(vals) != n:
        raise URDFError(f"{what}: expected {n} number(s), got {text!r}")
    return vals


def validate_urdf(path: str | os.PathLike, *, strict: bool = True) -> ET.Element:
    """Check a URDF file before Pinocchio parses it; return the XML root.

    Hard errors (always raised): missing file (:class:`RobotNotFoundError`), malformed XML or
    unreadable numbers (:class:`URDFError`), non-finite or negative link mass, non-finite inertia
    (:class:`InertiaError`), zero joint axis or ``lower > upper`` (:class:`JointError`).
    Physically inconsistent link inertias (pseudo-inertia not positive definite; a massless link
    with zero inertia is allowed) raise :class:`InertiaError` if ``strict`` else warn.
    """
    path = Path(path)
    if not path.is_file():
        raise RobotNotFoundError(f"URDF file {str(path)!r} does not exist (expected a readable .urdf file)")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(f"URDF file {str(path)!r} is not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise URDFError(f"URDF file {str(path)!r}: root element is <{root.tag}>, expected <robot>")
    problems: list[str] = []
    for link in root.findall("link"):
        lname = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass_el = inertial.find("mass")
        if mass_el is None:
            raise URDFError(f"link {lname!r}: <inertial> without <mass>")
        (mass,) = _floats(mass_el.get("value"), 1, f"link {lname!r} mass")
        if not math.isfinite(mass):
            raise InertiaError(f"link {lname!r}: mass is {mass}, expected a finite positive number [kg]")
        if mass < 0:
            raise InertiaError(f"link {lname!r}: mass is {mass} kg, expected a positive mass")
        in_el = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        vals = {}
        for k in keys:
            raw = None if in_el is None else in_el.get(k)
            vals[k] = 0.0 if raw is None else _floats(raw, 1, f"link {lname!r} inertia {k}")[0]
        if not all(math.isfinite(v) for v in vals.values()):
            raise InertiaError(
                f"link {lname!r}: inertia {vals} is not finite, expected finite numbers [kg·m²]"
            )
        inertia = np.array(
            [
                [vals["ixx"], vals["ixy"], vals["ixz"]],
                [vals["ixy"], vals["iyy"], vals["iyz"]],
                [vals["ixz"], vals["iyz"], vals["izz"]],
            ]
        )
        if mass == 0.0 and not inertia.any():
            continue  # massless link (a frame): allowed
        if mass == 0.0:
            problems.append(f"link {lname!r}: mass 0 kg with non-zero inertia")
            continue
        ev = pseudo_inertia_min_eigenvalue((mass, np.zeros(3), inertia))
        if not ev > _INERTIA_TOL * max(1.0, mass):
            off = [vals["ixy"], vals["ixz"], vals["iyz"]]
            problems.append(
                f"link {lname!r}: mass {mass} kg, inertia diag {np.diag(inertia).tolist()} "
                f"off-diag {off}, pseudo-inertia min eigenvalue {ev:.3g}"
            )
    for joint in root.findall("joint"):
        jname = joint.get("name", "?")
        jtype = joint.get("type")
        if jtype not in _MOVING_TYPES:
            continue
        axis_el = joint.find("axis")
        if axis_el is not None:
            axis = np.array(_floats(axis_el.get("xyz"), 3, f"joint {jname!r} axis"))
            if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-12:
                raise JointError(
                    f"joint {jname!r}: axis is {axis.tolist()}, expected a finite non-zero vector"
                )
        lim = joint.find("limit")
        if lim is not None and jtype != "continuous":
            lo = lim.get("lower")
            hi = lim.get("upper")
            lo = 0.0 if lo is None else _floats(lo, 1, f"joint {jname!r} lower limit")[0]
            hi = 0.0 if hi is None else _floats(hi, 1, f"joint {jname!r} upper limit")[0]
            if lo > hi:
                raise JointError(
                    f"joint {jname!r}: lower limit {lo} is above upper limit {hi}, expected lower <= upper"
                )
            for key in ("effort", "velocity"):
                raw = lim.get(key)
                if raw is not None:
                    (val,) = _floats(raw, 1, f"joint {jname!r} {key} limit")
                    if not (math.isfinite(val) and val >= 0):
                        raise JointError(
                            f"joint {jname!r}: {key} limit is {val}, expected a finite value >= 0"
                        )
    _report(problems, strict, f"URDF {path.name}")
    return root


def check_model_inertias(model: pin.Model, *, strict: bool = True, what: str = "model") -> None:
    """Check every moving body of a ``pin.Model`` (after fixed links are merged).

    Non-finite inertias raise :class:`InertiaError`; a non-positive mass or a pseudo-inertia that is
    not positive definite raises if ``strict``, else warns.
    """
    problems = []
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        params = np.asarray(inertia.toDynamicParameters()).ravel()
        if not np.all(np.isfinite(params)):
            raise InertiaError(f"{what}: body of joint {model.names[i]!r} has non-finite inertia {params}")
        if not inertia.mass > 0:
            problems.append(f"body of joint {model.names[i]!r}: mass {inertia.mass} kg (expected > 0)")
            continue
        ev = pseudo_inertia_min_eigenvalue(inertia)
        if not ev > _INERTIA_TOL * max(1.0, inertia.mass):
            problems.append(f"body of joint {model.names[i]!r}: pseudo-inertia min eigenvalue {ev:.3g}")
    _report(problems, strict, what)


def _check_model_joints(model: pin.Model, what: str) -> None:
    for i in range(1, model.njoints):
        j = model.joints[i]
        if j.nq != j.nv:
            raise JointError(
                f"{what}: joint {model.names[i]!r} has nq={j.nq} != nv={j.nv}; arc_pin targets "
                "revolute/prismatic chains (replace continuous joints by revolute ones)"
            )
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    bad = np.nonzero(lo > hi)[0]
    if bad.size:
        raise JointError(f"{what}: lower position limit above upper at q indices {bad.tolist()}")


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------
def available_robots() -> list[str]:
    """Names accepted by :func:`load_robot`: bundled robots first, then example-robot-data arms."""
    bundled = sorted(p.stem for p in bundled_urdf_dir().glob("*.urdf"))
    return bundled + [n for n in EXAMPLE_ROBOT_DATA_ARMS if n not in bundled]


def _erd_urdf(name: str) -> tuple[Path, list[str]]:
    import example_robot_data as erd
    from example_robot_data.robots_loader import getModelPath

    cls = erd.ROBOTS[name]
    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    model_path = getModelPath(sub)
    path = Path(os.path.normpath(os.path.join(model_path, sub)))
    if name == "ur3" and path.name == "ur5_robot.urdf":
        # example-robot-data 5.0 maps "ur3" to its UR5 loader; its own ur3_robot.urdf sits beside it
        path = path.with_name("ur3_robot.urdf")
    return path, [os.path.normpath(os.path.join(model_path, "..", ".."))]


def _resolve(spec: str | os.PathLike) -> tuple[str, Path, list[str], str]:
    """-> (name, urdf path, package dirs, source kind)."""
    if isinstance(spec, os.PathLike) or (
        isinstance(spec, str) and (spec.endswith(".urdf") or os.sep in spec or "/" in spec)
    ):
        path = Path(spec).expanduser()
        if not path.is_file():
            raise RobotNotFoundError(
                f"URDF file {str(path)!r} does not exist (expected a readable .urdf file)"
            )
        p = path.resolve()
        # package://<pkg>/... meshes of a ROS layout <ws>/<pkg>/urdf/x.urdf resolve from an ancestor
        return path.stem, p, [str(d) for d in list(p.parents)[:4]], "path"
    if not isinstance(spec, str):
        raise RobotNotFoundError(f"robot spec must be a name or a path, got {type(spec).__name__}")
    bundled = bundled_urdf_dir() / f"{spec}.urdf"
    if bundled.is_file():
        return spec, bundled, [str(bundled_urdf_dir())], "bundled"
    if spec in EXAMPLE_ROBOT_DATA_ARMS:
        path, dirs = _erd_urdf(spec)
        return spec, path, dirs, "example-robot-data"
    raise RobotNotFoundError(f"unknown robot {spec!r}; expected a URDF path or one of {available_robots()}")


def _joint_vector(value, nv: int, what: str) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(nv, float(arr))
    if arr.shape != (nv,):
        raise ShapeError(f"{what} must be a scalar or have shape ({nv},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{what} must be finite, got {arr}")
    if np.any(arr < 0):
        raise ParameterError(f"{what} must be >= 0, got {arr}")
    return arr


def _sidecar(path: Path) -> dict:
    side = path.with_suffix(".json")
    if not side.is_file():
        return {}
    try:
        return json.loads(side.read_text())
    except json.JSONDecodeError as exc:
        raise URDFError(f"side-car file {str(side)!r} is not valid JSON: {exc}") from None


def load_robot(
    spec: str | os.PathLike,
    *,
    payload_mass: float | None = None,
    payload: Payload | None = None,
    strict: bool | None = None,
    keep_fingers: bool = False,
    armature=None,
    viscous=None,
    coulomb=None,
    tip_frame: str | None = None,
    package_dirs: Sequence[str] | None = None,
    geometry: bool = True,
) -> Robot:
    """Load and validate a robot arm.

    Args:
        spec: a bundled name (``available_robots()``), an example-robot-data arm name or a URDF path.
            A ``<name>.json`` side-car next to the URDF, if present, supplies what the URDF cannot
            carry (``armature``, ``tip_frame``, ``payload_law``, ``metadata``).
        payload_mass: attach the robot's payload law with this mass [kg] (for ``"ucb_nsk_scara"``
            the chapter-7 payload of (7.80): 0.24 m beyond joint 2, 0.0068 kg·m² per kg).
        payload: attach this :class:`Payload` instead (exclusive with ``payload_mass``).
        strict: physically inconsistent inertias raise :class:`InertiaError` if true, else warn.
            ``None`` (default): strict for a user URDF path, lenient for shipped models (bundled and
            example-robot-data), some of which fail the check.
        keep_fingers: for ``"panda"``, keep the two finger joints (default: locked with
            ``pin.buildReducedModel`` at their neutral position, a 7-DoF arm).
        armature: rotor inertia reflected to the joints, scalar or (nv,) [kg·m²]; overrides the file.
        viscous: viscous friction, scalar or (nv,) [N·m·s/rad]; overrides URDF ``<dynamics damping>``.
        coulomb: Coulomb friction, scalar or (nv,) [N·m]; overrides URDF ``<dynamics friction>``.
        tip_frame: default end-effector frame (payload site); default from the side-car or the
            last body frame of the last joint.
        package_dirs: folders to resolve ``package://`` mesh URIs (default: next to the URDF).
        geometry: build the visual/collision geometry (lazily, on first access).

    Returns:
        the validated :class:`Robot`.

    Raises:
        RobotNotFoundError: unknown name or missing file (the message lists the valid names).
        URDFError: malformed URDF or side-car.
        InertiaError: non-finite, negative or (strict) inconsistent masses/inertias.
        JointError: zero joint axis, lower limit above upper, continuous joints.
    """
    name, path, dirs, kind = _resolve(spec)
    if strict is None:
        strict = kind == "path"
    if package_dirs is not None:
        dirs = [str(d) for d in package_dirs] + dirs
    validate_urdf(path, strict=strict)
    side = _sidecar(path)
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # Pinocchio raises plain RuntimeError/ValueError
        raise URDFError(f"Pinocchio cannot parse URDF {str(path)!r}: {exc}") from None

    lock: list[int] = []
    if name == "panda" and kind == "example-robot-data" and not keep_fingers:
        lock = [model.getJointId(j) for j in _PANDA_FINGERS if model.existJointName(j)]
    full_model = model
    if lock:
        model = pin.buildReducedModel(full_model, lock, pin.neutral(full_model))
    _check_model_joints(model, f"robot {name!r}")
    nv = model.nv

    if "armature" in side:
        model.armature[:] = _joint_vector(side["armature"], nv, f"{path.name} side-car armature")
    for value, attr, what in (
        (armature, "armature", "armature [kg·m²]"),
        (viscous, "damping", "viscous friction [N·m·s/rad]"),
        (coulomb, "friction", "Coulomb friction [N·m]"),
    ):
        if value is not None:
            getattr(model, attr)[:] = _joint_vector(value, nv, what)
    for attr in ("armature", "damping", "friction"):
        _joint_vector(np.asarray(getattr(model, attr)), nv, f"model.{attr}")
    effort = np.asarray(model.effortLimit, float)
    if np.isnan(effort).any() or (effort < 0).any():
        raise JointError(f"robot {name!r}: effort limits {effort} must be >= 0 (inf = unlimited)")
    check_model_inertias(model, strict=strict, what=f"robot {name!r}")

    tip = tip_frame or side.get("tip_frame") or EXAMPLE_ROBOT_DATA_ARMS.get(name)
    if tip is not None and not model.existFrame(tip):
        if tip_frame is not None:
            raise FrameError(
                f"tip frame {tip!r} does not exist in robot {name!r}; "
                f"frames: {[f.name for f in model.frames]}"
            )
        tip = None
    tip = tip or _default_tip_frame(model)

    law_spec = side.get("payload_law")
    if law_spec is not None:
        law = Payload(
            1.0,
            law_spec.get("com", [0, 0, 0]),
            law_spec.get("inertia_per_kg", np.zeros((3, 3))),
            law_spec.get("frame", tip),
        )
    else:
        law = Payload(1.0, frame=tip)
    metadata = dict(side.get("metadata", {}))
    metadata.update(source=kind, urdf=str(path))
    if law_spec is not None:
        metadata["payload_law"] = law_spec

    factory = _geometry_factory(path, dirs, full_model, lock) if geometry else None
    robot = Robot(
        name,
        model,
        urdf_path=path,
        package_dirs=dirs,
        tip_frame=tip,
        payload=None,
        bare_model=model.copy(),
        payload_law=law,
        metadata=metadata,
        geometry_factory=factory,
    )
    if payload is not None and payload_mass is not None:
        raise ParameterError("give payload_mass or payload, not both")
    if payload_mass is not None:
        return robot.with_payload_mass(payload_mass)
    if payload is not None:
        return robot.with_payload(payload)
    return robot


def _geometry_factory(path: Path, dirs: list[str], full_model: pin.Model, lock: list[int]):
    def build(model: pin.Model):
        geoms = []
        for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
            try:
                geoms.append(pin.buildGeomFromUrdf(full_model, str(path), kind, package_dirs=dirs))
            except Exception as exc:
                warnings.warn(f"cannot build {kind} geometry of {path.name}: {exc}", stacklevel=3)
                geoms.append(None)
        if lock and all(g is not None for g in geoms):
            _, geoms = pin.buildReducedModel(full_model, geoms, lock, pin.neutral(full_model))
            geoms = list(geoms)
        return tuple(geoms)

    return build
