r"""Physical consistency of the bodies Pinocchio simulates, and the lenient repair.

What is checked is what is simulated: the moving bodies ``model.inertias[1:]`` of the Pinocchio model,
after the URDF parser has merged every link on a fixed joint into its moving parent (and after
locked joints are merged the same way). A massless tool frame or a world-fixed root link of mass 0
is therefore fine; the file-level checks (NaN anywhere in an ``<inertial>``, negative masses) are in
:mod:`arc_pin.robots.urdf`.

A body is physically consistent iff its 4×4 pseudo-inertia (Wensing, Kim and Slotine 2017)

.. math::

    J = \begin{bmatrix} \Sigma & h \\ h^T & m \end{bmatrix},\qquad
    \Sigma = \tfrac12 \operatorname{tr}(\bar I)\,1_3 - \bar I,\quad h = m c,

(:math:`\bar I` the rotational inertia about the joint frame's origin [kg·m²], :math:`c` the centre
of mass [m]) is positive semi-definite: :math:`m \ge 0`, :math:`\bar I_c \succeq 0` and the triangle
inequalities :math:`I_{xx} + I_{yy} \ge I_{zz}` (and permutations) hold for the inertia about the
centre of mass.

**Repair** (``strict=False``): the nearest consistent pseudo-inertia in the Frobenius norm, i.e. the
projection on the cone of positive semi-definite matrices, :math:`J' = V \max(\Lambda, 0) V^T` with
:math:`J = V \Lambda V^T` (Higham 1988). The warning gives :math:`\|J' - J\|_F / \|J\|_F` and the
mass change.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arc_pin._checks import symmetric
from arc_pin.errors import InertiaError

__all__ = [
    "Repair",
    "check_mass_matrix",
    "check_model_inertias",
    "nearest_consistent",
    "pseudo_inertia",
    "pseudo_inertia_min_eigenvalue",
]

#: relative tolerance on the smallest eigenvalue of J (URDF numbers carry ~6 significant digits)
REL_TOL = 1e-9


def pseudo_inertia(inertia: pin.Inertia | tuple) -> np.ndarray:
    """The 4×4 pseudo-inertia :math:`J` [kg·m², kg·m, kg] of a ``pin.Inertia``.

    Args:
        inertia: a ``pin.Inertia`` or a tuple ``(mass [kg], com (3,) [m], inertia about com (3, 3))``
            (the tuple form accepts inertias ``pin.Inertia`` would refuse).
    """
    if isinstance(inertia, pin.Inertia):
        return np.asarray(pin.PseudoInertia.FromInertia(inertia).toMatrix(), dtype=float)
    mass, com, Ic = inertia
    com = np.asarray(com, float)
    Io = np.asarray(Ic, float) + mass * (com @ com * np.eye(3) - np.outer(com, com))
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(Io) * np.eye(3) - Io
    J[:3, 3] = J[3, :3] = mass * com
    J[3, 3] = mass
    return J


def pseudo_inertia_min_eigenvalue(inertia: pin.Inertia | tuple) -> float:
    """Smallest eigenvalue of :func:`pseudo_inertia`; >= 0 means physically consistent."""
    return float(np.linalg.eigvalsh(pseudo_inertia(inertia)).min())


def _inconsistent(J: np.ndarray) -> bool:
    ev = np.linalg.eigvalsh(J)
    return bool(ev.min() < -REL_TOL * max(abs(ev).max(), 1e-300))


def nearest_consistent(inertia: pin.Inertia) -> tuple[pin.Inertia, float]:
    """(the nearest consistent inertia, relative Frobenius change of its pseudo-inertia)."""
    J = pseudo_inertia(inertia)
    lam, V = np.linalg.eigh(J)
    Jc = (V * np.maximum(lam, 0.0)) @ V.T
    Jc = 0.5 * (Jc + Jc.T)
    rel = float(np.linalg.norm(Jc - J)) / max(float(np.linalg.norm(J)), 1e-300)
    return pin.PseudoInertia.FromMatrix(Jc).toInertia(), rel


@dataclass(frozen=True)
class Repair:
    """One repaired body: joint name, relative Frobenius change of J, mass before and after [kg]."""

    joint: str
    relative_change: float
    mass_before: float
    mass_after: float


def _describe(model: pin.Model, i: int) -> str:
    inertia = model.inertias[i]
    Ic = np.asarray(inertia.inertia)
    return (
        f"body of joint {model.names[i]!r}: mass {inertia.mass:.6g} kg, inertia about the com diag "
        f"{np.round(np.diag(Ic), 9).tolist()} off-diag "
        f"{np.round([Ic[0, 1], Ic[0, 2], Ic[1, 2]], 9).tolist()} "
        f"kg·m², pseudo-inertia min eigenvalue {pseudo_inertia_min_eigenvalue(inertia):.3g}"
    )


def check_model_inertias(model: pin.Model, *, strict: bool = True, what: str = "model") -> list[Repair]:
    """Check every moving body of ``model``; in lenient mode repair it in place.

    Args:
        model: the Pinocchio model (fixed links already merged).
        strict: an inconsistent body raises :class:`InertiaError`; otherwise it is replaced by
            :func:`nearest_consistent` with a warning that says by how much.
        what: the robot's name for the messages.

    Returns:
        the repairs made (empty in strict mode).
    """
    bad = []
    for i in range(1, model.njoints):
        params = np.asarray(model.inertias[i].toDynamicParameters()).ravel()
        if not np.all(np.isfinite(params)):
            raise InertiaError(f"{what}: body of joint {model.names[i]!r} has non-finite inertia {params}")
        if _inconsistent(pseudo_inertia(model.inertias[i])):
            bad.append(i)
    if not bad:
        return []
    msg = (
        f"{what}: {len(bad)} moving bod(ies) are not physically consistent (expected a positive "
        "semi-definite pseudo-inertia: mass >= 0, rotational inertia positive semi-definite and "
        "satisfying the triangle inequalities):\n  " + "\n  ".join(_describe(model, i) for i in bad)
    )
    if strict:
        raise InertiaError(msg + "\n(pass strict=False / --lenient to load the nearest consistent inertias)")
    repairs = []
    for i in bad:
        before = model.inertias[i]
        fixed, rel = nearest_consistent(before)
        model.inertias[i] = fixed
        repairs.append(Repair(model.names[i], rel, float(before.mass), float(fixed.mass)))
    warnings.warn(
        msg
        + "\nrepaired by the nearest consistent pseudo-inertia (eigenvalues clipped at 0): "
        + "; ".join(
            f"{r.joint}: relative change {r.relative_change:.2e}, "
            f"mass {r.mass_before:.6g} -> {r.mass_after:.6g} kg"
            for r in repairs
        ),
        stacklevel=3,
    )
    return repairs


def check_mass_matrix(model: pin.Model, q: np.ndarray, what: str = "model") -> None:
    r"""Refuse a model whose mass matrix :math:`M(q) + \mathrm{diag}(\text{armature})` is singular at ``q``.

    A joint whose whole subtree is massless and that has no armature moves nothing: forward dynamics
    would divide by zero. The message names the joint(s) with a zero diagonal entry.
    """
    data = model.createData()
    M = symmetric(pin.crba(model, data, q))  # crba includes model.armature
    scale = max(float(np.abs(np.diag(M)).max()), 1e-300)
    diag = np.diag(M)
    zero = [model.names[j] for j in range(1, model.njoints) if diag[model.joints[j].idx_v] <= 1e-12 * scale]
    if zero:
        raise InertiaError(
            f"{what}: the mass matrix is singular: joint(s) {zero} move no mass or inertia (their "
            "subtree is massless and they have no armature); give the links an <inertial>, give the "
            "joints an armature, or lock them (lock_joints=[...])"
        )
    ev = np.linalg.eigvalsh(M)
    if not ev.min() > 1e-12 * scale:
        raise InertiaError(
            f"{what}: the mass matrix is singular at q = {np.round(q, 6).tolist()} (smallest eigenvalue "
            f"{ev.min():.3g}, largest {ev.max():.3g}); expected a positive definite M(q)"
        )
