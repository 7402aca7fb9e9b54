r"""``load_robot``: any URDF arm as a validated fixed-base Pinocchio model with :math:`n_q = n_v`.

The path from a description to a :class:`~arc_pin.robots.robot.Robot`:

1. :func:`~arc_pin.robots.urdf.read_description` (xacro, yourdfpy, file-level checks, meshes);
2. Pinocchio builds the model from :func:`~arc_pin.robots.urdf.pinocchio_xml` (stderr captured);
   a former ``continuous`` joint gets position limits :math:`\mp\infty` (a revolute joint on the
   unwrapped angle; same :math:`M, C, G` and regressors as Pinocchio's (cos, sin) joint);
3. mimic joints and the joints they mimic, and the ``lock_joints``, are locked by
   ``pin.buildReducedModel`` (their bodies merge into their parents); a floating or planar joint
   left unlocked, a non-1-DoF joint or no moving joint at all is refused
   (:func:`~arc_pin.robots.joints.build_kinematics`);
4. armature, friction and the side-car JSON (what a URDF cannot carry);
5. the effort/velocity limits of 0 or none become ``inf`` (recorded in ``Robot.limits_given``);
6. the moving bodies are checked (and in lenient mode repaired) by :mod:`arc_pin.robots.inertia`.
"""

from __future__ import annotations

import json
import logging
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from arc_pin._checks import effort_limits
from arc_pin._paths import bundled_urdf_dir
from arc_pin.errors import (
    FrameError,
    NonFiniteError,
    ParameterError,
    RobotNotFoundError,
    ShapeError,
    URDFError,
)
from arc_pin.robots import urdf as _urdf
from arc_pin.robots.inertia import check_mass_matrix, check_model_inertias
from arc_pin.robots.joints import Kinematics, build_kinematics
from arc_pin.robots.robot import Payload, Robot

__all__ = ["EXAMPLE_ROBOT_DATA_ARMS", "available_robots", "example_robot_data_names", "load_robot"]

_log = logging.getLogger("arc_pin.robots")

#: example-robot-data arms offered by ``arc-pin list`` (name -> default tip frame).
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


@dataclass(frozen=True)
class _Source:
    name: str
    path: Path
    kind: str  # "bundled", "example-robot-data" or "path"
    free_flyer: bool = False


def available_robots() -> list[str]:
    """Names offered by ``arc-pin list``: bundled robots first, then example-robot-data arms.

    :func:`load_robot` also takes any other :func:`example_robot_data_names` entry and any URDF path.
    """
    bundled = sorted(p.stem for p in bundled_urdf_dir().glob("*.urdf"))
    return bundled + [n for n in EXAMPLE_ROBOT_DATA_ARMS if n not in bundled]


def example_robot_data_names() -> list[str]:
    """Every robot name example-robot-data's loaders know."""
    import example_robot_data as erd

    return list(erd.ROBOTS)


def _erd_source(name: str) -> _Source:
    import example_robot_data as erd
    from example_robot_data.robots_loader import getModelPath

    cls = erd.ROBOTS[name]
    if not cls.urdf_filename:
        raise URDFError(
            f"example-robot-data describes {name!r} by an SDF file ({cls.sdf_filename}), not a URDF; "
            "arc_pin reads URDF (and xacro) descriptions"
        )
    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    path = Path(os.path.normpath(os.path.join(getModelPath(sub), sub)))
    if name == "ur3" and path.name == "ur5_robot.urdf":
        # example-robot-data 5.0 maps "ur3" to its UR5 loader; its own ur3_robot.urdf sits beside it
        path = path.with_name("ur3_robot.urdf")
    return _Source(name, path, "example-robot-data", bool(cls.free_flyer))


