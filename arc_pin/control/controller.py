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

Speed. With numba installed (``pip install arc_pin[fast]``) :meth:`ARCController.step` runs the
arithmetic of one period in a compiled kernel (:mod:`arc_pin.control._kernels`, compiled or loaded
from numba's on-disk cache when the controller is built, never in ``step``); with ``"actual"``
compensation on a :class:`~arc_pin.parameters.ParameterSpace` regressor the step makes the two
Pinocchio calls of :func:`~arc_pin.dynamics.slotine_li_regressor` itself and the kernel forms
:math:`Y`, :math:`f_0`. Without numba, or with the environment variable ``ARC_PIN_NO_NUMBA=1`` at
construction, the NumPy code below runs; both give the same torques and estimates to rounding
(:attr:`ARCController.uses_kernel` tells which). Parameters are read at construction: change gains
by building a new controller.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable

import numpy as np

from arc_pin.control.gains import GainAdaptation
from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.control.robust import ModifiedBoundaryLayer, NoRobust
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.errors import BoundsError, GainError, NonFiniteError, NotResetError, ShapeError, TrajectoryError

#: A regressor callable ``(q, dq, dqr, ddqr) -> (f0 (n,), Y (n, p))`` with
#: ``f0 + Y θ = M(q) q̈r + C(q, q̇) q̇r + G(q) (+ armature, friction at q̇)`` (7.2).
Regressor = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

COMPENSATIONS = ("none", "actual", "desired")
ADAPTATIONS = ("off", "projection", "smooth", "gradient")

_F64 = np.dtype(np.float64)
_ND = np.ndarray
_S8 = (8,)
_KERNELS: list = []


def kernels_module():
    """:mod:`arc_pin.control._kernels` if numba is importable and ``ARC_PIN_NO_NUMBA`` is not set, else None.

    ``ARC_PIN_NO_NUMBA`` is read at every controller construction (``1``, ``true``, ...: NumPy path;
    unset, empty or ``0``: the kernel when numba is installed).
    """
    if os.environ.get("ARC_PIN_NO_NUMBA", "").strip() not in ("", "0"):
        return None
    if not _KERNELS:
        try:
            from arc_pin.control import _kernels
        except ImportError:
            _kernels = None
        _KERNELS.append(_kernels)
    return _KERNELS[0]


def as_gain_matrix(name: str, value, n: int, *, allow_zero: bool = False) -> np.ndarray:
    """A symmetric positive (semi-)definite (n, n) gain from a scalar, a diagonal (n,) or a matrix.

    Raises:
        GainError: wrong shape, non-finite, not symmetric, or not positive definite (semi-definite
            when ``allow_zero``).
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = float(a) * np.eye(n)
    elif a.ndim == 1:
        if a.shape != (n,):
            raise GainError(
                f"{name} must be a scalar, a diagonal of length {n} or an ({n},{n}) matrix; "
                f"got shape {a.shape}"
            )
        a = np.diag(a)
    if a.shape != (n, n):
        raise GainError(
            f"{name} must be a scalar, a diagonal of length {n} or an ({n},{n}) matrix; got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise GainError(f"{name} must be finite; got {a}")
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12):
        raise GainError(f"{name} must be symmetric; got {a}")
    lam = np.linalg.eigvalsh(0.5 * (a + a.T)).min()
    if (lam < 0) if allow_zero else (lam <= 0):
        kind = "positive semi-definite" if allow_zero else "positive definite"
        raise GainError(f"{name} must be {kind}; smallest eigenvalue is {lam}")
    return a


class ARCController:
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
        if K_x is None:
            self.K_x = np.zeros((n, m))
        else:
            kx = np.asarray(K_x, dtype=float)
            if kx.shape != (n, m):
                raise GainError(f"K_x must have shape ({n}, {m}) = (n, n_c + n); got {kx.shape}")
            if not np.all(np.isfinite(kx)):
                raise GainError(f"K_x must be finite; got {kx}")
            self.K_x = kx
        if not (math.isfinite(gamma5) and gamma5 >= 0):
            raise GainError(f"gamma5 must be finite and >= 0; got {gamma5}")
        self.gamma5 = float(gamma5)
        if f_c is None:
            self.f_c = None
        else:
            fc = np.asarray(f_c, dtype=float)
            if fc.shape != (n,) or not np.all(np.isfinite(fc)):
                raise GainError(f"f_c must be a finite vector of shape ({n},); got {fc!r}")
            self.f_c = fc
        if not (math.isfinite(h_f) and h_f >= 0):
            raise GainError(f"h_f must be finite and >= 0 [N·m]; got {h_f}")
        self.h_f = float(h_f)
        self.robust = NoRobust() if robust is None else robust
        self._has_robust = not isinstance(self.robust, NoRobust)

        # --- model and parameters ----------------------------------------------------------------
        if compensation != "none" and regressor is None:
            raise GainError(f"compensation={compensation!r} needs a regressor (q, dq, dqr, ddqr) -> (f0, Y)")
        self.regressor = regressor
        if compensation == "none":
            if adaptation != "off":
                raise GainError("parameter adaptation needs model compensation ('actual' or 'desired')")
            self.p = 0
            self.theta0 = np.zeros(0)
            self.lower = self.upper = np.zeros(0)
        else:
            if theta0 is None or lower is None or upper is None:
                raise BoundsError("model compensation needs theta0, lower and upper (the set Omega_theta)")
            proj = BoxProjection(lower, upper)  # checks lower < upper (BoundsError)
            self.lower, self.upper = proj.lower, proj.upper
            self.p = self.lower.size
            th0 = np.atleast_1d(np.asarray(theta0, dtype=float)).reshape(-1)
            if th0.shape != (self.p,):
                raise ShapeError(f"theta0 must have shape ({self.p},); got {th0.shape}")
            if not np.all(np.isfinite(th0)):
                raise NonFiniteError(f"theta0 must be finite; got {th0}")
            if np.any(th0 < self.lower) or np.any(th0 > self.upper):
                raise BoundsError(
                    f"theta0 must lie in Omega_theta = [lower, upper]; got {th0} with "
                    f"lower={self.lower}, upper={self.upper}"
                )
            self.theta0 = th0
            self._box = proj
        eps = np.broadcast_to(np.asarray(eps_theta, dtype=float), (self.p,)).copy()
        if np.any(eps <= 0) or not np.all(np.isfinite(eps)):
            raise BoundsError(f"eps_theta must be finite and > 0; got {eps}")
        self.eps_theta = eps
        #: θ_M,j = θ_j,max − θ_j,min + ε_θj (7.15)
        self.theta_M = (self.upper - self.lower) + eps
        self._smooth = SmoothProjection(self.lower, self.upper, eps) if adaptation == "smooth" else None
        if adaptation != "off":
            g = np.asarray(Gamma if Gamma is not None else 1.0, dtype=float)
            if g.ndim == 2:
                if g.shape != (self.p, self.p) or np.count_nonzero(g - np.diag(np.diag(g))):
                    raise GainError(
                        f"Gamma must be diagonal ({self.p},{self.p}) (the box projection (7.28) "
                        f"is componentwise); got {g.shape}"
                    )
                g = np.diag(g)
            g = np.broadcast_to(g, (self.p,)).copy() if g.ndim == 0 or g.shape == (self.p,) else g
            if g.shape != (self.p,):
                raise GainError(
                    f"Gamma must be a scalar, ({self.p},) or diagonal ({self.p},{self.p}); "
                    f"got shape {g.shape}"
                )
            if not np.all(np.isfinite(g)) or np.any(g <= 0):
                raise GainError(f"Gamma must be finite and > 0; got {g}")
            self.Gamma = g
        else:
            self.Gamma = np.zeros(self.p)

        if torque_limit is None:
            self.torque_limit = None
        else:
            lim = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n,)).copy()
            if np.any(~(lim > 0)):
                raise GainError(f"torque_limit must be > 0 (inf allowed) [N·m]; got {lim}")
            self.torque_limit = None if np.all(np.isinf(lim)) else lim

        # --- fused forms for the step -------------------------------------------------------------
        # w = [e' (n); z (nc); e (n)], so that x_sigma = w[n:] and every linear signal is one product
        # y = H w with the row blocks: sigma = [I | Cz | Dz] w; the linear feedback
        # K_sigma sigma + K_x x_sigma (+ K_s sigma, the inner zone of (7.22)); and, for "actual"
        # compensation, y_z = [0 | Cz | Dz] w and [Dz | Cz Az | Cz Bz] w (qr' = qd' - y_z,
        # qr'' = qd'' - that).
        nc = comp.nc
        m = 2 * n + nc
        S = np.hstack([np.eye(n), comp.Cz, comp.Dz])
        Kx_w = np.hstack([np.zeros((n, n)), self.K_x])
        self._fuse_ks = isinstance(self.robust, ModifiedBoundaryLayer)
        L = Kx_w.copy()
        if gain_adaptation is None:
            L += self.K_sigma @ S
        if self._fuse_ks:
            L += self.robust.Ks @ S
        blocks = [S, L]
        if compensation == "actual":
            blocks += [
                np.hstack([np.zeros((n, n)), comp.Cz, comp.Dz]),
                np.hstack([comp.Dz, comp.Cz @ comp.Az, comp.Cz @ comp.Bz]),
            ]
        self._H = np.ascontiguousarray(np.vstack(blocks))
        Ad, Bd = comp.discretize(self.control_dt)
        self._ABd = np.ascontiguousarray(np.hstack([Ad, Bd])) if nc else None  # z+ = [Ad | Bd] x_sigma
        self._w = np.zeros(m)
        self._theta_a = np.zeros(self.p + 1)  # [theta_hat; 1] for [Y | f0] @ theta_a
        self._theta_a[-1] = 1.0
        self._fc = self.f_c if (self.f_c is not None and np.any(self.f_c)) else None
        self._dtGamma = self.control_dt * self.Gamma
        # the torque is always checked before any state advances (one dot product): besides unbounded
        # estimates (unprojected parameters, adapted gains), a user's regressor or an overflow can make
        # it non-finite, and a NaN must never reach the plant or the estimates
        self._check_out = True
        self._cache: dict[int, tuple] = {}
        #: memory bound of the desired-trajectory cache [MB]
        self.cache_mb = 64.0
        self._cache_cap: int | None = None
        self._t0: float | None = None
        self._sigma = np.zeros(n)
        self._h_s = 0.0
        self._kern = self._fused = self._fz = None
        self._shape = (n,)
        try:
            self._setup_kernel()
        except Exception as exc:  # a numba/LLVM problem must not take the controller down
            import warnings

            self._kern = self._fused = self._fz = None
            warnings.warn(
                f"{name}: the compiled kernel is not used ({type(exc).__name__}: {exc}); "
                "running the NumPy path",
                RuntimeWarning,
                stacklevel=2,
            )

    # --- optional compiled kernel ------------------------------------------------------------------
    @property
    def uses_kernel(self) -> bool:
        """Whether :meth:`step` runs the compiled numba kernel (:mod:`arc_pin.control._kernels`).

        True when numba is installed (the ``fast`` extra), the environment variable
        ``ARC_PIN_NO_NUMBA`` is unset, empty or ``0`` at construction, and every part of the law
        has a kernel (the robust terms of ``robust.py``; any regressor). Both paths give the same
        torques and estimates to rounding.
        """
        return self._kern is not None

    def _setup_kernel(self) -> None:
        """Build the flat buffers of the compiled kernel and compile (or load) it now, not in ``step``."""
        K = kernels_module()
        if K is None or (self._has_robust and K.robust_kind(self.robust) is None):
            return
        fused = self._fused_regressor(K) if self.compensation == "actual" else None
        ws, ic = K.build(self, fused["kernel"] if fused else None)
        n, nc, p = self.nv, self.compensator.nc, self.p

        def view(slot, size):
            return ws[ic[slot] : ic[slot] + size]

        # the states live in ws: the properties (z, theta_hat, state()) read them there
        view(K.OW, self._w.size)[:] = self._w
        self._w = view(K.OW, 2 * n + nc)
        view(K.OTH, p + 1)[:] = self._theta_a
        self._theta_a = view(K.OTH, p + 1)
        self._ws, self._ic = ws, ic
        self._ws_sigma = view(K.OY, n)
        self._o_hs = int(ic[K.OSC]) + K.S_HS
        self._dqr, self._ddqr = view(K.ODQR, n), view(K.ODDQR, n)
        self._uh, self._wh = view(K.OUH, n), view(K.OWH, n)
        ga = self.gain_adaptation
        if ga is not None:  # the gain law's state now lives in ws (its properties read it there)
            ga._x = view(K.OGX, ga._x.size)
        # compile (or load from numba's cache) with the real types, on copies: no state changes;
        # then call the compiled entry points directly (skips the dispatcher's type resolution)
        nk = fused["kernel"]["nk"] if fused else p
        tr = np.zeros(3 * n + (n * (p + 1) + 1 + p * n if self.compensation == "desired" else 0))
        z = tr[:n].copy()
        if self.compensation == "actual":
            self._k_pro = K.compiled(K.prologue, ws.copy(), z, z, tr)
            if fused:
                self._k_fin = K.compiled(
                    K.finish_fused, ws.copy(), z, np.zeros((n, nk)), np.zeros((n, nk)), np.empty(n)
                )
            else:
                self._k_fin = K.compiled(
                    K.finish_generic, ws.copy(), z, np.zeros(n), np.zeros((n, p)), np.empty(n)
                )
        else:
            self._k_step = K.compiled(K.step, ws.copy(), z, z, tr, np.empty(n))
        if fused:
            import pinocchio as pin

            model, data, m0, d0, zeros = fused["pin"]
            self._fused = (
                ws,
                self._k_pro,
                self._k_fin,
                pin.computeJointTorqueRegressor,
                model,
                data,
                m0,
                d0,
                zeros,
                self._uh,
                self._ddqr,
                self._wh,
            )
        self._kern = K

    def _fused_regressor(self, K) -> dict | None:
        r"""The Pinocchio calls of a :class:`~arc_pin.parameters.ParameterSpace` regressor, for the kernel.

        ``make_controller``'s regressor is ``space.regressor(model, data, ...)``; when the space maps
        θ onto the rigid-body columns of the Slotine–Li regressor (``"links"``: identity;
        ``"payload"``: some columns times P) and its friction/armature parts are fixed, the
        step calls the two Pinocchio regressors of :func:`~arc_pin.dynamics.slotine_li_regressor`
        itself and the kernel forms :math:`Y_{SL}`, :math:`Y` and :math:`f_0` (no Python in
        between). Checked once here against the regressor at a seeded random state.
        """
        import pinocchio as pin

        from arc_pin.dynamics import _gravity_free
        from arc_pin.parameters import ParameterSpace

        reg = self.regressor
        space = getattr(reg, "space", None)
        model = getattr(reg, "model", None)  # make_regressor attaches its space and model
        if not isinstance(space, ParameterSpace) or not isinstance(model, pin.Model):
            return None
        n, p = self.nv, self.p
        if (
            model.nv != n
            or model.nq != n
            or space.nv != n
            or space.p != p
            or space._n_tail
            or not space._need_rb
            or model.njoints - 1 != space.nb
        ):
            return None
        if space._identity:
            mode, rr, P_rr = K.REG_IDENTITY, None, None
        elif space._sel is None and space._n_rr:
            rr = np.arange(10 * space.nb)[space._rr]
            mode, P_rr = K.REG_PRODUCT, space._P_rr
        else:
            return None
        phi0 = space._phi0_rb if np.any(space._phi0_rb != 0.0) else None
        kern = {
            "mode": mode,
            "nk": 10 * space.nb,
            "phi0": phi0,
            "arm": space._arm0,
            "visc": space._visc0,
            "coul": space._coul0,
            "rr": rr,
            "P_rr": P_rr,
        }
        m0 = _gravity_free(model)[0]
        data, d0 = model.createData(), m0.createData()
        zeros = np.zeros(n)
        # the same (f0, Y) as the regressor, at a seeded random state
        rng = np.random.default_rng(12345)
        q = (
            pin.randomConfiguration(model)
            if np.all(np.isfinite(model.upperPositionLimit))
            else rng.uniform(-np.pi, np.pi, n)
        )
        dq, dqr, ddqr = rng.standard_normal((3, n))
        f0_ref, Y_ref = self._call_regressor(q, dq, dqr, ddqr)
        uh = (dq + dqr) * 0.5
        Ya = pin.computeJointTorqueRegressor(model, data, q, uh, ddqr)
        Yb = pin.computeJointTorqueRegressor(m0, d0, q, uh - dqr, zeros)
        if not all(isinstance(a, np.ndarray) and a.dtype == _F64 and a.flags.c_contiguous for a in (Ya, Yb)):
            return None  # the kernel's compiled signature expects this layout
        Ysl = Ya - Yb
        Y = Ysl if mode == K.REG_IDENTITY else Ysl[:, rr] @ P_rr
        f0 = Ysl @ phi0 if phi0 is not None else np.zeros(n)
        for v, a in ((kern["arm"], ddqr), (kern["visc"], dq), (kern["coul"], np.sign(dq))):
            if v is not None:
                f0 = f0 + v * a
        scale = 1.0 + max(float(np.max(np.abs(Y_ref), initial=0.0)), float(np.max(np.abs(f0_ref))))
        if (
            Y_ref.shape != Y.shape
            or np.max(np.abs(Y - Y_ref), initial=0.0) > 1e-10 * scale
            or np.max(np.abs(f0 - f0_ref)) > 1e-10 * scale
        ):
            return None
        return {"kernel": kern, "pin": (model, data, m0, d0, zeros)}

    def _step_kernel(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """:meth:`step` through the compiled kernel (same law; sums accumulated in another order)."""
        kf = (t - self._t0) / self.control_dt  # the grid lookup of _at, inlined
        k = round(kf)
        if abs(kf - k) < 1e-6:
            try:
                tr = self._cache[k][6]
            except KeyError:
                tr = self._at(t)[6]
        else:
            tr = self._eval_traj(t)[6]
        u = np.empty(self.nv)
        ws = self._ws
        if self.compensation == "actual":
            st = self._k_pro(ws, q, dq, tr)
            if not st:
                f0, Y = self._call_regressor(q, dq, self._dqr.copy(), self._ddqr.copy())
                n = self.nv
                if Y.shape != (n, self.p) or f0.shape != (n,):
                    raise ShapeError(
                        f"regressor must return f0 ({n},) and Y ({n}, {self.p}); got {f0.shape}, {Y.shape}"
                    )
                st = self._k_fin(ws, dq, np.ascontiguousarray(f0), np.ascontiguousarray(Y), u)
        else:
            st = self._k_step(ws, q, dq, tr, u)
        if st == 1:
            raise NonFiniteError(f"{self.name}: q and dq must be finite at t={t}; got q={q}, dq={dq}")
        if st:
            self._raise_nonfinite_torque(t)
        return u

    def _vectors(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """q, dq as float64 C-contiguous (n,) arrays; ShapeError otherwise (finiteness: the kernel)."""
        q = np.ascontiguousarray(q, dtype=float)
        dq = np.ascontiguousarray(dq, dtype=float)
        n = self.nv
        if q.shape != (n,) or dq.shape != (n,):
            raise ShapeError(f"q and dq must have shape ({n},); got {q.shape} and {dq.shape}")
        return q, dq

    def _raise_nonfinite_torque(self, t: float):
        raise NonFiniteError(
            f"{self.name}: the control law produced a non-finite torque at t={t} "
            f"(sigma={self._ws_sigma}, theta_hat={self._theta_a[: self.p]}); check "
            f"gains and bounds"
        )

    @property
    def z(self) -> np.ndarray:
        """Compensator state :math:`z` (n_c,) (a copy)."""
        n = self.nv
        return self._w[n : n + self.compensator.nc].copy()

    # --- trajectory and desired regressor ------------------------------------------------------------
    def _eval_traj(self, t: float) -> tuple:
        out = self.trajectory(t)
        try:
            qd, dqd, ddqd = out
        except (TypeError, ValueError):
            raise TrajectoryError(
                f"trajectory({t}) must return (qd, dqd, ddqd); got {type(out).__name__}"
            ) from None
        qd = np.asarray(qd, dtype=float)
        dqd = np.asarray(dqd, dtype=float)
        ddqd = np.asarray(ddqd, dtype=float)
        n = self.nv
        if qd.shape != (n,) or dqd.shape != (n,) or ddqd.shape != (n,):
            raise TrajectoryError(
                f"trajectory({t}) must return three arrays of shape ({n},); got "
                f"{qd.shape}, {dqd.shape}, {ddqd.shape}"
            )
        if not (np.all(np.isfinite(qd)) and np.all(np.isfinite(dqd)) and np.all(np.isfinite(ddqd))):
            raise TrajectoryError(
                f"trajectory({t}) returned non-finite values: qd={qd}, dqd={dqd}, ddqd={ddqd}"
            )
        # one packed array per grid point, tr = [qd, dqd, ddqd (, [Y | f0] (n, p+1), h_theta,
        # dt Gamma Y^T (p, n))], read by the compiled kernel; the NumPy path uses views of it
        p = self.p
        if self.compensation == "desired":
            f0, Y = self._call_regressor(qd, dqd, dqd, ddqd)
            if Y.shape != (n, p) or f0.shape != (n,):
                raise ShapeError(
                    f"regressor must return f0 ({n},) and Y ({n}, {p}); got {f0.shape}, {Y.shape}"
                )
            if not (np.all(np.isfinite(Y)) and np.all(np.isfinite(f0))):
                raise NonFiniteError(f"the regressor returned non-finite values at the desired state t={t}")
            h_th = float(np.linalg.norm(np.abs(Y) @ self.theta_M)) if self._has_robust else 0.0
            o = 3 * n + n * (p + 1)
            tr = np.empty(o + 1 + p * n)
            Yf = tr[3 * n : o].reshape(n, p + 1)
            Yf[:, :p] = Y  # [Y | f0]
            Yf[:, p] = f0
            tr[o] = h_th
            YG = tr[o + 1 :].reshape(p, n)
            np.multiply(self._dtGamma[:, None], Y.T, out=YG)  # dt Gamma Y^T (7.36)
        else:
            tr = np.empty(3 * n)
            Yf = YG = None
            h_th = 0.0
        tr[:n] = qd
        tr[n : 2 * n] = dqd
        tr[2 * n : 3 * n] = ddqd
        return tr[:n], tr[n : 2 * n], tr[2 * n : 3 * n], Yf, h_th, YG, tr

    def _call_regressor(self, q, dq, dqr, ddqr):
        f0, Y = self.regressor(q, dq, dqr, ddqr)
        return np.asarray(f0, dtype=float), np.asarray(Y, dtype=float)

    def _at(self, t: float) -> tuple:
        kf = (t - self._t0) / self.control_dt
        k = int(round(kf))
        if abs(kf - k) < 1e-6:
            try:
                return self._cache[k]
            except KeyError:
                val = self._eval_traj(self._t0 + k * self.control_dt)
                self._store(k, val)
                return val
        return self._eval_traj(t)

    def _store(self, k: int, val: tuple) -> None:
        """Insert grid point ``k``; beyond :attr:`cache_mb` the oldest entries are dropped."""
        cache = self._cache
        if self._cache_cap is None:
            nbytes = val[6].nbytes + 200
            self._cache_cap = max(1000, int(self.cache_mb * 1e6 / nbytes))
        if len(cache) >= self._cache_cap:
            del cache[next(iter(cache))]
        cache[k] = val

    def precompute(self, t_final: float) -> None:
        r"""Fill the cache of the desired trajectory on the control grid up to ``t_final`` [s].

        The cache holds :math:`q_d, \dot q_d, \ddot q_d` (and, for ``"desired"`` compensation,
        :math:`f_0, Y, h_\theta` at the desired trajectory).

        Needs :meth:`reset` first (the grid starts at :math:`t_0`). Without it the same values are
        computed lazily, once per grid point. The cache holds at most :attr:`cache_mb` megabytes
        (64 by default; about 8 kB per point for the Panda's 70 link parameters); beyond that the
        oldest points are dropped, so a long run keeps a sliding window.
        """
        if self._t0 is None:
            raise NotResetError("precompute needs reset(t0, q, dq) first (the grid starts at t0)")
        N = int(math.floor((t_final - self._t0) / self.control_dt + 1e-9))
        for k in range(N + 1):
            if k not in self._cache:
                self._store(k, self._eval_traj(self._t0 + k * self.control_dt))

    # --- public interface -------------------------------------------------------------------------
    def reset(self, t0: float, q, dq) -> None:
        r"""Start at time ``t0`` [s] from the measured state.

        :math:`\hat\theta = \hat\theta(0)`, gains at their initial estimates, :math:`z(0)` from (7.12)
        so that :math:`\sigma(t_0) = 0`.
        """
        q, dq = self._check_state(q, dq)
        if not math.isfinite(t0):
            raise NonFiniteError(f"t0 must be finite; got {t0}")
        if self._t0 is None or float(t0) != self._t0:
            self._cache = {}
        self._t0 = float(t0)
        qd, dqd = self._at(self._t0)[:2]
        e0, de0 = q - qd, dq - dqd
        n, nc = self.nv, self.compensator.nc
        self._w[:] = 0.0
        self._w[n : n + nc] = self.compensator.initial_state(e0, de0)
        self._theta_a[: self.p] = self.theta0
        if self.gain_adaptation is not None:
            self.gain_adaptation.reset()
        self._sigma = np.zeros(n)
        self._h_s = 0.0
        if self._kern is not None:
            self._ws_sigma[:] = 0.0
            self._ws[self._o_hs] = 0.0
            self._sigma = self._ws_sigma
        if self._fused is not None:
            self._fz = self._fused + (
                self._shape,
                self._t0,
                self.control_dt,
                self._cache,
                np.empty,
                _ND,
                _F64,
                _S8,
            )

    def _check_state(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        n = self.nv
        if q.shape != (n,) or dq.shape != (n,):
            raise ShapeError(f"q and dq must have shape ({n},); got {q.shape} and {dq.shape}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            raise NonFiniteError(f"q and dq must be finite; got q={q}, dq={dq}")
        return q, dq

    @property
    def theta_hat(self) -> np.ndarray:
        r"""The estimate used by the law, :math:`\hat\theta_\pi` [units of θ], shape (p,) (a copy)."""
        if self._t0 is None:
            return self.theta0.copy()
        th = self._theta_a[: self.p]
        if self._smooth is not None:
            return self._smooth(th)
        return th.copy()

    @property
    def gain_hat(self) -> dict[str, np.ndarray]:
        r"""Current gain estimates of (7.55)/(7.66).

        ``K_hat`` (diagonal of :math:`\hat K_\sigma`),
        ``gamma5_hat`` and ``fc_hat``; empty without gain adaptation.
        """
        ga = self.gain_adaptation
        if ga is None:
            return {}
        out = {
            "K_hat": ga.K_hat.copy() if ga.T is None else np.diag(ga.K_matrix()).copy(),
            "gamma5_hat": np.array([ga.gamma5_hat]),
        }
        if ga.T is not None:
            out["theta_K"] = ga.K_hat.copy()
        if ga.adapt_fc:
            out["fc_hat"] = ga.fc_hat.copy()
        return out

    def state(self) -> dict[str, np.ndarray]:
        r"""Internal states after the last step: ``z``, ``sigma``, ``h_s`` and the gain estimates."""
        if self._t0 is None:
            return {}
        h_s = self._ws[self._o_hs] if self._kern is not None else self._h_s
        out = {"z": self.z, "sigma": np.array(self._sigma, dtype=float), "h_s": np.array([h_s])}
        out.update(self.gain_hat)
        if self._smooth is not None:
            out["theta_raw"] = self._theta_a[: self.p].copy()
        return out

    def step(self, t: float, q, dq) -> np.ndarray:
        r"""The torque :math:`u(t_k)` [N·m], shape (n,), from the measured :math:`q, \dot q`.

        Then the controller's states (:math:`z`, :math:`\hat\theta`, gains) advance by one control period.

        Raises:
            NotResetError: before :meth:`reset`.
            ShapeError, NonFiniteError: for a q or q̇ of the wrong shape or with NaN/inf.
            TrajectoryError: if the trajectory returns a wrong shape or non-finite values.
        """
        fz = self._fz
        if fz is not None:  # compiled kernel + the Slotine-Li regressor's two Pinocchio calls
            (
                ws,
                pro,
                fin,
                reg,
                model,
                data,
                m0,
                d0,
                zeros,
                uh,
                ddqr,
                wh,
                shp,
                t0,
                dt,
                cache,
                empty,
                nd,
                f64,
                s8,
            ) = fz  # everything as locals (set at reset)
            # float64 C-contiguous (n,) vectors (the compiled signature), else converted and checked
            if (
                type(q) is not nd
                or type(dq) is not nd
                or q.dtype is not f64
                or dq.dtype is not f64
                or q.strides != s8
                or dq.strides != s8
                or q.shape != shp
                or dq.shape != shp
            ):
                q, dq = self._vectors(q, dq)
            kf = (t - t0) / dt  # the grid lookup of _at, inlined
            k = round(kf)
            tr = cache.get(k) if abs(kf - k) < 1e-6 else None
            tr = tr[6] if tr is not None else self._at(t)[6]
            u = empty(shp)
            if pro(ws, q, dq, tr):
                raise NonFiniteError(f"{self.name}: q and dq must be finite at t={t}; got q={q}, dq={dq}")
            if fin(ws, dq, reg(model, data, q, uh, ddqr), reg(m0, d0, q, wh, zeros), u):
                self._raise_nonfinite_torque(t)
            return u
        if self._t0 is None:
            raise NotResetError(f"{self.name}: call reset(t0, q, dq) before step")
        if self._kern is not None:
            # float64 C-contiguous (n,) vectors (the compiled signature), else converted and checked
            shp = self._shape
            if (
                type(q) is not _ND
                or type(dq) is not _ND
                or q.dtype is not _F64
                or dq.dtype is not _F64
                or q.strides != _S8
                or dq.strides != _S8
                or q.shape != shp
                or dq.shape != shp
            ):
                q, dq = self._vectors(q, dq)
            return self._step_kernel(t, q, dq)
        if (
            type(q) is not np.ndarray
            or type(dq) is not np.ndarray
            or q.dtype != np.float64
            or dq.dtype != np.float64
        ):
            q = np.asarray(q, dtype=float)
            dq = np.asarray(dq, dtype=float)
        n = self.nv
        if q.shape != (n,) or dq.shape != (n,):
            raise ShapeError(f"q and dq must have shape ({n},); got {q.shape} and {dq.shape}")
        qd, dqd, ddqd, Yf, h_th, YG, _ = self._at(t)
        w = self._w
        nc = self.compensator.nc
        np.subtract(dq, dqd, out=w[:n])
        np.subtract(q, qd, out=w[n + nc :])
        x = w[n:]  # x_sigma = [z; e]
        xs2 = float(x @ x)
        de = w[:n]
        if not math.isfinite(xs2 + float(de @ de)):  # NaN/inf in q or dq (z is finite)
            raise NonFiniteError(f"{self.name}: q and dq must be finite at t={t}; got q={q}, dq={dq}")
        y = self._H @ w
        sigma = y[:n]

        # model compensation: f0 + Y theta_pi, (7.17) / (7.34)
        comp_mode = self.compensation
        ta = self._theta_a
        Y = None
        if comp_mode == "desired":
            if self._smooth is None:
                u = Yf @ ta
            else:
                u = Yf[:, : self.p] @ self._smooth(ta[: self.p]) + Yf[:, self.p]
            u -= y[n : 2 * n]
        elif comp_mode == "actual":
            f0, Y = self._call_regressor(q, dq, dqd - y[2 * n : 3 * n], ddqd - y[3 * n : 4 * n])
            if Y.shape != (n, self.p) or f0.shape != (n,):
                raise ShapeError(
                    f"regressor must return f0 ({n},) and Y ({n}, {self.p}); got {f0.shape}, {Y.shape}"
                )
            th = ta[: self.p] if self._smooth is None else self._smooth(ta[: self.p])
            u = Y @ th
            u += f0
            u -= y[n : 2 * n]
            if self._has_robust:
                h_th = float(np.linalg.norm(np.abs(Y) @ self.theta_M))
        else:
            u = -y[n : 2 * n]
        # feedback -K_sigma sigma - K_x x_sigma (in y) - gamma5 ||x_sigma||^2 sigma, f_c (7.48)
        ga = self.gain_adaptation
        if ga is not None:
            u -= ga.feedback(sigma)
            g5 = ga.gamma5_hat
            if ga.adapt_fc:
                u += ga.fc_hat
        else:
            g5 = self.gamma5
        if g5:
            u -= (g5 * xs2) * sigma
        if self._fc is not None:
            u += self._fc
        # robust term (7.19)/(7.20)/(7.22) with h_s = h_f + h_theta (7.16)/(7.33)
        h_s = self.h_f + h_th
        if self._has_robust:
            rb = self.robust
            if self._fuse_ks:
                # -K_s sigma is already in y; outside ||sigma|| <= Delta_h use the full (7.22)
                if math.sqrt(float(sigma @ sigma)) > rb.delta / (h_s + rb.eps1):
                    u += rb.Ks @ sigma
                    u += rb(sigma, h_s)
            else:
                u += rb(sigma, h_s)

        if self._check_out and not math.isfinite(float(u @ u)):
            raise NonFiniteError(
                f"{self.name}: the control law produced a non-finite torque at t={t} "
                f"(sigma={sigma}, theta_hat={ta[: self.p]}); check gains and bounds"
            )
        lim = self.torque_limit
        if lim is not None:
            np.minimum(u, lim, out=u)
            np.maximum(u, -lim, out=u)

        # --- advance the states to t + dt ------------------------------------------------------
        if nc:
            w[n : n + nc] = self._ABd @ x  # exact ZOH of (7.5)
        if self.adaptation != "off":
            th = ta[: self.p]
            if YG is None:  # dt Gamma tau, tau = Y^T sigma (7.24)
                th -= self._dtGamma * (Y.T @ sigma)
            else:  # tau = Y^T(qd, ...) sigma (7.36), cached
                th -= YG @ sigma
            if self.adaptation == "projection":  # discrete (7.28): clip onto the closed box
                np.maximum(th, self.lower, out=th)
                np.minimum(th, self.upper, out=th)
        if ga is not None:
            ga.update(sigma, xs2, self.control_dt)
        self._sigma = sigma
        self._h_s = h_s
        return u
