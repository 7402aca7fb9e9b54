r"""The one composable chapter-7 law: ARC = robust baseline + projected parameter adaptation.

All ten controllers of Table 7.1 are this law with parts switched on or off (``presets.py``). With
the dynamic sliding mode of ``sliding.py`` (:math:`\sigma, \dot q_r, \ddot q_r, x_\sigma`) the law is

.. math::
    u = \underbrace{f_0(\cdot) + Y(\cdot)\,\hat\theta_\pi}_{\text{model compensation}}
        + f_c
        - K_\sigma\sigma - K_x x_\sigma - \gamma_5\lVert x_\sigma\rVert^2\sigma
        + \bar h\!\left(-h_s\frac{\sigma}{\lVert\sigma\rVert}\right)

where the parts are

* **model compensation** (``compensation``):
  ``"none"`` (NPID (7.48), PIDAC (7.53));
  ``"actual"``: :math:`f_0(q,\dot q,\dot q_r,\ddot q_r) + Y(q,\dot q,\dot q_r,\ddot q_r)\hat\theta_\pi`
  (ASMC (7.17), SLAC, Remark 22);
  ``"desired"``:
  :math:`f_0(q_d,\dot q_d,\dot q_d,\ddot q_d) + Y(q_d,\dot q_d,\dot q_d,\ddot q_d)\hat\theta_\pi`
  (DCARC (7.34), DCAL Remark 25, DCRC, ARCAG (7.65)); it depends on the trajectory only and is
  cached on the control grid (:meth:`ARCController.precompute` fills the cache ahead of time);
* **parameter adaptation** (``adaptation``): ``"off"`` (θ̂ ≡ θ̂(0), DCRC);
  ``"projection"``: :math:`\dot{\hat\theta} = \mathrm{Proj}(-\Gamma\tau)` (7.28), so
  :math:`\hat\theta_\pi = \hat\theta \in \bar\Omega_\theta`;
  ``"smooth"``: :math:`\dot{\hat\theta} = -\Gamma\tau`, :math:`\hat\theta_\pi = \pi(\hat\theta)` (3.54);
  ``"gradient"``: :math:`\dot{\hat\theta} = -\Gamma\tau` unprojected (SLAC, DCAL as published).
  The adaptation function is :math:`\tau = Y^T(q,\dot q,\dot q_r,\ddot q_r)\sigma` (7.24) with
  ``"actual"`` compensation and :math:`\tau = Y^T(q_d,\dot q_d,\dot q_d,\ddot q_d)\sigma` (7.36) with
  ``"desired"``;
* **robust term** :math:`\bar h` (``robust``): any object of ``robust.py`` (none, (7.19), (7.20),
  (7.22)) called with :math:`h_s = h_f + h_\theta` (7.16)/(7.33), where
  :math:`h_\theta \ge \lVert Y\tilde\theta_\pi\rVert` for every :math:`\hat\theta_\pi \in \hat\Omega_\theta`
  (7.14)/(7.32). This module uses :math:`h_\theta = \lVert\,|Y|\,\theta_M\rVert` with
  :math:`\theta_{M,j} = \theta_{j,max} - \theta_{j,min} + \varepsilon_{\theta j}` (elementwise absolute
  value): a valid bound, never larger than :math:`\lVert Y\rVert_F\lVert\theta_M\rVert`, and equal to
  (7.15) :math:`\lVert Y\rVert\theta_M` when :math:`p = 1` (the SCARA payload);
* **linear feedback**: :math:`K_\sigma` s.p.d., :math:`K_x = B_\sigma^TP_\sigma` (7.11),
  :math:`\gamma_5 \ge 0`; NPID's constant :math:`f_c` (7.48);
* **gain adaptation** (``gain_adaptation``): :class:`~arc_pin.control.gains.GainAdaptation`
  replaces the diagonal of :math:`K_\sigma`, :math:`\gamma_5` (and :math:`f_c`) by the estimates of
  (7.55) (PIDAC) / (7.66) (ARCAG).

Sampled-data realization (control period :math:`\Delta T`): at :math:`t_k` the law is evaluated
with the measured :math:`q, \dot q` and the current states, then the states are advanced to
:math:`t_{k+1}`: :math:`z` by the exact ZOH map of the compensator, :math:`\hat\theta` by a forward-Euler
step followed by the clip onto :math:`\bar\Omega_\theta` (the discrete (7.28),
:meth:`~arc_pin.control.projection.BoxProjection.step`), the gains by forward Euler. At
:meth:`ARCController.reset` the compensator starts from (7.12), so :math:`\sigma(t_0) = 0`.

The law is written once (:mod:`arc_pin.control.law`: an immutable :class:`~arc_pin.control.law.LawSpec`,
an explicit :class:`~arc_pin.control.law.LawState` and the step functions composed of the parts'
array functions). With numba installed (``pip install arc_pin[fast]``) those functions are
compiled (or loaded from numba's on-disk cache) when the first controller is built, never in
``step``; without numba, or with ``ARC_PIN_NO_NUMBA=1`` set before ``import arc_pin``, Python runs
the same source (:attr:`ARCController.uses_kernel` tells which). With ``"actual"`` compensation on
a :class:`~arc_pin.parameters.SpaceRegressor` (what ``make_controller`` builds) the step makes the
two Pinocchio calls of :func:`~arc_pin.dynamics.slotine_li_regressor` itself and forms :math:`Y`,
:math:`f_0` by :func:`~arc_pin.parameters.map_columns` with the space's public
:class:`~arc_pin.parameters.RegressorLayout`. Parameters are read at construction: change gains by
building a new controller.

Threading: a controller owns every mutable buffer it uses (its state, its cache, its own
``pin.Data``); two controllers may run in two threads, one controller must not.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from arc_pin._checks import as_gain_matrix
from arc_pin._jit import NUMBA, compiled_entry
from arc_pin.control import law
from arc_pin.control.desired import DesiredSamples
from arc_pin.control.gains import GainAdaptation
from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.control.robust import BoundaryLayer, ModifiedBoundaryLayer, NoRobust, TanhRobust
from arc_pin.control.signals import LawSignals
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import BoundsError, GainError, NonFiniteError, NotResetError, ShapeError, TrajectoryError
from arc_pin.parameters import ParameterSpace, SpaceRegressor

if TYPE_CHECKING:
    from arc_pin.control.defaults import HoldDesign

__all__ = ["ARCController", "as_gain_matrix", "COMPENSATIONS", "ADAPTATIONS", "Regressor"]

#: A regressor callable ``(q, dq, dqr, ddqr) -> (f0 (n,), Y (n, p))`` with
#: ``f0 + Y θ = M(q) q̈r + C(q, q̇) q̇r + G(q) (+ armature, friction at q̇)`` (7.2).
Regressor = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

COMPENSATIONS = law.COMPENSATIONS
ADAPTATIONS = law.ADAPTATIONS

_pin_regressor = pin.computeJointTorqueRegressor
_F64 = np.dtype(np.float64)
_S8 = (8,)
_ROBUST_CODES = {NoRobust: law.R_NONE, ModifiedBoundaryLayer: law.R_MODIFIED}
_ROBUST_CODES.update({BoundaryLayer: law.R_BOUNDARY_LAYER, TanhRobust: law.R_TANH})


def _gamma(Gamma, p: int) -> np.ndarray:
    """The diagonal adaptation rate Γ (p,) from a scalar, (p,) or a diagonal (p, p); GainError else."""
    g = np.asarray(Gamma if Gamma is not None else 1.0, dtype=float)
    if g.ndim == 2:
        if g.shape != (p, p) or np.count_nonzero(g - np.diag(np.diag(g))):
            raise GainError(
                f"Gamma must be diagonal ({p},{p}) (the box projection (7.28) is componentwise); "
                f"got {g.shape}"
            )
        g = np.diag(g)
    g = np.broadcast_to(g, (p,)).copy() if g.ndim == 0 or g.shape == (p,) else g
    if g.shape != (p,):
        raise GainError(f"Gamma must be a scalar, ({p},) or diagonal ({p},{p}); got shape {g.shape}")
    if not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise GainError(f"Gamma must be finite and > 0; got {g}")
    return g


def _theta0(theta0, proj: BoxProjection) -> np.ndarray:
    p = proj.lower.size
    th0 = np.atleast_1d(np.asarray(theta0, dtype=float)).reshape(-1)
    if th0.shape != (p,):
        raise ShapeError(f"theta0 must have shape ({p},); got {th0.shape}")
    if not np.all(np.isfinite(th0)):
        raise NonFiniteError(f"theta0 must be finite; got {th0}")
    if not proj.contains(th0):
        raise BoundsError(
            f"theta0 must lie in Omega_theta = [lower, upper]; got {th0} with "
            f"lower={proj.lower}, upper={proj.upper}"
        )
    return th0


def _fused_regressor(reg) -> SpaceRegressor | None:
    """The :class:`SpaceRegressor` behind ``reg`` (itself, or a callable exposing ``space`` and ``model``)."""
    if isinstance(reg, SpaceRegressor):
        return reg
    space, model = getattr(reg, "space", None), getattr(reg, "model", None)
    if not isinstance(space, ParameterSpace) or model is None:
        return None
    try:
        own = space.bind(model)
    except (ShapeError, AttributeError, TypeError):
        return None
    # the callable must be that space's regressor: compare once at a seeded random state
    rng = np.random.default_rng(12345)
    q = rng.uniform(-1.0, 1.0, model.nq)
    dq, dqr, ddqr = rng.standard_normal((3, model.nv))
    f0_ref, Y_ref = (np.asarray(a, dtype=float) for a in reg(q, dq, dqr, ddqr))
    f0, Y = own(q, dq, dqr, ddqr)
    scale = 1.0 + max(float(np.max(np.abs(Y_ref), initial=0.0)), float(np.max(np.abs(f0_ref), initial=0.0)))
    if Y.shape != Y_ref.shape or f0.shape != f0_ref.shape:
        return None
    if np.max(np.abs(Y - Y_ref), initial=0.0) > 1e-10 * scale or np.max(np.abs(f0 - f0_ref)) > 1e-10 * scale:
        return None
    return own


def _measured(y) -> tuple[Any, Any]:
    """``(q, dq)`` of a :class:`~arc_pin.protocols.Measurement` (or any ``(q, dq, ...)`` sequence)."""
    if not isinstance(y, (tuple, list)) or len(y) < 2:
        raise ShapeError(
            "expected a Measurement (q, dq, force), or step(t, q, dq) with two vectors; got "
            f"{type(y).__name__}"
        )
    return y[0], y[1]


class ARCController(DesiredSamples, LawSignals):
    r"""The chapter-7 law built from parts (see the module docstring for the math).

    Args:
        nv: number of joints :math:`n` (q and q̇ have this size).
        trajectory: callable ``t -> (qd, dqd, ddqd)`` [rad, rad/s, rad/s²].
        compensator: the dynamic sliding mode (7.5)–(7.12).
        K_sigma: :math:`K_\sigma` s.p.d. [N·m·s/rad]; scalar, diagonal (n,) or (n, n).
            Ignored (replaced by :math:`\hat K_\sigma`) when ``gain_adaptation`` is given.
        K_x: :math:`K_x`, shape (n, n_c + n) [N·m/rad·(…)]; ``None`` means 0. Use
            :meth:`DynamicCompensator.kx_from_lyapunov` for :math:`B_\sigma^T P_\sigma`.
        gamma5: :math:`\gamma_5 \ge 0` of :math:`\gamma_5\lVert x_\sigma\rVert^2\sigma`.
        compensation: ``"none"``, ``"actual"`` or ``"desired"``.
        regressor: (f0, Y) callable (7.2), required unless ``compensation == "none"``.
        theta0: initial estimate :math:`\hat\theta(0)`, (p,).
        lower, upper: :math:`\Omega_\theta` bounds, (p,) each, lower < upper.
        adaptation: ``"off"``, ``"projection"`` (7.28), ``"smooth"`` (3.54) or ``"gradient"``.
        Gamma: adaptation rate :math:`\Gamma` (diagonal, scalar or (p,)); > 0.
        eps_theta: :math:`\varepsilon_\theta` (scalar or (p,)), projection margin used in
            :math:`\theta_M` and by the smooth projection.
        robust: robust term :math:`\bar h` (an object of ``robust.py``); ``None`` = none.
        h_f: :math:`h_f \ge 0` [N·m], the bound (7.3) on the lumped disturbance/friction (constant).
        f_c: NPID's constant feed-forward :math:`f_c` [N·m] (7.48), (n,); ``None`` = 0.
        gain_adaptation: (7.55)/(7.66) laws, or ``None``.
        control_dt: control period :math:`\Delta T` [s].
        torque_limit: optional :math:`|u_i| \le u_{i,max}` [N·m] applied to the output (the plant
            saturates anyway; this keeps the recorded torque physical).
        name: label (the preset name).
    """

    def __init__(
        self,
        nv: int,
        trajectory,
        compensator: DynamicCompensator,
        K_sigma,
        *,
        K_x=None,
        gamma5: float = 0.0,
        compensation: str = "none",
        regressor: Regressor | None = None,
        theta0=None,
        lower=None,
        upper=None,
        adaptation: str = "off",
        Gamma=None,
        eps_theta=1e-5,
        robust=None,
        h_f: float = 0.0,
        f_c=None,
        gain_adaptation: GainAdaptation | None = None,
        control_dt: float = 1e-3,
        torque_limit=None,
        name: str = "ARC",
    ):
        n = self.nv = int(nv)
        self.name = name
        if not callable(trajectory):
            raise TrajectoryError(f"trajectory must be a callable t -> (qd, dqd, ddqd); got {trajectory!r}")
        self.trajectory = trajectory
        if not isinstance(compensator, DynamicCompensator) or compensator.nv != n:
            raise GainError(f"compensator must be a DynamicCompensator for {n} joints")
        self.compensator = comp = compensator
        if not (math.isfinite(control_dt) and control_dt > 0):
            raise GainError(f"control_dt must be a finite period > 0 [s]; got {control_dt}")
        self.control_dt = float(control_dt)
        if compensation not in COMPENSATIONS:
            raise GainError(f"compensation must be one of {COMPENSATIONS}; got {compensation!r}")
        if adaptation not in ADAPTATIONS:
            raise GainError(f"adaptation must be one of {ADAPTATIONS}; got {adaptation!r}")
        self.compensation, self.adaptation = compensation, adaptation

        # --- linear feedback ---------------------------------------------------------------------
        self.gain_adaptation = gain_adaptation
        if gain_adaptation is not None:
            if gain_adaptation.nv != n:
                raise GainError(f"gain_adaptation is for {gain_adaptation.nv} joints; expected {n}")
            gain_adaptation.check_step(self.control_dt)
            self.K_sigma = gain_adaptation.K_matrix()
        else:
            self.K_sigma = as_gain_matrix("K_sigma", K_sigma, n)
        m = comp.nc + n
        self.K_x = np.zeros((n, m)) if K_x is None else np.asarray(K_x, dtype=float)
        if self.K_x.shape != (n, m):
            raise GainError(f"K_x must have shape ({n}, {m}) = (n, n_c + n); got {self.K_x.shape}")
        if not np.all(np.isfinite(self.K_x)):
            raise GainError(f"K_x must be finite; got {self.K_x}")
        if not (math.isfinite(gamma5) and gamma5 >= 0):
            raise GainError(f"gamma5 must be finite and >= 0; got {gamma5}")
        self.gamma5 = float(gamma5)
        #: the :class:`~arc_pin.control.defaults.HoldDesign` of a DCRC(I) built by
        #: :func:`~arc_pin.control.presets.make_controller` with default gains (its predicted final
        #: error and what limited it); None otherwise
        self.hold_design: HoldDesign | None = None
        self.f_c = None if f_c is None else np.asarray(f_c, dtype=float)
        if self.f_c is not None and (self.f_c.shape != (n,) or not np.all(np.isfinite(self.f_c))):
            raise GainError(f"f_c must be a finite vector of shape ({n},); got {f_c!r}")
        if not (math.isfinite(h_f) and h_f >= 0):
            raise GainError(f"h_f must be finite and >= 0 [N·m]; got {h_f}")
        self.h_f = float(h_f)
        self.robust = NoRobust() if robust is None else robust
        if type(self.robust) not in _ROBUST_CODES:
            raise GainError(
                f"robust must be one of {[c.__name__ for c in _ROBUST_CODES]} (arc_pin.control.robust); "
                f"got {type(self.robust).__name__}"
            )

        # --- model and parameters ----------------------------------------------------------------
        if compensation != "none" and regressor is None:
            raise GainError(f"compensation={compensation!r} needs a regressor (q, dq, dqr, ddqr) -> (f0, Y)")
        self.regressor = regressor
        if compensation == "none":
            if adaptation != "off":
                raise GainError("parameter adaptation needs model compensation ('actual' or 'desired')")
            self.theta0 = self.lower = self.upper = np.zeros(0)
        else:
            if theta0 is None or lower is None or upper is None:
                raise BoundsError("model compensation needs theta0, lower and upper (the set Omega_theta)")
            proj = BoxProjection(lower, upper)  # checks lower < upper (BoundsError)
            self.lower, self.upper = proj.lower, proj.upper
            self.theta0 = _theta0(theta0, proj)
        self.p = p = self.lower.size
        eps = np.broadcast_to(np.asarray(eps_theta, dtype=float), (p,)).copy()
        if np.any(eps <= 0) or not np.all(np.isfinite(eps)):
            raise BoundsError(f"eps_theta must be finite and > 0; got {eps}")
        self.eps_theta = eps
        #: θ_M,j = θ_j,max − θ_j,min + ε_θj (7.15)
        self.theta_M = (self.upper - self.lower) + eps
        self._smooth = SmoothProjection(self.lower, self.upper, eps) if adaptation == "smooth" else None
        self.Gamma = _gamma(Gamma, p) if adaptation != "off" else np.zeros(p)
        if torque_limit is None:
            self.torque_limit = None
        else:
            lim = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n,)).copy()
            if np.any(~(lim > 0)):
                raise GainError(f"torque_limit must be > 0 (inf allowed) [N·m]; got {lim}")
            self.torque_limit = None if np.all(np.isinf(lim)) else lim

        #: the immutable law (which parts, which gains) and the explicit state
        self.spec = self._law_spec()
        self.law_state = law.LawState(self.spec)
        self._cache: dict[int, np.ndarray] = {}
        #: the desired trajectory on the grid, (qd, dqd, ddqd) (N, n) each, given to precompute
        self._grid: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: memory bound of the desired-trajectory cache [MB]
        self.cache_mb = 64.0
        self._cache_cap: int | None = None
        self._t0: float | None = None
        self._hot: tuple | None = None
        self._setup_step()

    # --- construction -------------------------------------------------------------------------------
    def _law_spec(self) -> law.LawSpec:
        r"""The :class:`~arc_pin.control.law.LawSpec` of the configured parts.

        ``H`` stacks :math:`\sigma = Sw`, the linear feedback :math:`(K_\sigma S + [0 | K_x])w`
        (without :math:`K_\sigma` when the gains are adapted) and, for ``"actual"``, :math:`y_z` and
        :math:`\dot y_z` (see :meth:`DynamicCompensator.signal_rows`).
        """
        n, p, comp, dt = self.nv, self.p, self.compensator, self.control_dt
        S, Yz, dYz = comp.signal_rows()
        L = np.hstack([np.zeros((n, n)), self.K_x])
        if self.gain_adaptation is None:
            L = L + self.K_sigma @ S
        H = np.vstack([S, L, Yz, dYz] if self.compensation == "actual" else [S, L])
        Ad, Bd = comp.discretize(dt)
        rb, ga = self.robust, self.gain_adaptation
        codes = np.zeros(5, dtype=np.int64)  # the parts (law.C_COMP ... law.C_FC_HAT)
        codes[law.C_COMP] = COMPENSATIONS.index(self.compensation)
        codes[law.C_ADAPT] = ADAPTATIONS.index(self.adaptation)
        codes[law.C_ROBUST] = _ROBUST_CODES[type(rb)]
        codes[law.C_GAINS] = ga is not None
        codes[law.C_FC_HAT] = ga is not None and ga.adapt_fc
        box = np.vstack([self.lower, self.upper, self.eps_theta, self.theta_M, dt * self.Gamma]).reshape(5, p)
        joint = np.zeros((law.JOINT_ROWS, n))
        joint[law.F_C] = 0.0 if self.f_c is None else self.f_c
        joint[law.TORQUE_LIMIT] = np.inf if self.torque_limit is None else self.torque_limit
        joint[law.NEG_TORQUE_LIMIT] = -joint[law.TORQUE_LIMIT]
        joint[law.TANH_EPS] = np.broadcast_to(rb.eps, (n,)) if isinstance(rb, TanhRobust) else 1.0
        sc = np.zeros(10)
        sc[law.H_F], sc[law.GAMMA5], sc[law.DT] = self.h_f, self.gamma5, dt
        if isinstance(rb, ModifiedBoundaryLayer):
            sc[law.DELTA], sc[law.EPS1], sc[law.EPS2] = rb.delta, rb.eps1, rb.eps2
        elif isinstance(rb, BoundaryLayer):
            sc[law.DELTA], sc[law.BETA1] = rb.delta, rb.beta1
        T = np.zeros((0, 0))
        if ga is not None:
            T, K0, rK, lK, g5, fc0, rfc, lfc = ga.law_arrays()
            joint[law.K0], joint[law.RATE_K], joint[law.LEAK_K] = K0, rK, lK
            if ga.adapt_fc:
                joint[law.FC0], joint[law.RATE_FC], joint[law.LEAK_FC] = fc0, rfc, lfc
            sc[law.GAMMA5_0 : law.LEAK_GAMMA5 + 1] = g5
        parts = tuple(int(v) for v in codes[:5])
        return law.LawSpec.of(
            parts,  # type: ignore[arg-type]
            H,
            np.hstack([Ad, Bd]) if comp.nc else np.zeros((0, n)),
            box,
            joint,
            rb.Ks if isinstance(rb, ModifiedBoundaryLayer) else np.zeros((n, n)),
            T,
            sc,
        )

    def _setup_step(self) -> None:
        """The step's compiled entry points (compiled or loaded now, not in ``step``)."""
        n, p = self.nv, self.p
        spec = self.spec
        self._cx = (spec.codes, spec.blob, self.law_state.x)
        self._signal_views, self._signal_index = self._plain_signals()
        self._Y0, self._f00 = np.zeros((n, p)), np.zeros(n)
        self._sl = _fused_regressor(self.regressor) if self.compensation == "actual" else None
        self._desired_sl = _fused_regressor(self.regressor) if self.compensation == "desired" else None
        o = law.sample_layout(n, p, self.compensation == "desired")[3]
        tr = np.zeros(o + (p * n if self.compensation == "desired" else 0))
        z = np.zeros(n)
        scratch = (spec.codes, spec.blob, law.LawState(spec).x)  # the compile runs change no real state
        self._step_fn: Any = None
        self._ref_fn: Any = None
        self._torque_fn: Any = None
        if self.compensation != "actual":
            self._step_fn = compiled_entry(law.step, *scratch, z, z, tr, np.empty(n))
            return
        if self._sl is None:
            self._ref_fn = compiled_entry(law.reference, *scratch, z, z, tr)
            self._torque_fn = law.torque  # a user's regressor: types vary, use the dispatcher
            self._torque_fn(*scratch, z, tr, self._Y0, self._f00, np.empty(n))
            return
        sl = self._sl.slotine_li
        ref = self.law_state.ref  # rows written by law.reference: the polarization u, w and ddqr
        self._pin = (
            sl.model,
            sl.data,
            sl.model0,
            sl.data0,
            sl.zeros,
            ref[law.U_POL],
            ref[law.DDQR],
            ref[law.W_POL],
        )
        codes, blob = law.with_layout(spec, *self._sl.layout.args())  # the law, then the column map
        self._cx = (codes, blob, self.law_state.x)
        q0 = np.zeros(sl.model.nq)
        Ya = _pin_regressor(sl.model, sl.data, q0, z, z)
        Yb = _pin_regressor(sl.model0, sl.data0, q0, z, z)
        scratch = (codes, blob, scratch[2])
        self._ref_fn = compiled_entry(law.reference, *scratch, z, z, tr)
        self._torque_fn = compiled_entry(law.torque_sl, *scratch, z, tr, Ya, Yb, np.empty(n))

    @property
    def uses_kernel(self) -> bool:
        """Whether :meth:`step` runs the law compiled by numba (numba installed, ``ARC_PIN_NO_NUMBA`` unset).

        Both paths run the same source (:mod:`arc_pin.control.law`).
        """
        return NUMBA

    # --- the Controller protocol (arc_pin.protocols) ---------------------------------------------------
    def reset(self, t0: float, q, dq=None) -> None:
        r"""Start at time ``t0`` [s] from the measurement ``y`` (a :class:`~arc_pin.protocols.Measurement`).

        ``reset(t0, q, dq)`` is the same with the two vectors. :math:`\hat\theta = \hat\theta(0)`,
        gains at their initial estimates, :math:`z(0)` from (7.12) so that :math:`\sigma(t_0) = 0`.
        """
        if dq is None:  # a Measurement (q, dq, force)
            q, dq = _measured(q)
        q, dq = self._vectors(q, dq)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            raise NonFiniteError(f"q and dq must be finite; got q={q}, dq={dq}")
        if not math.isfinite(t0):
            raise NonFiniteError(f"t0 must be finite; got {t0}")
        if self._t0 is None or float(t0) != self._t0:
            self._cache = {}
            self._grid = None
        self._t0 = float(t0)
        tr = self._at(float(t0))
        n, nc = self.nv, self.compensator.nc
        st = self.law_state
        st.w[:] = 0.0
        st.w[n : n + nc] = self.compensator.initial_state(q - tr[:n], dq - tr[n : 2 * n])
        st.theta[:] = self.theta0
        st.gains[:] = 0.0 if self.gain_adaptation is None else self.gain_adaptation.initial_state()
        st.y[:] = 0.0
        st.scalars[:] = 0.0
        fused = None if self._sl is None else self._pin
        self._hot = (
            self._t0,
            self.control_dt,
            self._cache,
            (n,),
            *self._cx,
            self._step_fn,
            self._ref_fn,
            self._torque_fn,
            fused,
        )

    def step(self, t: float, q, dq=None) -> np.ndarray:
        r"""The torque :math:`u(t_k)` [N·m], shape (n,), from the measurement ``y`` (or ``q, dq``).

        Then the controller's states (:math:`z`, :math:`\hat\theta`, gains) advance by one control period.

        Raises:
            NotResetError: before :meth:`reset`.
            ShapeError, NonFiniteError: for a q or q̇ of the wrong shape or with NaN/inf, or a NaN t.
            TrajectoryError: if the trajectory returns a wrong shape or non-finite values.
        """
        if dq is None:  # a Measurement (q, dq, force)
            q, dq = _measured(q)
        hot = self._hot  # everything the step needs, as locals (set at reset)
        if hot is None:
            raise NotResetError(f"{self.name}: call reset(t0, q, dq) before step")
        t0, dt, cache, shp, codes, blob, x, step_fn, ref_fn, torque_fn, fused = hot
        try:  # float64 C-contiguous (n,) arrays (the compiled signature), else converted and checked
            if (
                q.dtype is not _F64
                or dq.dtype is not _F64
                or q.strides != _S8
                or dq.strides != _S8
                or q.shape != shp
                or dq.shape != shp
            ):
                q, dq = self._vectors(q, dq)
        except AttributeError:  # not arrays (lists, tuples, ...)
            q, dq = self._vectors(q, dq)
        kf = (t - t0) / dt  # the grid lookup of _at, inlined
        k = round(kf) if -1e15 < kf < 1e15 else 0  # NaN, inf: checked below (a cache miss)
        tr = cache.get(k) if abs(kf - k) < 1e-6 else None
        if tr is None:
            if not math.isfinite(t):
                raise NonFiniteError(f"{self.name}: t must be finite; got {t}")
            tr = self._at(t)
        u = np.empty(shp)
        if step_fn is not None:
            status = step_fn(codes, blob, x, q, dq, tr, u)
        else:
            status = ref_fn(codes, blob, x, q, dq, tr)
            if not status:
                if fused is not None:  # the two Pinocchio calls of slotine_li_regressor
                    model, data, m0, d0, zeros, ru, rdd, rw = fused
                    Ya = _pin_regressor(model, data, q, ru, rdd)
                    Yb = _pin_regressor(m0, d0, q, rw, zeros)
                    status = torque_fn(codes, blob, x, dq, tr, Ya, Yb, u)
                else:
                    ref = self.law_state.ref
                    f0, Y = self._call_regressor(q, dq, ref[law.DQR].copy(), ref[law.DDQR].copy())
                    status = torque_fn(codes, blob, x, dq, tr, Y, f0, u)
        if status:
            self._raise_status(status, t, q, dq)
        return u

    def _raise_status(self, status: int, t: float, q, dq):
        if status == 1:
            raise NonFiniteError(f"{self.name}: q and dq must be finite at t={t}; got q={q}, dq={dq}")
        raise NonFiniteError(
            f"{self.name}: the control law produced a non-finite torque at t={t} "
            f"(sigma={self.law_state.y[: self.nv]}, theta_hat={self.law_state.theta}); check gains and bounds"
        )

    def _vectors(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """q, dq as float64 C-contiguous (n,) arrays; ShapeError otherwise (finiteness: the step)."""
        try:
            q = np.ascontiguousarray(q, dtype=float)
            dq = np.ascontiguousarray(dq, dtype=float)
        except (TypeError, ValueError):
            raise ShapeError(
                f"q and dq must be numeric vectors of shape ({self.nv},); got {q!r:.60} and {dq!r:.60}"
            ) from None
        n = self.nv
        if q.shape != (n,) or dq.shape != (n,):
            raise ShapeError(f"q and dq must have shape ({n},); got {q.shape} and {dq.shape}")
        return q, dq