def _resolve(spec: str | os.PathLike) -> _Source:
    if isinstance(spec, os.PathLike) or (
        isinstance(spec, str) and (spec.endswith((".urdf", ".xacro")) or os.sep in spec or "/" in spec)
    ):
        path = Path(spec).expanduser()
        if not path.is_file():
            raise RobotNotFoundError(
                f"robot description {str(path)!r} does not exist (expected a readable .urdf or .xacro file)"
            )
        stem = path.name.split(".")[0]
        return _Source(stem, path.resolve(), "path")
    if not isinstance(spec, str):
        raise RobotNotFoundError(f"robot spec must be a name or a path, got {type(spec).__name__}")
    bundled = bundled_urdf_dir() / f"{spec}.urdf"
    if bundled.is_file():
        return _Source(spec, bundled, "bundled")
    if spec in example_robot_data_names():
        return _erd_source(spec)
    raise RobotNotFoundError(
        f"unknown robot {spec!r}; expected a URDF/xacro path, one of {available_robots()} or an "
        "example-robot-data name (arc_pin.robots.example_robot_data_names())"
    )


def _limit_vector(value, nv: int, what: str) -> np.ndarray:
    arr = np.array(value, dtype=float)
    arr = np.full(nv, float(arr)) if arr.ndim == 0 else arr
    if arr.shape != (nv,):
        raise ShapeError(f"{what} must be a scalar or have shape ({nv},), got {arr.shape}")
    if np.isnan(arr).any() or np.any(arr <= 0):
        raise ParameterError(f"{what} must be > 0 (inf = unlimited), got {arr}")
    return arr


def _set_limits(model: pin.Model, effort, velocity, what: str) -> dict[str, np.ndarray]:
    """URDF limits of 0 (or none) mean "not given": inf, recorded, warned; options override."""
    given = {}
    for key, attr, option, unit in (
        ("effort", "effortLimit", effort, "N·m or N"),
        ("velocity", "velocityLimit", velocity, "rad/s or m/s"),
    ):
        raw = np.asarray(getattr(model, attr), dtype=float)
        given[key] = np.isfinite(raw) & (raw > 0)
        getattr(model, attr)[:] = effort_limits(raw)  # the one rule: <= 0 or non-finite -> inf
        if option is not None:
            getattr(model, attr)[:] = _limit_vector(option, model.nv, f"{key}_limit [{unit}]")
            given[key] = np.ones(model.nv, bool)
    missing = {
        k: [model.names[i] for i in range(1, model.njoints) if not v[model.joints[i].idx_v]]
        for k, v in given.items()
    }
    if any(missing.values()):
        warnings.warn(
            f"{what}: no "
            + " and no ".join(f"{k} limit for joints {v}" for k, v in missing.items() if v)
            + " in the description (a URDF limit of 0 or none means 'not given'): loaded as unlimited (inf); "
            "give them with effort_limit=/velocity_limit= (the feasibility check asks for them)",
            stacklevel=3,
        )
    return given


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


def _joint_data(model: pin.Model, side: dict, where: str, *, armature, viscous, coulomb) -> None:
    """Armature (side-car, then option), viscous and Coulomb friction (URDF, then option), checked."""
    nv = model.nv
    if "armature" in side:
        model.armature[:] = _joint_vector(side["armature"], nv, f"{where} side-car armature")
    for value, attr, label in (
        (armature, "armature", "armature [kg·m²]"),
        (viscous, "damping", "viscous friction [N·m·s/rad]"),
        (coulomb, "friction", "Coulomb friction [N·m]"),
    ):
        if value is not None:
            getattr(model, attr)[:] = _joint_vector(value, nv, label)
    for attr in ("armature", "damping", "friction"):
        _joint_vector(np.asarray(getattr(model, attr)), nv, f"model.{attr}")


def _tip_frame(model: pin.Model, asked: str | None, catalogued: str | None, what: str) -> str | None:
    """The asked tip frame (must exist), else the catalogued one if it exists, else ``None``."""
    if asked is not None:
        if not model.existFrame(asked):
            raise FrameError(
                f"tip frame {asked!r} does not exist in {what}; frames: {[f.name for f in model.frames]}"
            )
        return asked
    return catalogued if catalogued is not None and model.existFrame(catalogued) else None


