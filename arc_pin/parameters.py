r"""Uncertain-parameter spaces: θ with bounds Ωθ and an affine map to Pinocchio's parameters.

The full "physical" parameter vector of a model with :math:`n_b` moving bodies is

.. math::

    \phi = [\pi_1, \dots, \pi_{n_b}, J_a, F_v, F_c] \in \mathbb{R}^{10 n_b + 3 n_v}

(Pinocchio's 10 dynamic parameters per body, armature, viscous and Coulomb friction; see
:func:`arc_pin.dynamics.dynamic_parameters`). An uncertain parameter vector θ enters affinely,
:math:`\phi = \phi_0 + P\theta`, so that with the full regressor :math:`W` of
:func:`arc_pin.dynamics.full_regressor`

.. math::

    f_0 + Y\theta = W\phi_0 + W P\theta
        = M(q)\ddot q_r + C(q, \dot q)\dot q_r + G(q) + J_a\ddot q_r + F_v\dot q + F_c\,\mathrm{sign}(\dot q),

the linear parametrization (7.2) of Yao (1996) (:math:`f_0 = W\phi_0`, :math:`Y = WP`) with
:math:`\theta \in \Omega_\theta = \{\theta_{\min} \le \theta \le \theta_{\max}\}` (7.4).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from arc_pin._checks import as_vector
from arc_pin._jit import jit, matvec
from arc_pin.dynamics import (
    SlotineLiRegressor,
    check_data,
    check_state,
    dynamic_parameters,
    n_phi,
    slotine_li_regressor,
)
from arc_pin.errors import BoundsError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "PRESETS",
    "PARAM_NAMES",
    "ParameterSpace",
    "RegressorLayout",
    "SpaceRegressor",
    "make_parameter_space",
    "map_columns",
]

#: Pinocchio's order of the 10 dynamic parameters of a body.
PARAM_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
PRESETS = ("payload", "payload_inertial", "scara_p", "links", "base", "friction")

#: Chapter-7 payload bounds Ωθ = (−0.00001, m_pmax + 0.00001), m_pmax = 10 kg (section 7.3).
DEFAULT_PAYLOAD_BOUNDS = (-1e-5, 10.0 + 1e-5)


_vector = as_vector


@jit
def map_columns(Ysl, dq, ddqr, identity, rows, P_rows, phi0_rb, nominal, tail_kind, tail_joint, P_tail):
    r"""The linear parametrization (7.2) :math:`(f_0, Y)` from the Slotine–Li regressor :math:`Y_{SL}`.

    .. math::
        Y = Y_{SL}[:, r]\,P_r + (\text{friction/armature columns}),\qquad
        f_0 = Y_{SL}\,\phi_{0,rb} + J_{a0}\circ\ddot q_r + F_{v0}\circ\dot q
            + F_{c0}\circ\mathrm{sign}(\dot q)

    with the arrays of a :class:`RegressorLayout` (its :meth:`~RegressorLayout.args`): ``identity``
    (:math:`Y = Y_{SL}`), ``rows`` :math:`r` and ``P_rows`` :math:`P_r` (the rigid-body rows of
    :math:`P` that are non-zero), ``phi0_rb`` (empty when zero), ``nominal`` (3, nv) = the nominal
    armature, viscous and Coulomb coefficients, and one entry per uncertain friction/armature row of
    :math:`P` (``tail_kind`` 0 armature, 1 viscous, 2 Coulomb; ``tail_joint``; ``P_tail``).
    Returns new arrays ``f0`` (nv,) and ``Y`` (nv, p).
    """
    n = dq.shape[0]
    p = P_rows.shape[1]
    if identity:
        Y = Ysl.copy() if tail_kind.shape[0] else Ysl
    elif rows.shape[0]:
        Y = Ysl[:, rows] @ P_rows
    else:
        Y = np.zeros((n, p))
    f0 = matvec(Ysl, phi0_rb, np.empty(n)) if phi0_rb.shape[0] else np.zeros(n)
    if nominal[0].any():  # the terms that are identically zero are skipped
        f0 += nominal[0] * ddqr
    if nominal[1].any():
        f0 += nominal[1] * dq
    if nominal[2].any():
        f0 += nominal[2] * np.sign(dq)
    for t in range(tail_kind.shape[0]):
        j = tail_joint[t]
        k = tail_kind[t]
        s = ddqr[j] if k == 0 else (dq[j] if k == 1 else np.sign(dq[j]))
        Y[j] += s * P_tail[t]
    return f0, Y


@dataclass(frozen=True)
class RegressorLayout:
    r"""How a :class:`ParameterSpace` maps the regressor columns: the arguments of :func:`map_columns`.

    The public contract between a parameter space and the code that forms :math:`(f_0, Y)` from
    Pinocchio's regressor itself (the compiled controller step). Arrays are read-only.

    Attributes:
        nb, nv, p: bodies, joints, parameters.
        identity: :math:`Y = Y_{SL}` (θ is every link parameter, ``"links"``).
        rows: the rigid-body rows of :math:`P` that are non-zero (int64, columns of :math:`Y_{SL}`).
        P_rows: those rows of :math:`P`, (len(rows), p).
        phi0_rb: :math:`\phi_0` of the links (10 nb,), or empty when it is zero.
        nominal: (3, nv) nominal armature, viscous and Coulomb coefficients (rows of :math:`\phi_0`).
        tail_kind, tail_joint, P_tail: the uncertain armature/friction rows of :math:`P`.
        needs_rigid_body: whether :math:`Y_{SL}` is needed at all.
    """

    nb: int
    nv: int
    p: int
    identity: bool
    rows: np.ndarray
    P_rows: np.ndarray
    phi0_rb: np.ndarray
    nominal: np.ndarray
    tail_kind: np.ndarray
    tail_joint: np.ndarray
    P_tail: np.ndarray
    needs_rigid_body: bool

    @classmethod
    def of(cls, phi0: np.ndarray, P: np.ndarray, nb: int, nv: int) -> RegressorLayout:
        r"""The layout of :math:`\phi = \phi_0 + P\theta` for ``nb`` bodies and ``nv`` joints."""
        k = 10 * nb
        p = P.shape[1]
        nz = np.nonzero(np.any(P != 0.0, axis=1))[0]
        rows = nz[nz < k].astype(np.int64)
        tail = nz[nz >= k]
        Prb = P[:k]
        identity = bool(p == k and np.array_equal(Prb, np.eye(k)))
        phi0_rb = phi0[:k] if np.any(phi0[:k] != 0.0) else np.zeros(0)

        def ro(a, dtype=float):
            a = np.ascontiguousarray(a, dtype=dtype)
            a.setflags(write=False)
            return a

        return cls(
            nb=nb,
            nv=nv,
            p=p,
            identity=identity,
            rows=ro(rows, np.int64),
            P_rows=ro(P[rows].reshape(rows.size, p)),
            phi0_rb=ro(phi0_rb),
            nominal=ro(phi0[k:].reshape(3, nv)),
            tail_kind=ro((tail - k) // nv, np.int64),
            tail_joint=ro((tail - k) % nv, np.int64),
            P_tail=ro(P[tail].reshape(tail.size, p)),
            needs_rigid_body=bool(rows.size) or bool(phi0_rb.size),
        )

    def args(self) -> tuple:
        """The arguments of :func:`map_columns` after ``(Ysl, dq, ddqr)``, in its order."""
        return (
            self.identity,
            self.rows,
            self.P_rows,
            self.phi0_rb,
            self.nominal,
            self.tail_kind,
            self.tail_joint,
            self.P_tail,
        )


class SpaceRegressor:
    r"""The (f0, Y) callable (7.2) of a :class:`ParameterSpace` on one model, owning its buffers.

    ``reg = space.bind(model)``; ``f0, Y = reg(q, dq, dqr, ddqr)``. It owns a
    :class:`~arc_pin.dynamics.SlotineLiRegressor` (its ``pin.Data`` objects), so two regressors of one
    model can run in two threads; one regressor must not be called from two threads at once.

    Attributes:
        space: the parameter space; model: the ``pin.Model``; layout: ``space.layout``;
        slotine_li: the :class:`~arc_pin.dynamics.SlotineLiRegressor`.
    """

    def __init__(self, space: ParameterSpace, model: pin.Model):
        if model.nv != space.nv or model.njoints - 1 != space.nb:
            raise ShapeError(
                f"model has nv={model.nv}, nb={model.njoints - 1}; this parameter space "
                f"expects nv={space.nv}, nb={space.nb}"
            )
        self.space = space
        self.model = model
        self.layout = space.layout
        self.slotine_li = SlotineLiRegressor(model)
        self._args = space.layout.args()
        self._empty = np.zeros((model.nv, 0))

    def __call__(self, q, dq, dqr, ddqr, *, check: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``(f0 (nv,), Y (nv, p))`` at the state; ``check=True`` validates shapes and finiteness."""
        if check:
            q, dq, dqr, ddqr = check_state(self.model, q, dq, dqr, ddqr)
        Ysl = self.slotine_li(q, dq, dqr, ddqr, check=False) if self.layout.needs_rigid_body else self._empty
        return map_columns(Ysl, dq, ddqr, *self._args)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class ParameterSpace:
    r"""Uncertain parameters θ: names, nominal θ0, bounds Ωθ and the affine map φ = φ0 + P θ.

    A value object: arrays are read-only; :meth:`with_bounds` returns a new space.

    Attributes:
        names: one name per parameter.
        nominal: θ0 (p,), the nominal value (lower <= nominal <= upper).
        lower, upper: θmin, θmax (p,), lower < upper (Ωθ of (7.4)).
        phi0: φ0 (10 nb + 3 nv,).
        P: (10 nb + 3 nv, p).
        kind: the preset that built it (or ``"custom"``).
        info: JSON-able notes (e.g. the base-parameter column choice).
    """

    def __init__(
        self,
        names: Sequence[str],
        nominal,
        lower,
        upper,
        phi0,
        P,
        *,
        nv: int,
        kind: str = "custom",
        info: dict | None = None,
    ):
        names = tuple(str(n) for n in names)
        p = len(names)
        if len(set(names)) != p:
            raise ParameterError(f"parameter names must be unique, got {names}")
        nv = int(nv)
        n = np.asarray(phi0).shape[0] if np.ndim(phi0) == 1 else -1
        if n < 3 * nv or (n - 3 * nv) % 10:
            raise ShapeError(f"phi0 must have shape (10*nb + 3*nv,) with nv={nv}, got {np.shape(phi0)}")
        self.nv = nv
        self.nb = (n - 3 * nv) // 10
        phi0 = _vector(phi0, n, "phi0")
        P = np.array(P, dtype=float)
        if P.shape != (n, p):
            raise ShapeError(f"P must have shape ({n}, {p}) (len(phi) x number of names), got {P.shape}")
        if not np.isfinite(P).all():
            raise NonFiniteError("P must be finite")
        nominal = _vector(nominal, p, "nominal")
        lower = _vector(lower, p, "lower bounds")
        upper = _vector(upper, p, "upper bounds")
        bad = np.nonzero(~(lower < upper))[0]
        if bad.size:
            raise BoundsError(
                "lower bounds must be < upper bounds; violated for "
                + ", ".join(f"{names[i]} ({lower[i]} >= {upper[i]})" for i in bad)
            )
        bad = np.nonzero((nominal < lower) | (nominal > upper))[0]
        if bad.size:
            raise BoundsError(
                "nominal values must lie in [lower, upper]; violated for "
                + ", ".join(f"{names[i]} ({nominal[i]} not in [{lower[i]}, {upper[i]}])" for i in bad)
            )
        self.names = names
        self.nominal = _readonly(nominal)
        self.lower = _readonly(lower)
        self.upper = _readonly(upper)
        self.phi0 = _readonly(phi0)
        self.P = _readonly(P)
        self.kind = kind
        self.info = dict(info or {})
        self._precompute()

    def _precompute(self) -> None:
        #: the public column layout (what :func:`map_columns` and the compiled controller read)
        self.layout = RegressorLayout.of(self.phi0, self.P, self.nb, self.nv)

    def bind(self, model: pin.Model) -> SpaceRegressor:
        """The (f0, Y) callable of this space on ``model``, owning its ``pin.Data`` (one per thread)."""
        return SpaceRegressor(self, model)

    # --- value-object API -------------------------------------------------------------------
    @property
    def p(self) -> int:
        """Number of uncertain parameters."""
        return len(self.names)

    @property
    def n_phi(self) -> int:
        """Length of φ, ``10 nb + 3 nv``."""
        return self.phi0.shape[0]

    def phi(self, theta) -> np.ndarray:
        """The full parameter vector φ = φ0 + P θ (torque-equivalent; for ``"base"`` not the physical one)."""
        return self.phi0 + self.P @ _vector(theta, self.p, "theta")

    def check_theta(self, theta) -> np.ndarray:
        """θ as a float (p,) array; ShapeError / NonFiniteError otherwise."""
        return _vector(theta, self.p, "theta")

    def contains(self, theta) -> bool:
        """Whether θ lies in Ωθ = [lower, upper]."""
        t = self.check_theta(theta)
        return bool(np.all(t >= self.lower) and np.all(t <= self.upper))

    def with_bounds(self, lower=None, upper=None, nominal=None) -> ParameterSpace:
        """A copy with other bounds and/or nominal value (each (p,) or a scalar broadcast)."""

        def pick(x, cur):
            if x is None:
                return cur
            a = np.array(x, dtype=float)
            return np.full(self.p, float(a)) if a.ndim == 0 else a

        return ParameterSpace(
            self.names,
            pick(nominal, self.nominal),
            pick(lower, self.lower),
            pick(upper, self.upper),
            self.phi0,
            self.P,
            nv=self.nv,
            kind=self.kind,
            info=self.info,
        )

    def __repr__(self) -> str:
        more = "..." if self.p > 6 else ""
        return f"ParameterSpace(kind={self.kind!r}, p={self.p}, names={self.names[:6]}{more})"

    # --- regressor --------------------------------------------------------------------------
    def regressor(
        self, model: pin.Model, data: pin.Data, q, dq, dqr, ddqr, *, check: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        r"""The linear parametrization (7.2): :math:`(f_0, Y)` with :math:`f_0 + Y\theta = W\phi`.

        .. math::

            f_0 = W(q, \dot q, \dot q_r, \ddot q_r)\,\phi_0,\qquad Y = W(q, \dot q, \dot q_r, \ddot q_r)\,P,

        so that :math:`f_0 + Y\theta = M\ddot q_r + C(q, \dot q)\dot q_r + G + J_a\ddot q_r + F_v\dot q
        + F_c\,\mathrm{sign}(\dot q)` at :math:`\phi = \phi_0 + P\theta`. Only the rows of ``P`` that
        are non-zero are multiplied (a payload space touches 10 columns of :math:`Y_{SL}`).

        Args:
            model: a ``pin.Model`` with this space's kinematics (only kinematics and gravity are
                used; inertias come from φ).
            data: a ``pin.Data`` of ``model``.
            q: configuration (nq,) [rad].
            dq: velocity (nv,) [rad/s] (argument of C and of the friction).
            dqr: reference velocity (nv,) [rad/s].
            ddqr: reference acceleration (nv,) [rad/s²].
            check: validate shapes and finiteness (``False`` in hot loops after validating once).

        Returns:
            ``f0`` (nv,) [N·m] and ``Y`` (nv, p).
        """
        if check:
            if model.nv != self.nv or model.njoints - 1 != self.nb:
                raise ShapeError(
                    f"model has nv={model.nv}, nb={model.njoints - 1}; this parameter space "
                    f"expects nv={self.nv}, nb={self.nb}"
                )
            check_data(model, data)
            q, dq, dqr, ddqr = check_state(model, q, dq, dqr, ddqr)
        L = self.layout
        if L.needs_rigid_body:
            Ysl = slotine_li_regressor(model, data, q, dq, dqr, ddqr, check=False)
        else:
            Ysl = np.zeros((self.nv, 0))
        f0, Y = map_columns(Ysl, dq, ddqr, *L.args())
        if check and not (np.isfinite(f0).all() and np.isfinite(Y).all()):
            raise NonFiniteError(
                "the regressor (f0, Y) overflowed to non-finite values at finite inputs "
                f"(max |q̇| = {np.max(np.abs(dq)):.3g}, max |q̇r| = {np.max(np.abs(dqr)):.3g}); expected "
                "velocities and accelerations of a physical motion"
            )
        return f0, Y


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
