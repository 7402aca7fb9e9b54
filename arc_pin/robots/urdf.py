r"""The one reader of robot descriptions: xacro expansion, yourdfpy parsing, mesh resolution.

Every value arc_pin reads from a URDF (joint types, axes, limits, mimic tags, inertials, mesh file
names) comes from `yourdfpy <https://github.com/clemense/yourdfpy>`_'s parse of the file. A xacro
file (``*.xacro``, or ``xacro:`` tags in a ``.urdf``) is first expanded by the PyPI ``xacro``
package. :func:`pinocchio_xml` then writes the text Pinocchio's own URDF parser builds the model and
the geometry from, with three edits made on the XML tree of lxml (yourdfpy's XML backend):

* a ``continuous`` joint becomes a ``revolute`` one with placeholder position limits that
  :func:`arc_pin.robots.load.load_robot` replaces by :math:`\mp\infty` (the unwrapped angle:
  :math:`n_q = n_v`, see ``docs/robots.md``);
* every mesh file name is replaced by the absolute path it resolves to (``package://``, ``file://``,
  relative or absolute, searched in :func:`default_package_dirs`);
* a ``<visual>``/``<collision>`` whose mesh cannot be found is dropped (and reported), so the rest
  of the robot still draws.

The URDF parser's C++ messages on file descriptor 2 are captured by :func:`captured_stderr` and put
into the named error instead of the user's terminal.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import os
import re
import tempfile
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree  # type: ignore[import-untyped]

from arc_pin.errors import InertiaError, JointError, RobotNotFoundError, URDFError, XacroError

__all__ = [
    "Description",
    "captured_stderr",
    "default_package_dirs",
    "expand_xacro",
    "is_xacro",
    "mimic_joints",
    "mimicked_joints",
    "moving_joints",
    "pinocchio_xml",
    "read_description",
    "resolve_mesh",
]

_log = logging.getLogger("arc_pin.robots")

#: URDF joint types that move (one degree of freedom each).
MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Description:
    """A parsed robot description.

    Attributes:
        path: the file it was read from.
        text: the URDF text (after xacro expansion, before the edits of :func:`pinocchio_xml`).
        robot: yourdfpy's parse (``robot.links``, ``robot.joints``).
        package_dirs: the folders that resolve ``package://`` and relative mesh names.
        xacro: whether the file was expanded by xacro.
        meshes: every mesh file name of the description -> the file it resolves to, or ``None``.
    """

    path: Path
    text: str
    robot: yourdfpy.Robot
    package_dirs: tuple[str, ...]
    xacro: bool = False
    meshes: dict[str, Path | None] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The ``<robot name>``."""
        return str(self.robot.name)

    @property
    def missing_meshes(self) -> list[str]:
        """Mesh file names that resolve to no file (their visuals/collisions are dropped)."""
        return sorted(k for k, v in self.meshes.items() if v is None)


# --------------------------------------------------------------------------------------------
# stderr of the C++ parsers
# --------------------------------------------------------------------------------------------
@contextlib.contextmanager
def captured_stderr() -> Iterator[io.StringIO]:
    """Redirect file descriptor 2 (C/C++ ``stderr``) into the yielded buffer for the block.

    The buffer is filled when the block exits (also on an exception), so an ``except`` around the
    ``with`` can put the parser's messages into its error.
    """
    buf = io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        saved = os.dup(2)
        os.dup2(tmp.fileno(), 2)
        try:
            yield buf
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            buf.write(tmp.read().decode(errors="replace"))


# --------------------------------------------------------------------------------------------
# reading
# --------------------------------------------------------------------------------------------
def is_xacro(path: Path, text: str) -> bool:
    """Whether the file needs xacro: a ``.xacro`` name, or ``xacro:`` tags in its text."""
    return path.suffix == ".xacro" or "<xacro:" in text