def _sidecar(path: Path) -> dict:
    side = path.with_name(path.name.split(".")[0] + ".json")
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
    lock_joints: Sequence[str] | Mapping[str, float | Sequence[float]] | None = None,
    keep_mimic: bool = False,
    keep_fingers: bool = False,
    xacro_args: Mapping[str, str] | None = None,
    package_dirs: Sequence[str | os.PathLike] | None = None,
    armature=None,
    viscous=None,
    coulomb=None,
    effort_limit=None,
    velocity_limit=None,
    tip_frame: str | None = None,
    geometry: bool = True,
) -> Robot:
    """Load and validate a fixed-base robot arm (``nq == nv``, 1-DoF joints).

    Args:
        spec: a bundled name (``available_robots()``), an example-robot-data name
            (``example_robot_data_names()``) or a ``.urdf`` / ``.xacro`` path. A ``<name>.json``
            side-car next to the URDF supplies what a URDF cannot carry (``armature``,
            ``tip_frame``, ``payload_law``, ``metadata``).
        payload_mass: attach the robot's payload law with this mass [kg] (for ``"ucb_nsk_scara"``
            the chapter-7 payload of (7.80): 0.24 m beyond joint 2, 0.0068 kg·m² per kg).
        payload: attach this :class:`Payload` instead (exclusive with ``payload_mass``).
        strict: a moving body that is not physically consistent raises :class:`InertiaError` if
            true; if false it is replaced by the nearest consistent one with a warning. ``None``
            (default): strict for a user path, lenient for shipped models.
        lock_joints: joint names (locked at their neutral value clipped into the limits) or a
            mapping name -> value [rad or m; a free-flyer takes 7 numbers], removed with
            ``pin.buildReducedModel`` (their bodies merge into their parents). An example-robot-data
            robot with a floating base has a free-flyer ``"root_joint"``: lock it to bolt the base.
        keep_mimic: by default mimic joints are locked with the joint they mimic (Pinocchio 4.1
            cannot simulate or regress them; a joint mimicked only by fixed joints, a gripper's
            drive, is locked too). ``True`` keeps them, and raises :class:`MimicJointError` if a
            moving joint mimics another.
        keep_fingers: the former name of ``keep_mimic`` (the Panda's fingers are a mimic pair).
        xacro_args: ``<xacro:arg>`` values for a xacro file.
        package_dirs: extra folders for ``package://`` and relative mesh names (searched first).
        armature: rotor inertia reflected to the joints, scalar or (nv,) [kg·m²]; overrides the file.
        viscous: viscous friction, scalar or (nv,) [N·m·s/rad]; overrides URDF ``<dynamics damping>``.
        coulomb: Coulomb friction, scalar or (nv,) [N·m]; overrides URDF ``<dynamics friction>``.
        effort_limit: torque/force limits, scalar or (nv,) [N·m or N], > 0; overrides the file.
        velocity_limit: speed limits, scalar or (nv,) [rad/s or m/s], > 0; overrides the file.
        tip_frame: default end-effector frame (payload site); default from the side-car or the
            last body frame of the last joint.
        geometry: build the visual/collision geometry (lazily, on first access).

    Raises:
        RobotNotFoundError: unknown name or missing file (the message lists the valid names).
        URDFError / XacroError: malformed description, failed xacro expansion, Pinocchio's parse error
            (with the parser's own messages), an SDF-only example-robot-data robot.
        InertiaError: non-finite or negative masses (naming the link), an inconsistent moving body
            (strict), a singular mass matrix.
        JointError: zero axis, lower limit above upper, unknown joint to lock;
            :class:`FloatingBaseError` for an unlocked floating/planar base,
            :class:`MimicJointError` for ``keep_mimic=True``,
            :class:`NoMovingJointError` when nothing moves.
    """
    if payload is not None and payload_mass is not None:
        raise ParameterError("give payload_mass or payload, not both")
    src = _resolve(spec)
    what = f"robot {src.name!r}"
    strict = src.kind == "path" if strict is None else bool(strict)
    desc = _urdf.read_description(src.path, xacro_args=xacro_args, package_dirs=package_dirs or ())
    xml = _urdf.pinocchio_xml(desc)  # continuous joints as revolute: what the model is built from
    text = _urdf.pinocchio_xml(desc, continuous_as_revolute=False)  # the description, meshes resolved
    kin = build_kinematics(
        xml,
        desc,
        name=src.name,
        free_flyer=src.free_flyer,
        lock_joints=lock_joints,
        keep_mimic=keep_mimic or keep_fingers,
    )
    model = kin.model

    side = _sidecar(src.path)
    _joint_data(model, side, src.path.name, armature=armature, viscous=viscous, coulomb=coulomb)
    given = _set_limits(model, effort_limit, velocity_limit, what)
    repairs = check_model_inertias(model, strict=strict, what=what)
    check_mass_matrix(
        model, np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit), what
    )

    tip = _tip_frame(model, tip_frame or side.get("tip_frame"), EXAMPLE_ROBOT_DATA_ARMS.get(src.name), what)
    law_spec = side.get("payload_law")
    metadata = dict(side.get("metadata", {}))
    metadata.update(source=src.kind, urdf=str(src.path))
    # what reproduces this model: load_robot(metadata["urdf"] or the name, **metadata["load_options"])
    metadata["load_options"] = {
        "lock_joints": {k: v.tolist() for k, v in kin.locked.items() if k in kin.requested} or None,
        "xacro_args": dict(xacro_args) if xacro_args else None,
        "package_dirs": [str(d) for d in package_dirs] if package_dirs else None,
        "strict": strict,
    }
    if repairs:  # a run on a repaired model says so
        metadata["inertia_repairs"] = [asdict(r) for r in repairs]
    if law_spec is not None:
        metadata["payload_law"] = law_spec
    if desc.missing_meshes:
        warnings.warn(
            f"{what}: {len(desc.missing_meshes)} mesh(es) not found (not drawn): {desc.missing_meshes[:5]}"
            f"{' ...' if len(desc.missing_meshes) > 5 else ''}; searched {list(desc.package_dirs)} "
            "(add folders with package_dirs= / --package-dir)",
            stacklevel=2,
        )
    robot = Robot(
        src.name,
        model,
        urdf_path=src.path,
        package_dirs=list(desc.package_dirs),
        tip_frame=tip,
        bare_model=model.copy(),
        metadata=metadata,
        geometry_factory=_geometry_factory(text, list(desc.package_dirs), kin) if geometry else None,
        limits_given=given,
        locked_joints=kin.locked,
        urdf_text=text,
        missing_meshes=desc.missing_meshes,
    )
    if law_spec is not None:
        law = Payload(
            1.0,
            law_spec.get("com", [0, 0, 0]),
            law_spec.get("inertia_per_kg", np.zeros((3, 3))),
            law_spec.get("frame", robot.tip_frame),
        )
        robot.payload_law = law
    if payload_mass is not None:
        return robot.with_payload_mass(payload_mass)
    if payload is not None:
        return robot.with_payload(payload)
    return robot


def _geometry_factory(xml: str, dirs: list[str], kin: Kinematics):
    """Build the visual and collision models of ``kin.full`` from ``xml``, reduced like ``kin.model``."""

    def build(_model: pin.Model) -> tuple:
        geoms: list = []
        for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
            try:
                with _urdf.captured_stderr() as err:
                    geoms.append(pin.buildGeomFromUrdfString(kin.full, xml, kind, package_dirs=dirs))
            except Exception as exc:
                warnings.warn(
                    f"cannot build the {kind} geometry: {exc} {err.getvalue().strip()}", stacklevel=3
                )
                geoms.append(None)
        if kin.lock_ids:  # each one reduced like the model (one may have failed to build)
            geoms = [
                g if g is None else pin.buildReducedModel(kin.full, g, kin.lock_ids, kin.q_ref)[1]
                for g in geoms
            ]
        return tuple(geoms)

    return build
