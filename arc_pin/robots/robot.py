r"""The :class:`Robot` value (a ``pin.Model`` with friction, armature, limits, geometry) and :class:`Payload`.

A :class:`Robot` wraps a ``pin.Model`` (the rigid-body description plus ``model.armature`` [kg·m²],
viscous friction ``model.damping`` [N·m·s/rad], Coulomb friction ``model.friction`` [N·m],
``model.effortLimit`` [N·m] and ``model.velocityLimit`` [rad/s]) and the geometry models a viewer
needs, built by Pinocchio for the very same (reduced) model. Each consumer makes its own ``pin.Data``:
a Robot never hands out a shared one. Robots are made by :func:`arc_pin.robots.load_robot`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from arc_pin.errors import FrameError, InertiaError, NonFiniteError, ShapeError

__all__ = ["Payload", "Robot"]

_JOINT_VECTORS = (
    "armature",
    "damping",
    "friction",
    "effortLimit",
    "velocityLimit",
    "lowerPositionLimit",
    "upperPositionLimit",
)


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
        limits_given: ``{"effort": (nv,) bool, "velocity": (nv,) bool}``: which joints had a limit in
            the description (a URDF limit of 0 or none means "not given"; loaded as ``inf``).
        locked_joints: joints removed by ``pin.buildReducedModel`` -> the value they are locked at
            (``lock_joints=``, mimic joints and the joints they mimic).
        urdf_text: the description as a URDF text (xacro expanded, mesh file names absolute,
            meshes not found dropped; continuous joints kept as in the file, which ``model`` treats
            as revolute joints without position limits), or ``None``. The geometry is built from it.
        missing_meshes: mesh names of the description that resolve to no file (not drawn).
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
        limits_given: Mapping[str, np.ndarray] | None = None,
        locked_joints: Mapping[str, np.ndarray] | None = None,
        urdf_text: str | None = None,
        missing_meshes: Sequence[str] = (),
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
        nv = model.nv
        given = dict(limits_given or {})
        self.limits_given = {
            k: np.array(given.get(k, np.ones(nv, bool)), dtype=bool) for k in ("effort", "velocity")
        }
        self.locked_joints = {k: np.array(v, dtype=float) for k, v in (locked_joints or {}).items()}
        self.urdf_text = urdf_text
        self.missing_meshes = list(missing_meshes)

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
        """Visual ``pin.GeometryModel`` of ``model`` (built on first access), or ``None``.

        Built by Pinocchio from :attr:`urdf_text` for the same reduced model (locked joints merged);
        each ``GeometryObject.meshPath`` is an absolute file path, ``meshScale`` and ``meshColor``
        (from the URDF ``<material>``) are set, ``parentJoint``/``parentFrame`` index ``model``.
        """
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
            limits_given=self.limits_given,
            locked_joints=self.locked_joints,
            urdf_text=self.urdf_text,
            missing_meshes=self.missing_meshes,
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
