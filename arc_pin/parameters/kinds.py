r"""The preset parameter spaces of :func:`make_parameter_space` (payload, links, base, friction, ...)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import scipy.linalg

from arc_pin.dynamics import dynamic_parameters, n_phi
from arc_pin.errors import ParameterError, ShapeError
from arc_pin.parameters.space import ParameterSpace

__all__ = ["DEFAULT_PAYLOAD_BOUNDS", "PARAM_NAMES", "PRESETS", "make_parameter_space"]

#: Pinocchio's order of the 10 dynamic parameters of a body.
PARAM_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
PRESETS = ("payload", "payload_inertial", "scara_p", "links", "base", "friction")

#: Chapter-7 payload bounds Ωθ = (−0.00001, m_pmax + 0.00001), m_pmax = 10 kg (section 7.3).
DEFAULT_PAYLOAD_BOUNDS = (-1e-5, 10.0 + 1e-5)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------
def _phi_of(model: pin.Model, include_friction: bool) -> np.ndarray:
    phi = dynamic_parameters(model)
    if not include_friction:
        phi[10 * (model.njoints - 1) + model.nv :] = 0.0
    return phi


def _margin_bounds(
    nominal: np.ndarray, margin: float, floor: float | np.ndarray, nonneg: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    if not (np.isfinite(margin) and margin >= 0):
        raise ParameterError(f"margin must be a finite number >= 0, got {margin}")
    floor = np.broadcast_to(np.asarray(floor, float), nominal.shape)
    if not np.all(floor > 0):
        raise ParameterError(f"floor must be > 0 (absolute half-width for zero nominal values), got {floor}")
    half = np.maximum(margin * np.abs(nominal), floor)
    lo, hi = nominal - half, nominal + half
    if nonneg is not None:
        lo = np.where(nonneg, np.maximum(lo, 0.0), lo)
        hi = np.where(nonneg & (hi <= 0.0), floor, hi)
    return lo, hi


def _apply_overrides(names, nominal, lower, upper, options):
    """Apply the ``nominal``, ``bounds``, ``lower``, ``upper`` options (scalars broadcast)."""
    p = len(names)

    def vec(x):
        a = np.array(x, dtype=float)
        return np.full(p, float(a)) if a.ndim == 0 else a

    if "nominal" in options:
        nominal = vec(options.pop("nominal"))
    if "bounds" in options:
        b = options.pop("bounds")
        if len(b) != 2:
            raise ShapeError(f"bounds must be a pair (lower, upper), got {b!r}")
        lower, upper = vec(b[0]), vec(b[1])
    if "lower" in options:
        lower = vec(options.pop("lower"))
    if "upper" in options:
        upper = vec(options.pop("upper"))
    return nominal, lower, upper


def _body_block(model: pin.Model, frame_name: str) -> tuple[int, np.ndarray]:
    """Parent joint of a frame and the 10×10 linear map from parameters in the frame to the joint frame.

    The action of an SE(3) placement on a spatial inertia is linear in the 10 parameters, so the
    map is read off exactly from differences of ``placement.act`` on a reference inertia.
    """
    fid = model.getFrameId(frame_name)
    frame = model.frames[fid]
    X = frame.placement
    ref = np.array([1.0, 0, 0, 0, 1.0, 0, 1.0, 0, 0, 1.0])

    def act(pi):
        return np.asarray(X.act(pin.Inertia.FromDynamicParameters(pi)).toDynamicParameters()).ravel()

    base = act(ref)
    L = np.column_stack([act(ref + e) - base for e in np.eye(10)])
    return int(frame.parentJoint), L


def _payload_law(robot):
    pl = robot.payload if (robot.payload is not None and robot.payload.mass > 0) else None
    law = pl.scaled(1.0) if pl is not None else robot.payload_law
    frame = law.frame or robot.tip_frame
    return law, frame


def _names_links(robot) -> list[str]:
    return [f"{robot.model.names[i]}.{p}" for i in range(1, robot.model.njoints) for p in PARAM_NAMES]


# --------------------------------------------------------------------------------------------
# presets
# --------------------------------------------------------------------------------------------
def _payload(robot, include_friction=True, **options) -> ParameterSpace:
    law, frame = _payload_law(robot)
    model = robot.model
    j, L = _body_block(model, frame)
    P = np.zeros((n_phi(model), 1))
    P[10 * (j - 1) : 10 * j, 0] = L @ law.dynamic_parameters()
    nominal = np.array([robot.payload.mass if robot.payload is not None else 0.0])
    # phi0 = the robot without its payload (robot.model minus the merged payload body)
    phi0 = _phi_of(model, include_friction) - P[:, 0] * nominal[0]
    bounds = robot.metadata.get("payload_law", {}).get("mass_bounds", DEFAULT_PAYLOAD_BOUNDS)
    lower, upper = np.array([bounds[0]], float), np.array([bounds[1]], float)
    nominal, lower, upper = _apply_overrides(("m_p",), nominal, lower, upper, options)
    _no_more(options, "payload")
    return ParameterSpace(
        ("m_p",),
        nominal,
        lower,
        upper,
        phi0,
        P,
        nv=model.nv,
        kind="payload",
        info={
            "frame": frame,
            "parent_joint": model.names[j],
            "payload_com": law.com.tolist(),
            "payload_inertia_per_kg": law.inertia.tolist(),
        },
    )


def _payload_inertial(robot, include_friction=True, margin=0.5, floor=1e-3, **options) -> ParameterSpace:
    law, frame = _payload_law(robot)
    model = robot.model
    j, L = _body_block(model, frame)
    P = np.zeros((n_phi(model), 10))
    P[10 * (j - 1) : 10 * j, :] = L
    nominal = robot.payload.dynamic_parameters() if robot.payload is not None else np.zeros(10)
    phi0 = _phi_of(model, include_friction) - P @ nominal
    lower, upper = _margin_bounds(nominal, margin, floor)
    names = tuple(f"payload.{p}" for p in PARAM_NAMES)
    nominal, lower, upper = _apply_overrides(names, nominal, lower, upper, options)
    _no_more(options, "payload_inertial")
    return ParameterSpace(
        names,
        nominal,
        lower,
        upper,
        phi0,
        P,
        nv=model.nv,
        kind="payload_inertial",
        info={
            "frame": frame,
            "parent_joint": model.names[j],
            "note": "parameters of the payload body in its frame (Pinocchio order)",
        },
    )


def _scara_p(robot, include_friction=True, margin=0.5, floor=1e-3, **options) -> ParameterSpace:
    model = robot.model
    if model.nv != 2 or model.njoints != 3:
        raise ParameterError(f"'scara_p' needs a planar 2-link arm (nv = 2), got nv = {model.nv}")
    X2 = model.jointPlacements[2]
    axes = [model.joints[i].shortname() for i in (1, 2)]
    if (
        axes[0] != axes[1]
        or axes[0] not in ("JointModelRZ", "JointModelRX", "JointModelRY")
        or not np.allclose(X2.rotation, np.eye(3))
    ):
        raise ParameterError(
            f"'scara_p' needs two parallel revolute axes with no relative rotation, got {axes}"
        )
    ax = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}[axes[0]]
    plane = [i for i in range(3) if i != ax]
    l1 = float(np.linalg.norm(X2.translation[plane]))
    k = 20
    phi = _phi_of(model, include_friction)
    izz = {0: 4, 1: 6, 2: 9}[ax]  # index of the inertia about the joint axis
    mc = [1 + plane[0], 1 + plane[1]]  # first moments in the plane
    # direction of joint 2 from joint 1 in the plane, and link 2's first moment along / across it
    d = X2.translation[plane] / l1
    mc2 = phi[10 + np.array(mc)]
    along, across = float(d @ mc2), float(d[0] * mc2[1] - d[1] * mc2[0])
    if abs(across) > 1e-9 * max(1.0, abs(along)):
        raise ParameterError(
            "'scara_p' needs link 2's centre of mass on the line through both joints "
            f"(first moment across it is {across} kg·m)"
        )
    if phi[k + 1] != 0.0:
        raise ParameterError(f"'scara_p' needs zero armature on joint 2 (M22 = p2), got {phi[k + 1]} kg·m²")
    P = np.zeros((phi.size, 3))
    P[izz, 0] = 1.0  # p1 -> Izz1
    P[10 + izz, 1] = 1.0  # p2 -> Izz2 ...
    P[izz, 1] = -1.0  # ... and out of Izz1 (p1 already counts Izz2)
    P[10 + np.array(mc), 2] = d / l1  # p3 -> first moment of link 2 along joint1->joint2
    p1 = phi[k] + phi[izz] + phi[10 + izz] + l1**2 * phi[10]
    p2 = phi[10 + izz]
    p3 = l1 * along
    nominal = np.array([p1, p2, p3])
    phi0 = phi - P @ nominal
    lower, upper = _margin_bounds(nominal, margin, floor)
    names = ("p1", "p2", "p3")
    nominal, lower, upper = _apply_overrides(names, nominal, lower, upper, options)
    _no_more(options, "scara_p")
    return ParameterSpace(
        names,
        nominal,
        lower,
        upper,
        phi0,
        P,
        nv=2,
        kind="scara_p",
        info={
            "l1": l1,
            "note": "(7.80): M11 = p1 + 2 p3 cos q2, M12 = p2 + p3 cos q2, "
            "M22 = p2 [kg·m²]; p1 includes the armature of joint 1",
        },
    )


def _links(robot, include_friction=True, margin=0.3, floor=1e-3, **options) -> ParameterSpace:
    model = robot.model
    phi = _phi_of(model, include_friction)
    k = 10 * (model.njoints - 1)
    P = np.zeros((phi.size, k))
    P[:k] = np.eye(k)
    phi0 = phi.copy()
    phi0[:k] = 0.0
    nominal = phi[:k].copy()
    lower, upper = _margin_bounds(nominal, margin, floor)
    names = _names_links(robot)
    nominal, lower, upper = _apply_overrides(names, nominal, lower, upper, options)
    _no_more(options, "links")
    return ParameterSpace(
        names,
        nominal,
        lower,
        upper,
        phi0,
        P,
        nv=model.nv,
        kind="links",
        info={"margin": margin, "floor": floor},
    )


def _friction(robot, margin=0.5, floor=0.1, **options) -> ParameterSpace:
    model = robot.model
    phi = _phi_of(model, True)
    nv = model.nv
    k = 10 * (model.njoints - 1)
    P = np.zeros((phi.size, 2 * nv))
    P[k + nv :, :] = np.eye(2 * nv)
    phi0 = phi.copy()
    phi0[k + nv :] = 0.0
    nominal = phi[k + nv :].copy()
    lower, upper = _margin_bounds(nominal, margin, floor, nonneg=np.ones(2 * nv, bool))
    names = [f"{n}.viscous" for n in robot.joint_names] + [f"{n}.coulomb" for n in robot.joint_names]
    nominal, lower, upper = _apply_overrides(names, nominal, lower, upper, options)
    _no_more(options, "friction")
    return ParameterSpace(
        names,
        nominal,
        lower,
        upper,
        phi0,
        P,
        nv=nv,
        kind="friction",
        info={"units": "viscous [N·m·s/rad], Coulomb [N·m]"},
    )


def _base(
    robot,
    include_friction=True,
    include_armature=True,
    margin=0.3,
    floor=1e-3,
    n_samples=None,
    seed=0,
    rtol=1e-9,
    **options,
) -> ParameterSpace:
    r"""Identifiable (base) parameters by a rank-revealing QR of stacked regressors.

    .. math::

        W_s = [W(x_1); \dots; W(x_N)] \Pi = Q [R_{11}\ R_{12}],\quad
        \theta_b = \phi_B + R_{11}^{-1}R_{12}\,\phi_D

    where :math:`\Pi` is the column pivoting, :math:`B` the first :math:`r` = rank columns and
    :math:`D` the rest (dependent or unidentifiable). Then :math:`W\phi = W_B\theta_b + W\phi_0`
    with :math:`\phi_0` holding only the parameters not included (friction), at every state.
    """
    model = robot.model
    nv = model.nv
    k = 10 * (model.njoints - 1)
    phi = _phi_of(model, include_friction)
    cols = np.arange(k + (nv if include_armature else 0))
    rng = np.random.default_rng(seed)
    n_samples = int(n_samples or max(30, 4 * cols.size // max(nv, 1)))
    data = model.createData()
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    blocks = []
    from arc_pin.dynamics import full_regressor

    for _ in range(n_samples):
        q = rng.uniform(lo, hi)
        dq, dqr, ddqr = rng.standard_normal((3, nv))
        blocks.append(full_regressor(model, data, q, dq, dqr, ddqr, check=False)[:, cols])
    Ws = np.vstack(blocks)
    scale = np.linalg.norm(Ws, axis=0)
    scale[scale == 0] = 1.0
    _, R, piv = scipy.linalg.qr(Ws / scale, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    r = int(np.sum(diag > rtol * diag[0]))
    B, D = piv[:r], piv[r:]
    beta = scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:]) if D.size else np.zeros((r, 0))
    # undo the column scaling: W_D = W_B beta_true, beta_true = diag(1/sB) beta diag(sD)
    beta = beta / scale[B][:, None] * scale[D][None, :]
    nominal = phi[cols[B]] + beta @ phi[cols[D]]
    P = np.zeros((phi.size, r))
    P[cols[B], np.arange(r)] = 1.0
    phi0 = phi.copy()
    phi0[cols] = 0.0
    all_names = _names_links(robot) + [f"{n}.armature" for n in robot.joint_names]
    names = [f"base[{all_names[c]}]" for c in cols[B]]
    lower, upper = _margin_bounds(nominal, margin, floor)
    nominal, lower, upper = _apply_overrides(names, nominal, lower, upper, options)
    _no_more(options, "base")
    return ParameterSpace(
        names,
        nominal,
        lower,
        upper,
        phi0,
        P,
        nv=nv,
        kind="base",
        info={
            "rank": r,
            "n_columns": int(cols.size),
            "n_samples": n_samples,
            "seed": seed,
            "independent": [all_names[c] for c in cols[B]],
            "dependent": [all_names[c] for c in cols[D]],
            "beta": beta.tolist(),
            "note": "theta_b = phi_B + beta phi_D; phi(theta) is torque-equivalent, not the physical phi",
        },
    )


def _no_more(options: dict, kind: str) -> None:
    if options:
        raise ParameterError(f"unknown option(s) {sorted(options)} for parameter space {kind!r}")


_BUILDERS: dict[str, Callable[..., ParameterSpace]] = {
    "payload": _payload,
    "payload_inertial": _payload_inertial,
    "scara_p": _scara_p,
    "links": _links,
    "base": _base,
    "friction": _friction,
}


def make_parameter_space(robot, uncertain: str | ParameterSpace, **options) -> ParameterSpace:
    r"""Build the uncertain-parameter space of ``robot``.

    Args:
        robot: an :class:`arc_pin.robots.Robot`.
        uncertain: a preset name or a ready :class:`ParameterSpace` (checked against the robot and
            returned). Presets:

            * ``"payload"``: θ = m_p [kg], the payload mass along the robot's payload law (for the
              chapter-7 SCARA, (7.80) with Ωθ = (−0.00001, 10.00001) kg of section 7.3). φ0 is the
              robot *without* payload; nominal = the robot's payload mass (0 if none).
            * ``"payload_inertial"``: the 10 parameters of the payload body in its frame.
            * ``"scara_p"``: the lumped p1, p2, p3 [kg·m²] of (7.80) (planar 2-link arms; chapter 8).
            * ``"links"``: all 10 nb standard parameters (payload merged), bounds nominal ± ``margin``
              relative, at least ± ``floor`` (absolute, for zero nominal entries).
            * ``"base"``: identifiable base parameters (rank-revealing QR of stacked regressors at
              ``n_samples`` seeded random states, ``seed``), links + armature (``include_armature``).
            * ``"friction"``: viscous [N·m·s/rad] and Coulomb [N·m] friction per joint (bounds >= 0).
        **options: ``include_friction`` (default True: the model's friction is in f0 — pass False
            for the dissertation's controllers, which lump friction into f̃), ``margin``, ``floor``,
            ``nominal``, ``bounds=(lower, upper)``, ``lower``, ``upper``, and for ``"base"``
            ``n_samples``, ``seed``, ``rtol``, ``include_armature``.

    Raises:
        ParameterError: unknown preset or option, or a preset that does not apply to the robot.
        BoundsError: lower >= upper or nominal outside the bounds.
        ShapeError: bounds of the wrong shape.
    """
    if isinstance(uncertain, ParameterSpace):
        if uncertain.nv != robot.nv or uncertain.nb != robot.model.njoints - 1:
            raise ShapeError(
                f"parameter space is for nv={uncertain.nv}, nb={uncertain.nb}; robot "
                f"{robot.name!r} has nv={robot.nv}, nb={robot.model.njoints - 1}"
            )
        if options:
            raise ParameterError(f"options {sorted(options)} cannot be applied to a ready ParameterSpace")
        return uncertain
    try:
        builder = _BUILDERS[uncertain]
    except (KeyError, TypeError):
        raise ParameterError(
            f"unknown parameter space {uncertain!r}; expected one of {list(PRESETS)} or a ParameterSpace"
        ) from None
    space = builder(robot, **options)
    assert space.n_phi == n_phi(robot.model)
    return space
