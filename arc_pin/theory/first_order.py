r"""Chapter 2: DRC, AC and ARC of the first-order uncertain system.

The plant (2.1)-(2.3) with a parameter vector (the chapter writes a scalar :math:`\theta`; the
vector form changes nothing in the proofs):

.. math::
    \dot x = \theta^T\varphi(x, t) + \Delta(x, t) + u, \qquad
    \theta \in \Omega_\theta = \{\theta_{min} < \theta < \theta_{max}\}, \quad
    |\Delta(x, t)| \le \delta(x, t).

Controllers (:class:`FirstOrderController`, ``mode=``):

* ``"DRC"`` — sliding mode control with a dynamic sliding mode (2.4)-(2.8): compensator
  :math:`\dot x_c = A_c x_c + B_c e`, :math:`y_c = C_c x_c`, sliding variable :math:`z = e + y_c =
  x - x_r` with :math:`x_r = x_d - y_c`, and

  .. math::
      u = \dot x_r - \hat\theta^T\varphi - k z - \varphi_h(h\,\mathrm{sgn}\,z),\qquad
      h = \theta_M^T|\varphi| + \delta \ \ (2.10)

  with :math:`\varphi_h` the ideal ``"sgn"`` term (2.8), the continuous modification ``"cm"`` (2.20) or
  the smooth modification ``"sm"`` (2.23). Corollary 1 (2.14): :math:`C_c x_c(0) = -e(0)` gives
  :math:`z(0) = 0` (:func:`corollary1_initial_state`).
* ``"AC"`` — adaptive control (2.24)-(2.25): :math:`u = \dot x_d - \hat\theta^T\varphi - k e`,
  :math:`\dot{\hat\theta} = \Gamma\varphi e` (with a compensator, :math:`e` is replaced by :math:`z`).
* ``"ARC"`` — (2.34)-(2.37): the DRC law with the projected estimate :math:`\hat\theta_\pi =
  \pi(\hat\theta)` (smooth projection (2.30)/(3.54)) and the plain integral law
  :math:`\dot{\hat\theta} = \Gamma\varphi z`; :math:`h = (\theta_{max} - \theta_{min} +
  \varepsilon_\theta)^T|\varphi| + \delta` (2.36). With ``projection="box"`` the discontinuous
  projection (7.28) is used instead (then :math:`\hat\theta_\pi = \hat\theta` and
  :math:`\varepsilon_\theta = 0`).

The accuracy :math:`\varepsilon` may be constant or a function of time (Remark 4, (2.40));
:func:`remark4_epsilon` builds :math:`\varepsilon(t) = \kappa h(x_d(t), t)^2 / (k_a - k)`.

Guarantees checked by the tests: Theorem 2/4 part A,
:math:`V_s(t) \le e^{-2kt}V_s(0) + \int_0^t e^{-2k(t-\nu)}\varepsilon(\nu)\,d\nu` (2.19) with
:math:`V_s = \tfrac12 z^2`; part B (with :math:`\Delta = 0`) :math:`\dot V_t = -kz^2 - z\varphi_h \le 0`
with :math:`V_t = V_s + V_\theta` (2.39).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from arc_pin.control.projection import BoxProjection, SmoothProjection
from arc_pin.control.robust import KAPPA, continuous_modification, smooth_modification
from arc_pin.errors import BoundsError, GainError, NonFiniteError, ShapeError, SystemDefinitionError
from arc_pin.protocols import state_of
from arc_pin.simulation.plants.statespace import StateSpacePlant

MODES = ("ARC", "DRC", "AC")
ROBUST_TERMS = ("sm", "cm", "sgn")


def _as_callable(v, name: str) -> Callable[[float, float], float]:
    if callable(v):
        return v
    c = float(v)
    if not np.isfinite(c) or c < 0:
        raise SystemDefinitionError(f"{name} must be a finite non-negative number or a callable; got {v!r}")
    return lambda x, t: c


@dataclass
class FirstOrderSystem:
    r"""The plant class (2.1)-(2.3): :math:`\dot x = \theta^T\varphi(x,t) + \Delta(x,t) + u`.

    Args:
        phi: regressor :math:`\varphi(x, t)`, a callable returning shape (p,) (a scalar is read as p = 1).
        theta_min: lower bounds :math:`\theta_{min}`, shape (p,).
        theta_max: upper bounds :math:`\theta_{max}`, shape (p,).
        delta: known bound :math:`\delta(x, t) \ge |\Delta(x, t)|`, a callable or a constant (default 0).

    Raises:
        ShapeError: ``phi`` does not return p values, or the bounds differ in length.
        BoundsError: :math:`\theta_{min} \ge \theta_{max}` in some component.
        SystemDefinitionError: ``phi`` is not callable or returns non-finite values at (x, t) = (0, 0).
    """

    phi: Callable
    theta_min: np.ndarray
    theta_max: np.ndarray
    delta: Callable | float = 0.0  # a callable (x, t) -> float after __post_init__

    def __post_init__(self):
        if not callable(self.phi):
            raise SystemDefinitionError(f"phi must be a callable phi(x, t) -> (p,); got {type(self.phi)}")
        lo = np.atleast_1d(np.asarray(self.theta_min, dtype=float))
        up = np.atleast_1d(np.asarray(self.theta_max, dtype=float))
        if lo.ndim != 1 or lo.shape != up.shape:
            raise ShapeError(
                f"theta_min and theta_max must be 1-D of equal length; got {lo.shape} and {up.shape}"
            )
        if np.any(lo >= up):
            raise BoundsError(f"expected theta_min < theta_max componentwise; got {lo} and {up}")
        self.theta_min, self.theta_max = lo, up
        self.delta = _as_callable(self.delta, "delta")
        f0 = np.atleast_1d(np.asarray(self.phi(0.0, 0.0), dtype=float))
        if f0.shape != lo.shape:
            raise ShapeError(
                f"phi(x, t) must return shape {lo.shape} (one entry per parameter); got {f0.shape}"
            )
        if not np.all(np.isfinite(f0)):
            raise SystemDefinitionError(f"phi(0, 0) is not finite: {f0}")

    @property
    def p(self) -> int:
        """Number of unknown parameters."""
        return self.theta_min.size

    def regressor(self, x: float, t: float) -> np.ndarray:
        r""":math:`\varphi(x, t)` as a float array of shape (p,)."""
        return np.atleast_1d(np.asarray(self.phi(x, t), dtype=float))

    def plant(self, theta, disturbance: Callable | None = None) -> Callable:
        r"""The true plant :math:`f(t, x, u)` (the right-hand side of a state-space plant; :meth:`as_plant`).

        Args:
            theta: true parameters, shape (p,).
            disturbance: :math:`\Delta(x, t)` or ``None`` (zero).
        """
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        if th.shape != self.theta_min.shape:
            raise ShapeError(f"theta must have shape {self.theta_min.shape}; got {th.shape}")

        def f(t, x, u):
            d = 0.0 if disturbance is None else float(disturbance(float(x[0]), t))
            return np.array([th @ self.regressor(float(x[0]), t) + d + float(u[0])])

        return f

    def as_plant(self, theta, disturbance: Callable | None = None) -> StateSpacePlant:
        r"""The true plant :meth:`plant` as a :class:`~arc_pin.simulation.plants.statespace.StateSpacePlant`.

        What :func:`arc_pin.simulate` runs: ``simulate(system.as_plant(theta), controller, t_final,
        x0=x0)``. Arguments as for :meth:`plant`.
        """
        return StateSpacePlant(self.plant(theta, disturbance), 1, nu=1)


def corollary1_initial_state(Cc, e0: float) -> np.ndarray:
    r"""Compensator initial state with :math:`C_c x_c(0) = -e(0)` (Corollary 1, (2.14)), least norm."""
    C = np.atleast_2d(np.asarray(Cc, dtype=float))
    return -np.linalg.pinv(C).reshape(-1) * float(e0)


def remark4_epsilon(
    h_of_desired: Callable[[float], float], k: float, k_a: float, eps_min: float = 1e-6
) -> Callable[[float], float]:
    r"""Time-varying accuracy of Remark 4 (2.40): :math:`\varepsilon(t) = \kappa h(x_d(t),t)^2/(k_a - k)`.

    Linearized about :math:`z = 0`, :math:`x \approx x_d`, the smooth modification (2.23) has the
    gain :math:`k + \kappa h^2/\varepsilon`; this choice keeps it at the allowed limit :math:`k_a`.

    Args:
        h_of_desired: :math:`t \mapsto h(x_d(t), t)`.
        k: the linear gain :math:`k`.
        k_a: the admissible gain :math:`k_a > k`.
        eps_min: floor that keeps :math:`\varepsilon > 0` where :math:`h(x_d) = 0`.
    """
    if not k_a > k:
        raise GainError(f"Remark 4 needs the admissible gain k_a > k; got k_a={k_a}, k={k}")
    return lambda t: max(KAPPA * float(h_of_desired(t)) ** 2 / (k_a - k), eps_min)


class FirstOrderController:
    r"""DRC / AC / ARC of chapter 2 for a :class:`FirstOrderSystem`, as a sampled-data controller.

    Args:
        system: the plant class.
        desired: :math:`t \mapsto (x_d(t), \dot x_d(t))`.
        mode: ``"ARC"``, ``"DRC"`` or ``"AC"``.
        k: linear gain :math:`k > 0` [1/s].
        eps: accuracy :math:`\varepsilon > 0` of the robust term, constant or callable of t (2.40).
        gamma: adaptation rates :math:`\Gamma = \mathrm{diag}(\gamma)`, shape (p,) or scalar.
        theta_hat0: initial estimate, shape (p,) (default: middle of the bounds).
        robust: ``"sm"`` (2.23), ``"cm"`` (2.20) or ``"sgn"`` (ideal SMC (2.8)).
        projection: ``"smooth"`` ((3.54), margin ``eps_theta``) or ``"box"`` ((7.28)).
        eps_theta: smooth-projection margin :math:`\varepsilon_\theta > 0`.
        compensator: ``(Ac, Bc, Cc)`` of the dynamic sliding mode (2.4) or ``None`` (:math:`z = e`).
        initialize_compensator: use Corollary 1 so that :math:`z(0) = 0`.
        dt: sampling period [s].

    Raises:
        BoundsError: ``theta_hat0`` outside :math:`\bar\Omega_\theta` with ``projection="box"``.
        GainError: non-positive ``k``, ``gamma`` or ``eps``; wrong compensator shapes.
        ShapeError: ``theta_hat0`` or ``gamma`` of the wrong shape.
    """

    def __init__(
        self,
        system: FirstOrderSystem,
        desired: Callable,
        *,
        mode: str = "ARC",
        k: float = 5.0,
        eps: float | Callable = 0.1,
        gamma=10.0,
        theta_hat0=None,
        robust: str = "sm",
        projection: str = "smooth",
        eps_theta=0.1,
        compensator=None,
        initialize_compensator: bool = True,
        dt: float = 1e-3,
    ):
        if mode not in MODES:
            raise SystemDefinitionError(f"mode must be one of {MODES}; got {mode!r}")
        if robust not in ROBUST_TERMS:
            raise SystemDefinitionError(f"robust must be one of {ROBUST_TERMS}; got {robust!r}")
        if projection not in ("smooth", "box"):
            raise SystemDefinitionError(f"projection must be 'smooth' or 'box'; got {projection!r}")
        if not (k > 0):
            raise GainError(f"k must be > 0; got {k}")
        self.system, self.desired, self.mode, self.k, self.robust = system, desired, mode, float(k), robust
        p = system.p
        g = np.broadcast_to(np.asarray(gamma, dtype=float), (p,)).copy() if np.ndim(gamma) <= 1 else None
        if g is None or g.shape != (p,):
            raise ShapeError(f"gamma must be a scalar or shape ({p},); got {np.shape(gamma)}")
        if np.any(g <= 0):
            raise GainError(f"adaptation rates must be > 0; got {g}")
        self.gamma = g
        if callable(eps):
            self._eps = eps
        else:
            if not (float(eps) > 0):
                raise GainError(f"eps must be > 0; got {eps}")
            e = float(eps)
            self._eps = lambda t: e
        th0 = (
            0.5 * (system.theta_min + system.theta_max)
            if theta_hat0 is None
            else np.atleast_1d(np.asarray(theta_hat0, dtype=float))
        )
        if th0.shape != (p,):
            raise ShapeError(f"theta_hat0 must have shape ({p},); got {th0.shape}")
        self.projection_kind = projection
        inside = bool(np.all(th0 >= system.theta_min) and np.all(th0 <= system.theta_max))
        if mode == "DRC" and not inside:
            raise BoundsError(
                f"DRC needs a fixed estimate in [{system.theta_min}, {system.theta_max}] for "
                f"its bound (2.9); got theta_hat0 = {th0}"
            )
        self._projection(projection, th0, eps_theta)
        self.theta_hat0 = th0
        self.dt = float(dt)
        self.Ac, self.Bc, self.Cc = self._compensator(compensator)
        self.initialize_compensator = initialize_compensator
        self._reset_done = False

    def _projection(self, projection: str, th0: np.ndarray, eps_theta) -> None:
        r"""The parameter projection and :math:`\theta_M` of the bound: (3.54) smooth or (7.28) box.

        Raises:
            BoundsError: ``theta_hat0`` outside :math:`\bar\Omega_\theta` with the box projection.
        """
        system = self.system
        if projection == "box":
            self.box: BoxProjection | None = BoxProjection(system.theta_min, system.theta_max)
            if not self.box.contains(th0):
                raise BoundsError(
                    f"with the discontinuous projection (7.28) theta_hat0 must lie in "
                    f"[{system.theta_min}, {system.theta_max}]; got {th0}"
                )
            self.pi: SmoothProjection | None = None
            self.theta_M = system.theta_max - system.theta_min
        else:
            self.box = None
            self.pi = SmoothProjection(system.theta_min, system.theta_max, eps_theta)
            self.theta_M = system.theta_max - system.theta_min + self.pi.eps

    @staticmethod
    def _compensator(compensator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Ac, Bc, Cc)`` of the dynamic sliding mode (2.4), empty for ``None`` (:math:`z = e`)."""
        if compensator is None:
            return np.zeros((0, 0)), np.zeros(0), np.zeros(0)
        Ac, Bc, Cc = (np.atleast_2d(np.asarray(m, dtype=float)) for m in compensator)
        nc = Ac.shape[0]
        if Ac.shape != (nc, nc) or Bc.size != nc or Cc.size != nc:
            raise GainError(
                f"compensator (Ac, Bc, Cc) must be ({nc},{nc}), ({nc},), ({nc},); got "
                f"{Ac.shape}, {Bc.shape}, {Cc.shape}"
            )
        return Ac, Bc.reshape(-1), Cc.reshape(-1)

    # -- helpers --------------------------------------------------------------------------------
    @property
    def theta_hat_pi(self) -> np.ndarray:
        r""":math:`\hat\theta_\pi = \pi(\hat\theta)` (ARC with smooth projection) else :math:`\hat\theta`."""
        if self.mode == "ARC" and self.pi is not None:
            return self.pi(self.theta_hat)
        return self.theta_hat.copy()

    def bound(self, x: float, t: float) -> float:
        r"""The bounding function :math:`h(x,t)`.

        (2.10) :math:`(\theta_{max}-\theta_{min})^T|\varphi| + \delta` for DRC, (2.36)
        :math:`\theta_M^T|\varphi| + \delta` for ARC, 0 for AC.
        """
        if self.mode == "AC":
            return 0.0
        thM = self.theta_M if self.mode == "ARC" else self.system.theta_max - self.system.theta_min
        delta = self.system.delta
        assert callable(delta)
        return float(thM @ np.abs(self.system.regressor(x, t)) + delta(x, t))

    def epsilon(self, t: float) -> float:
        r"""The accuracy :math:`\varepsilon(t)` of the robust term."""
        return float(self._eps(t))

    def _phi_h(self, z: float, h: float, t: float) -> float:
        if h == 0.0:
            return 0.0
        if self.robust == "sm":
            return float(smooth_modification(z, h, self.epsilon(t)))
        if self.robust == "cm":
            return float(continuous_modification(z, h, self.epsilon(t)))
        return float(h * np.sign(z))

    # -- controller protocol ----------------------------------------------------------------------
    @property
    def control_dt(self) -> float:
        """The sampling period [s] (``dt``; :class:`~arc_pin.protocols.Controller`)."""
        return self.dt

    def reset(self, t0: float, y) -> None:
        r"""Set :math:`\hat\theta(0)` and the compensator state (Corollary 1 if requested)."""
        x = float(state_of(y)[0])
        self.theta_hat = self.theta_hat0.copy()
        xd, _ = self.desired(t0)
        nc = self.Ac.shape[0]
        if nc and self.initialize_compensator:
            self.xc = corollary1_initial_state(self.Cc, x - xd)
        else:
            self.xc = np.zeros(nc)
        self._sig: dict[str, np.ndarray] = {}
        self._reset_done = True

    def control(self, t: float, x: float) -> tuple[float, dict]:
        """The input and the signals at (t, x) without advancing the states."""
        xd, dxd = self.desired(t)
        e = x - xd
        yc = float(self.Cc @ self.xc) if self.xc.size else 0.0
        dxc = self.Ac @ self.xc + self.Bc * e if self.xc.size else self.xc
        z = e + yc
        dxr = dxd - (float(self.Cc @ dxc) if self.xc.size else 0.0)
        phi = self.system.regressor(x, t)
        thp = self.theta_hat_pi
        h = self.bound(x, t)
        u = dxr - float(thp @ phi) - self.k * z - self._phi_h(z, h, t)
        if not np.isfinite(u):
            raise NonFiniteError(
                f"the control is not finite at t = {t} (x = {x}, theta_hat = {self.theta_hat.tolist()})"
            )
        rate = self.gamma * phi * z if self.mode in ("ARC", "AC") else np.zeros_like(phi)
        return u, {
            "z": np.array([z]),
            "e": np.array([e]),
            "h": np.array([h]),
            "theta_hat": self.theta_hat.copy(),
            "theta_hat_pi": thp,
            "eps": np.array([self.epsilon(t)]),
            "_rate": rate,
            "_dxc": dxc,
        }

    def step(self, t: float, y) -> np.ndarray:
        r"""Input held on one period.

        Advances :math:`\hat\theta` (forward Euler, or clipped Euler for the box (7.28)) and the
        compensator (forward Euler).
        """
        if not self._reset_done:
            self.reset(t, y)
        xv = state_of(y)
        if xv.shape != (1,):
            raise ShapeError(f"first-order state must have shape (1,); got {xv.shape}")
        if not np.all(np.isfinite(xv)):
            raise NonFiniteError(f"state is not finite at t = {t}: {xv}")
        u, s = self.control(t, float(xv[0]))
        rate, dxc = s.pop("_rate"), s.pop("_dxc")
        self._sig = s
        if self.box is not None:
            self.theta_hat = self.box.step(self.theta_hat, rate, self.dt)
        else:
            self.theta_hat = self.theta_hat + self.dt * rate
        if self.xc.size:
            self.xc = self.xc + self.dt * dxc
        return np.array([u])

    def signals(self) -> dict[str, np.ndarray]:
        """``z``, ``e``, ``h``, ``theta_hat``, ``theta_hat_pi``, ``eps`` at the last step."""
        return self._sig

    def lyapunov_parameter_term(self, theta_hat, theta) -> float:
        r"""The parameter part of the Lyapunov function.

        :math:`V_\theta` (2.32) for the smooth projection (ARC),
        :math:`\tilde\theta^T\Gamma^{-1}\tilde\theta/2` otherwise.
        """
        if self.mode == "ARC" and self.pi is not None:
            return self.pi.lyapunov(theta_hat, theta, self.gamma)
        d = np.asarray(theta_hat, dtype=float) - np.asarray(theta, dtype=float)
        return float(0.5 * np.sum(d * d / self.gamma))


def theorem2_bound(t: np.ndarray, Vs0: float, k: float, eps: np.ndarray) -> np.ndarray:
    r"""Right-hand side of (2.19): :math:`e^{-2kt}V_s(0) + \int_0^t e^{-2k(t-\nu)}\varepsilon(\nu)\,d\nu`.

    The integral is evaluated exactly for :math:`\varepsilon` piecewise constant on the samples
    (zero-order hold), i.e. the recursion :math:`I_{k+1} = e^{-2kT}I_k + \varepsilon_k (1 - e^{-2kT})/(2k)`.
    """
    t = np.asarray(t, dtype=float)
    eps = np.broadcast_to(np.asarray(eps, dtype=float), t.shape)
    out = np.empty_like(t)
    integral = 0.0
    out[0] = Vs0
    for i in range(1, t.size):
        h = t[i] - t[i - 1]
        a = np.exp(-2 * k * h)
        integral = a * integral + max(eps[i - 1], eps[i]) * (1 - a) / (2 * k)
        out[i] = np.exp(-2 * k * (t[i] - t[0])) * Vs0 + integral
    return out
