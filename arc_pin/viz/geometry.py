"""What the viewer draws: the robot's geometry, simple-shape fall-backs, and the scene's overlays.

The robot is drawn from the Pinocchio visual ``GeometryModel`` that the robot's loader built for the
same model (``robot.visual_model``; no URDF is parsed here). A geometry object whose mesh file
cannot be read is never a silent hole: a warning names it and its link is drawn from the collision
geometry, else from simple shapes (a sphere at each joint, a cylinder along each link). The
overlays (ground grid, paths, payload sphere, force arrows) are meshcat objects built here; the
viewer only places them.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import ViewerError

__all__ = [
    "MESH_SUFFIXES",
    "arrow_parts",
    "drawable_visuals",
    "ground_grid",
    "mesh_files",
    "neutral_extent",
    "payload_geometry",
    "polyline",
    "stick_figure",
    "tinted",
    "translation",
]

#: Colors (RGBA in [0, 1]) of the overlays.
GHOST_RGBA = (0.25, 0.55, 1.0, 0.35)
PAYLOAD_RGBA = (0.95, 0.55, 0.1, 1.0)
STICK_RGBA = (0.55, 0.6, 0.68, 1.0)
ACTUAL_PATH_COLOR = 0xE03C1E
DESIRED_PATH_COLOR = 0x1E6EE0
FORCE_COLOR = 0xD4141E
GRID_COLOR = 0x8A8A8A
#: Density [kg/m³] used to size the sphere that shows a payload of known mass (steel).
PAYLOAD_DENSITY = 7800.0
#: Mesh file formats Meshcat draws from the file itself.
MESH_SUFFIXES = (".dae", ".obj", ".stl")


def _meshcat_geometry() -> Any:
    from arc_pin.viz.server import import_meshcat

    return import_meshcat().geometry


def translation(x: float, y: float, z: float) -> np.ndarray:
    """The 4x4 homogeneous transform of a pure translation (x, y, z) [m]."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def neutral_extent(model: Any) -> tuple[float, float]:
    """``(size, height)`` [m] of the robot at q = neutral.

    size: the largest distance of a joint or frame from the base (at least 0.2 m), the length scale
    of the camera, grid, arrows and simple shapes; height: the highest joint or frame above the base
    (at least 0).
    """
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    pts = np.array([p.translation for p in list(data.oMi) + list(data.oMf)])
    return max(0.2, float(np.linalg.norm(pts, axis=1).max())), max(0.0, float(pts[:, 2].max()))


def _child_offsets(model: Any) -> dict[int, list[np.ndarray]]:
    """Joint -> positions (in that joint's frame) [m] of its child joints and of its end frames."""
    children: dict[int, list[np.ndarray]] = {j: [] for j in range(model.njoints)}
    for c in range(1, model.njoints):
        children[model.parents[c]].append(model.jointPlacements[c].translation.copy())
    has_child = {model.parents[c] for c in range(1, model.njoints)}
    for f in model.frames:  # frames at the end of a chain (tool, tip) extend the last link
        if f.parentJoint > 0 and f.parentJoint not in has_child:
            if np.linalg.norm(f.placement.translation) > 1e-6:
                children[f.parentJoint].append(f.placement.translation.copy())
    return children


def stick_figure(model: Any, joints: set[int] | None = None, radius: float | None = None) -> Any:
    r"""Simple shapes for ``joints`` (all when None): a sphere at each joint, a cylinder to each child.

    A cylinder from joint j to a child at :math:`{}^{j}p_c` has its axis along :math:`{}^{j}p_c`,
    length :math:`\|{}^{j}p_c\|` and centre :math:`{}^{j}p_c/2`; the radius defaults to 3.5 % of
    the robot's size [m].
    """
    import coal
    import pinocchio as pin

    r = radius if radius is not None else 0.035 * neutral_extent(model)[0]
    gm = pin.GeometryModel()

    def add(name: str, joint: int, placement: Any, shape: Any) -> None:
        go = pin.GeometryObject(name, joint, placement, shape)
        go.meshColor = np.array(STICK_RGBA)
        gm.addGeometryObject(go)

    for j, offsets in _child_offsets(model).items():
        if j == 0 or (joints is not None and j not in joints):
            continue
        add(f"stick_{model.names[j]}_joint", j, pin.SE3.Identity(), coal.Sphere(1.4 * r))
        seen: list[np.ndarray] = []
        for k, p in enumerate(offsets):
            n = float(np.linalg.norm(p))
            if n < 1e-6 or any(np.linalg.norm(p - s) < 1e-6 for s in seen):
                continue
            seen.append(p)
            R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), p / n).toRotationMatrix()
            add(f"stick_{model.names[j]}_link{k}", j, pin.SE3(R, p / 2), coal.Cylinder(r, n))
    return gm