def expand_xacro(path: Path, args: Mapping[str, str] | None = None, package_dirs: Sequence[str] = ()) -> str:
    """The URDF text of a xacro file, expanded by the PyPI ``xacro`` package with ``args``.

    ``$(find pkg)`` resolves to the first ``<dir>/pkg`` (or ``<dir>`` named ``pkg``) of
    ``package_dirs`` (see :func:`default_package_dirs`: a ROS workspace layout needs no ROS), then
    to ROS 2's ament index if it is installed.
    """
    import xacro
    import xacro.substitution_args as subst

    mappings = {str(k): str(v) for k, v in (args or {}).items()}
    ament_find = subst._eval_find

    def find(pkg: str) -> str:
        for d in package_dirs:
            for cand in (Path(d) / pkg, Path(d)):
                if cand.name == pkg and cand.is_dir():
                    return str(cand)
        return ament_find(pkg)

    subst._eval_find = find  # xacro's one hook for $(find); restored below
    try:
        with captured_stderr() as err:
            doc = xacro.process_file(str(path), mappings=mappings)
    except BaseException as exc:  # xacro raises XacroException, NameError, KeyError, SystemExit
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise XacroError(
            f"xacro cannot expand {str(path)!r} with arguments {mappings}: {exc}"
            + (f"\n{err.getvalue().strip()}" if err.getvalue().strip() else "")
            + "\n(pass xacro_args={'name': 'value'} / --xacro-arg name=value for its <xacro:arg>s; "
            "$(find pkg) looks for pkg in package_dirs= / --package-dir, the file's ancestors, "
            "ROS_PACKAGE_PATH and AMENT_PREFIX_PATH)"
        ) from None
    finally:
        subst._eval_find = ament_find
    if err.getvalue().strip():
        _log.info("xacro messages for %s:\n%s", path.name, err.getvalue().strip())
    return doc.toxml()


def _env_package_dirs() -> list[str]:
    dirs: list[str] = []
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            dirs += [entry, os.path.dirname(entry.rstrip("/"))]  # a package itself, or a folder of them
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(os.path.join(prefix, "share"))
    return dirs


def _erd_share() -> list[str]:
    try:
        from example_robot_data.robots_loader import getModelPath

        return [os.path.normpath(os.path.join(getModelPath(""), "..", ".."))]
    except (ImportError, OSError):
        return []


def default_package_dirs(path: Path, extra: Sequence[str | os.PathLike] = ()) -> list[str]:
    """Folders searched for meshes.

    In order: ``extra``, the URDF's folder and its ancestors, example-robot-data's share folder,
    ``ROS_PACKAGE_PATH`` (each entry and its parent) and
    ``AMENT_PREFIX_PATH`` (each ``<prefix>/share``). Duplicates and missing folders are dropped.
    """
    here = Path(path).resolve().parent
    cands = [str(Path(d).expanduser()) for d in extra] + [str(here)] + [str(p) for p in here.parents]
    cands += _erd_share() + _env_package_dirs()
    out: list[str] = []
    for d in cands:
        d = os.path.normpath(d)
        if d not in out and os.path.isdir(d):
            out.append(d)
    return out


def resolve_mesh(filename: str, package_dirs: Sequence[str], base_dir: Path) -> Path | None:
    """The file a URDF mesh name points to, or ``None``.

    ``package://pkg/rel`` is looked up as ``<dir>/pkg/rel`` (and ``<dir>/rel`` when ``<dir>`` is
    the package ``pkg`` itself) for each of ``package_dirs``; ``file://`` and absolute names are
    taken as they are; a relative name is looked up next to the URDF, then in ``package_dirs``.
    """
    if filename.startswith("package://"):
        pkg, _, rel = filename[len("package://") :].partition("/")
        cands = [Path(d) / pkg / rel for d in package_dirs]
        cands += [Path(d) / rel for d in package_dirs if Path(d).name == pkg]
    elif filename.startswith("file://"):
        cands = [Path(filename[len("file://") :])]
    elif os.path.isabs(filename):
        cands = [Path(filename)]
    else:
        cands = [base_dir / filename] + [Path(d) / filename for d in package_dirs]
    for c in cands:
        if c.is_file():
            return c.resolve()
    return None


_PREFIX = re.compile(r"</?([A-Za-z_][\w.-]*):[A-Za-z_]|\s([A-Za-z_][\w.-]*):[A-Za-z_][\w.-]*\s*=")


