r"""The value object :class:`ParameterSpace` (θ, Ωθ, φ = φ0 + Pθ) and its bound :class:`SpaceRegressor`.

See :mod:`arc_pin.parameters` for the math (7.2)/(7.4).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from arc_pin._checks import as_vector
from arc_pin.dynamics import SlotineLiRegressor, check_data, check_state, slotine_li_regressor
from arc_pin.errors import BoundsError, NonFiniteError, ParameterError, ShapeError
from arc_pin.parameters.layout import RegressorLayout, map_columns

__all__ = ["ParameterSpace", "SpaceRegressor"]

_vector = as_vector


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
        return map_columns(Ysl, dqr, ddqr, *self._args)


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

        so that :math:`f_0 + Y\theta = M\ddot q_r + C(q, \dot q)\dot q_r + G + J_a\ddot q_r + F_v\dot q_r
        + F_c\,\mathrm{sign}(\dot q_r)` at :math:`\phi = \phi_0 + P\theta`. Only the rows of ``P`` that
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
        f0, Y = map_columns(Ysl, dqr, ddqr, *L.args())
        if check and not (np.isfinite(f0).all() and np.isfinite(Y).all()):
            raise NonFiniteError(
                "the regressor (f0, Y) overflowed to non-finite values at finite inputs "
                f"(max |q̇| = {np.max(np.abs(dq)):.3g}, max |q̇r| = {np.max(np.abs(dqr)):.3g}); expected "
                "velocities and accelerations of a physical motion"
            )
        return f0, Y