def _usable(go: Any) -> bool:
    """True if Meshcat can draw this geometry object (a readable mesh file, a primitive, a mesh)."""
    import coal

    p = go.meshPath
    if p and Path(p).suffix.lower() in MESH_SUFFIXES:
        return Path(p).is_file()
    if isinstance(go.geometry, coal.ShapeBase):
        return True
    return isinstance(go.geometry, coal.BVHModelBase) and go.geometry.num_vertices > 0


def _misplaced(go: Any, model: Any) -> bool:
    """True if ``go`` cannot hang on ``model``.

    That is: its joint is not one of the model's, or its parent frame (when it names one) belongs to
    another joint, as for a geometry model built before joints were locked.
    """
    if go.parentJoint >= model.njoints:
        return True
    f = go.parentFrame
    unset = f >= 2**63  # GeometryObject(name, joint, placement, shape) leaves the frame unset
    return not unset and (f >= len(model.frames) or model.frames[f].parentJoint != go.parentJoint)


def _check_belongs(gm: Any, model: Any, what: str, name: str) -> None:
    bad = [go.name for go in gm.geometryObjects if _misplaced(go, model)]
    if bad:
        raise ViewerError(
            f"the {what} model of robot {name!r} does not belong to its kinematic model: geometry "
            f"{bad[:3]} hangs on joints or frames of another model (expected the GeometryModel "
            f"built for the same model, e.g. reduced with the same locked joints)"
        )


def _readable(vm: Any, name: str) -> tuple[list[Any], set[int]]:
    """The drawable objects of ``vm`` and the joints of those whose mesh file cannot be read."""
    keep: list[Any] = []
    missing: set[int] = set()
    for go in vm.geometryObjects if vm is not None else []:
        if _usable(go):
            keep.append(go.copy())
            continue
        warnings.warn(
            f"arc_pin.viz: mesh file {go.meshPath!r} of {go.name!r} ({name}) cannot be read; "
            f"drawing that link from its collision geometry or simple shapes",
            stacklevel=4,
        )
        missing.add(go.parentJoint)
    return keep, missing


def drawable_visuals(robot: Any, model: Any, name: str) -> Any:
    """The geometry the viewer draws: visual geometry, else collision geometry, else simple shapes.

    A joint is substituted when one of its visual objects cannot be read, when the loader dropped
    meshes it could not find (``robot.missing_meshes``) and the joint has no visual left, or, for
    every joint, when there is no visual geometry at all.

    Args:
        robot: has ``visual_model`` and ``collision_model`` (Pinocchio GeometryModels or None),
            built for ``model``, and optionally ``missing_meshes`` (names of meshes not found).
        model: the robot's ``pin.Model``.
        name: the robot's name (for the warnings).

    Returns:
        A new ``pin.GeometryModel``; every substitution is announced by a warning naming the
        unreadable file or the missing model.

    Raises:
        ViewerError: a geometry model hangs on joints ``model`` does not have.
    """
    import pinocchio as pin

    vm, cm = robot.visual_model, robot.collision_model
    for gm, what in ((vm, "visual"), (cm, "collision")):
        if gm is not None:
            _check_belongs(gm, model, what, name)
    keep, missing = _readable(vm, name)
    every = set(range(1, model.njoints))
    dropped = list(getattr(robot, "missing_meshes", None) or [])
    bare = every - {go.parentJoint for go in keep} - missing
    if not keep and not missing:
        warnings.warn(
            f"arc_pin.viz: robot {name!r} has no visual geometry"
            + (f" (meshes not found: {dropped[:3]})" if dropped else " (its loader built none)")
            + "; drawing its collision geometry or simple shapes",
            stacklevel=3,
        )
        missing = every
    elif dropped and bare:
        warnings.warn(
            f"arc_pin.viz: meshes {dropped[:3]} of robot {name!r} were not found; drawing the links of "
            f"joints {sorted(model.names[j] for j in bare)} from collision geometry or simple shapes",
            stacklevel=3,
        )
        missing |= bare
    out = pin.GeometryModel()
    for go in keep + _substitutes(model, cm, missing):
        out.addGeometryObject(go)
    return out