def _declare_prefixes(text: str) -> str:
    """Declare the XML namespace prefixes a file uses without declaring them (e.g. ``drake:``).

    urdfdom ignores such tool-specific tags; an XML parser refuses them. Each undeclared prefix gets
    ``xmlns:prefix="urn:arc_pin:undeclared:prefix"`` on ``<robot>``; nothing else changes.
    """
    used = {a or b for a, b in _PREFIX.findall(text)} - {"xml", "xmlns"}
    missing = sorted(pfx for pfx in used if f"xmlns:{pfx}=" not in text)
    if not missing:
        return text
    decl = "".join(f' xmlns:{pfx}="urn:arc_pin:undeclared:{pfx}"' for pfx in missing)
    return re.sub(r"<robot\b", "<robot" + decl, text, count=1)


def read_description(
    path: str | os.PathLike,
    *,
    xacro_args: Mapping[str, str] | None = None,
    package_dirs: Sequence[str | os.PathLike] = (),
) -> Description:
    """Read (xacro-expand if needed), parse and check a robot description.

    Raises:
        RobotNotFoundError: no such file.
        XacroError: the xacro expansion failed.
        URDFError: not XML, not a ``<robot>``, unreadable numbers, a moving joint without limits.
        InertiaError: a NaN/inf anywhere in an ``<inertial>`` or a negative mass (naming the link).
        JointError: a zero or non-finite axis, ``lower > upper``, a mimic of an unknown joint.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise RobotNotFoundError(
            f"robot description {str(p)!r} does not exist (expected a .urdf or .xacro file)"
        )
    raw = p.read_text(errors="replace")
    expanded = is_xacro(p, raw)
    dirs = tuple(default_package_dirs(p, package_dirs))
    text = _declare_prefixes(expand_xacro(p, xacro_args, dirs) if expanded else raw)
    try:
        root = etree.fromstring(text.encode())
    except etree.XMLSyntaxError as exc:
        raise URDFError(f"URDF file {str(p)!r} is not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise URDFError(f"URDF file {str(p)!r}: root element is <{root.tag}>, expected <robot>")
    try:
        robot = yourdfpy.URDF.load(
            io.BytesIO(text.encode()), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
        ).robot
    except (ValueError, TypeError, AttributeError) as exc:
        raise URDFError(
            f"URDF file {str(p)!r} cannot be read: {exc} (expected numbers in every attribute)"
        ) from None
    meshes: dict[str, Path | None] = {}
    for link in robot.links:
        for item in list(link.visuals) + list(link.collisions):
            mesh = item.geometry.mesh if item.geometry is not None else None
            if mesh is not None and mesh.filename not in meshes:
                meshes[mesh.filename] = resolve_mesh(mesh.filename, dirs, p.parent)
    desc = Description(p.resolve(), text, robot, dirs, expanded, meshes)
    check_description(desc)
    return desc


# --------------------------------------------------------------------------------------------
# checks on the parsed description
# --------------------------------------------------------------------------------------------
def _finite(x) -> bool:
    return x is None or bool(np.all(np.isfinite(np.asarray(x, dtype=float))))


def check_description(desc: Description) -> None:
    """Hard errors of a description, each naming its link or joint (see :func:`read_description`)."""
    where = desc.path.name
    for link in desc.robot.links:
        inertial = link.inertial
        if inertial is None:
            continue
        for what, value in (
            ("mass", inertial.mass),
            ("origin", inertial.origin),
            ("inertia", inertial.inertia),
        ):
            if not _finite(value):
                raise InertiaError(
                    f"{where}: link {link.name!r} has a non-finite <inertial> {what} ({value!r}); "
                    "expected finite numbers (mass [kg], origin [m, rad], inertia [kg·m²])"
                )
        if inertial.mass is not None and inertial.mass < 0:
            raise InertiaError(
                f"{where}: link {link.name!r} has mass {inertial.mass} kg, expected a positive mass"
            )
    names = {j.name for j in desc.robot.joints}
    for j in desc.robot.joints:
        if not _finite(j.origin):
            raise JointError(
                f"{where}: joint {j.name!r} has a non-finite <origin>; expected finite xyz [m] and rpy [rad]"
            )
        dyn = j.dynamics
        if dyn is not None and not (_finite(dyn.damping) and _finite(dyn.friction)):
            raise JointError(
                f"{where}: joint {j.name!r} <dynamics> damping={dyn.damping} friction={dyn.friction}, "
                "expected finite numbers"
            )
        if j.type not in MOVING_TYPES:
            continue
        axis = np.asarray(j.axis if j.axis is not None else [1.0, 0.0, 0.0], dtype=float)
        if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-12:
            raise JointError(
                f"{where}: joint {j.name!r} axis is {axis.tolist()}, expected a finite non-zero vector"
            )
        if j.type != "continuous":
            if j.limit is None:
                raise URDFError(
                    f"{where}: {j.type} joint {j.name!r} has no <limit>; expected its position limits "
                    '(or type="continuous" for a joint that turns without limits)'
                )
            if j.limit.lower is None or j.limit.upper is None:
                warnings.warn(
                    f"{where}: {j.type} joint {j.name!r} has no lower/upper limit: the URDF default 0 "
                    "makes it a joint that cannot move; give its limits, make it continuous, or lock it",
                    stacklevel=3,
                )
                continue
            if not (math.isfinite(j.limit.lower) and math.isfinite(j.limit.upper)):
                raise JointError(f"{where}: joint {j.name!r} position limits must be finite numbers")
            if j.limit.lower > j.limit.upper:
                raise JointError(
                    f"{where}: joint {j.name!r}: lower limit {j.limit.lower} is above upper limit "
                    f"{j.limit.upper}, expected lower <= upper"
                )
        if j.limit is not None:
            for key in ("effort", "velocity"):
                val = getattr(j.limit, key)
                if val is not None and not (math.isfinite(val) and val >= 0):
                    raise JointError(
                        f"{where}: joint {j.name!r}: {key} limit is {val}, expected a finite value >= 0"
                    )
        if j.mimic is not None and j.mimic.joint not in names:
            raise JointError(
                f"{where}: joint {j.name!r} mimics {j.mimic.joint!r}, which is not a joint of the file"
            )


def moving_joints(desc: Description) -> list[str]:
    """Names of the revolute, continuous and prismatic joints, in file order."""
    return [j.name for j in desc.robot.joints if j.type in MOVING_TYPES]


def mimic_joints(desc: Description) -> dict[str, tuple[str, float, float]]:
    """Moving joints with a ``<mimic>``: name -> (mimicked joint, multiplier, offset).

    A mimic tag on a fixed joint changes nothing (the joint does not move) and is not listed.
    """
    out = {}
    for j in desc.robot.joints:
        if j.type in MOVING_TYPES and j.mimic is not None:
            mult = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
            off = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
            out[j.name] = (str(j.mimic.joint), mult, off)
    return out


def mimicked_joints(desc: Description) -> list[str]:
    """Moving joints that some joint mimics (a fixed one too: a gripper's drive), in file order."""
    masters = {str(j.mimic.joint) for j in desc.robot.joints if j.mimic is not None}
    return [j.name for j in desc.robot.joints if j.type in MOVING_TYPES and j.name in masters]


# --------------------------------------------------------------------------------------------
# the text Pinocchio parses
# --------------------------------------------------------------------------------------------
def pinocchio_xml(desc: Description, *, continuous_as_revolute: bool = True) -> str:
    r"""The URDF text for Pinocchio: continuous -> revolute, meshes absolute, missing meshes dropped.

    The placeholder position limits of former continuous joints are ``[0, 0]``; the loader sets them
    to :math:`\mp\infty` after parsing (urdfdom cannot read ``inf``). A continuous joint without
    ``<limit>`` gets ``effort="0" velocity="0"`` (URDF for "not given").
    ``continuous_as_revolute=False`` keeps the continuous joints: the description as it is, with
    meshes resolved, for other consumers (a viewer, MuJoCo).
    """
    root = etree.fromstring(desc.text.encode())
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous" or not continuous_as_revolute:
            continue
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = etree.SubElement(joint, "limit", effort="0", velocity="0")
        limit.set("lower", "0")
        limit.set("upper", "0")
    for mesh in list(root.iter("mesh")):
        found = desc.meshes.get(mesh.get("filename", ""))
        if found is not None:
            mesh.set("filename", str(found))
            continue
        item = mesh.getparent().getparent()  # <visual|collision><geometry><mesh/>
        if item is not None and item.getparent() is not None:
            item.getparent().remove(item)
    return etree.tostring(root, encoding="unicode")