def _substitutes(model: Any, cm: Any, joints: set[int]) -> list[Any]:
    """Collision geometry of ``joints``, and simple shapes for those without any."""
    out, covered = [], set()
    for go in cm.geometryObjects if (cm is not None and joints) else []:
        if go.parentJoint in joints and _usable(go):
            c = go.copy()
            c.name = "collision_" + c.name
            out.append(c)
            covered.add(go.parentJoint)
    if joints - covered:
        out += list(stick_figure(model, joints - covered).geometryObjects)
    return out


def mesh_files(gm: Any) -> list[Path]:
    """The mesh files (resolved paths) a GeometryModel draws, in its order."""
    return [Path(go.meshPath).resolve() for go in gm.geometryObjects if Path(go.meshPath).is_file()]


def tinted(gm: Any, rgba: tuple[float, float, float, float]) -> Any:
    """A copy of ``gm`` whose every object has the colour ``rgba``, meshes' own materials overridden.

    A Collada file keeps its own (opaque) materials in Meshcat whatever the object's colour, so a
    Collada mesh is drawn here from the triangles Pinocchio loaded (its BVH, already scaled by the
    mesh scale), which take the colour.
    """
    import coal
    import pinocchio as pin

    out = pin.GeometryModel()
    for go in gm.geometryObjects:
        c = go.copy()
        c.meshColor = np.array(rgba, dtype=float)
        c.overrideMaterial = True
        g = c.geometry
        if Path(c.meshPath).suffix.lower() == ".dae" and isinstance(g, coal.BVHModelBase) and g.num_vertices:
            c.meshPath, c.meshScale = "", np.ones(3)
        out.addGeometryObject(c)
    return out


def payload_geometry(robot: Any, model: Any) -> Any:
    r"""A sphere at the payload's centre of mass, of radius :math:`(3 m / 4 \pi \rho)^{1/3}`.

    :math:`\rho` is :data:`PAYLOAD_DENSITY`; the radius is clipped to [0.015, 0.15] m. None when the
    robot carries no payload.
    """
    import coal
    import pinocchio as pin

    pl = getattr(robot, "payload", None)
    if pl is None or not model.existFrame(pl.frame):
        return None
    f = model.frames[model.getFrameId(pl.frame)]
    r = (3.0 * max(pl.mass, 1e-6) / (4.0 * math.pi * PAYLOAD_DENSITY)) ** (1 / 3)
    placement = f.placement * pin.SE3(np.eye(3), np.asarray(pl.com, dtype=float))
    go = pin.GeometryObject("payload", f.parentJoint, placement, coal.Sphere(float(np.clip(r, 0.015, 0.15))))
    go.meshColor = np.array(PAYLOAD_RGBA)
    return go


def ground_grid(size: float) -> Any:
    """A ground grid at z = 0 spanning 2.5 ``size`` [m] around the base, 10 cells per side.

    It replaces Meshcat's default 20 m grid, which headless Chromium's software renderer draws only
    as a band near the horizon and whose 0.5 m spacing says little about a 0.6 m arm.
    """
    mg = _meshcat_geometry()

    half = 2.5 * size
    segs = []
    for v in np.linspace(-half, half, 11):
        segs += [(-half, v, 0.0), (half, v, 0.0), (v, -half, 0.0), (v, half, 0.0)]
    pts = np.asarray(segs, dtype=np.float32).T
    return mg.LineSegments(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=GRID_COLOR, linewidth=1.0))


def polyline(points: np.ndarray, color: int, linewidth: float) -> Any:
    """A meshcat line through ``points`` (N, 3) [m]."""
    mg = _meshcat_geometry()

    pts = np.asarray(points, dtype=np.float32).T
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=int(color), linewidth=linewidth))


def arrow_parts(
    origin: np.ndarray, force: np.ndarray, length: float, radius: float, color: int
) -> tuple[np.ndarray, list[tuple[str, Any, np.ndarray]]]:
    """An arrow of ``length`` [m] from ``origin`` along ``force``: a shaft and a conical head.

    Returns:
        ``(T, parts)``: the arrow's 4x4 transform in the world, and (name, object, transform in the
        arrow's frame) of its two parts. three.js cylinders lie along their local y axis, centred.
    """
    mg = _meshcat_geometry()
    import pinocchio as pin

    n = float(np.linalg.norm(force))
    head = min(0.3 * length, 6 * radius)
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), force / n).toRotationMatrix()
    T[:3, 3] = origin
    mat = mg.MeshLambertMaterial(color=int(color))
    shaft = mg.Mesh(mg.Cylinder(length - head, radius=radius), mat)
    tip = mg.Mesh(mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius), mat)
    return T, [
        ("shaft", shaft, translation(0.0, (length - head) / 2, 0.0)),
        ("head", tip, translation(0.0, length - head / 2, 0.0)),
    ]
