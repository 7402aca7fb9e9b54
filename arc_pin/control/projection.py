r"""Parameter projections: the smooth map :math:`\pi` (2.30)/(3.54) and the box Proj (4.24)/(7.28).

ARC keeps the parameter estimates inside the known set
:math:`\Omega_\theta = \{\theta: \theta_{min} \le \theta \le \theta_{max}\}` so that the robust
baseline's bounds stay valid whatever the adaptation does. The dissertation uses two devices:

* the **smooth projection** (chapters 2, 3, 6, 8.1): the controller uses
  :math:`\hat\theta_\pi = \pi(\hat\theta)` instead of :math:`\hat\theta`, with :math:`\pi` the
  identity on :math:`\Omega_\theta` and saturating smoothly into
  :math:`[\theta_{min} - \varepsilon_\theta, \theta_{max} + \varepsilon_\theta]` (3.54):

  .. math::
      \pi_i(\hat\theta_i) = \begin{cases}
      \theta_{i,max} + \varepsilon_{\theta i}[1 - e^{-(\hat\theta_i - \theta_{i,max})/\varepsilon_{\theta i}}]
            & \hat\theta_i > \theta_{i,max} \\
        \hat\theta_i & \hat\theta_i \in [\theta_{i,min}, \theta_{i,max}] \\
      \theta_{i,min} - \varepsilon_{\theta i}[1 - e^{(\hat\theta_i - \theta_{i,min})/\varepsilon_{\theta i}}]
            & \hat\theta_i < \theta_{i,min}
      \end{cases}

* the **discontinuous projection** (chapter 4 Remark 12, (4.24); chapter 7 (7.28)): the update
  :math:`\dot{\hat\theta} = \mathrm{Proj}(-\Gamma\tau)` zeroes each component of the rate that would
  push an estimate sitting on its bound out of the box, so :math:`\hat\theta \in \bar\Omega_\theta`
  always and :math:`\hat\theta_\pi = \hat\theta`. For a box with diagonal :math:`\Gamma` the
  general law (4.19) reduces to that componentwise rule; non-diagonal :math:`\Gamma` is refused
  here because the componentwise rule is then not (4.19).

In sampled data the estimate is integrated with a forward-Euler step and then clipped to the box
(:meth:`BoxProjection.step`): the clip is the exact discrete counterpart of (7.28) (a component at
its bound with an outward rate stays at the bound) and it guarantees the invariant
:math:`\theta_{min} \le \hat\theta \le \theta_{max}` at every sample, which the continuous rule only
guarantees in the limit of a vanishing step.
"""

from __future__ import annotations

import numpy as np

from arc_pin.errors import BoundsError, NonFiniteError, ParameterError, ShapeError


def _as_bounds(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    lo = np.atleast_1d(np.asarray(lower, dtype=float))
    up = np.atleast_1d(np.asarray(upper, dtype=float))
    if lo.ndim != 1 or lo.shape != up.shape:
        raise ShapeError(f"bounds must be 1-D of equal length; got lower {lo.shape} and upper {up.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(up))):
        raise NonFiniteError(f"bounds must be finite; got lower={lo}, upper={up}")
    if np.any(lo >= up):
        bad = np.flatnonzero(lo >= up)
        raise BoundsError(f"expected theta_min < theta_max componentwise; violated at index {bad.tolist()} "
                          f"(lower={lo[bad].tolist()}, upper={up[bad].tolist()})")
    return lo, up


class SmoothProjection:
    r"""The smooth projection :math:`\pi` of (3.54), componentwise, with margin :math:`\varepsilon_\theta`.

    Args:
        lower: :math:`\theta_{min}`, shape (p,).
        upper: :math:`\theta_{max}`, shape (p,).
        eps: margin :math:`\varepsilon_\theta > 0`, scalar or shape (p,).

    The map is nondecreasing, :math:`C^1`, the identity on :math:`[\theta_{min},\theta_{max}]`
    and its range is inside :math:`(\theta_{min}-\varepsilon_\theta, \theta_{max}+\varepsilon_\theta)`.
    """

    def __init__(self, lower, upper, eps):
        self.lower, self.upper = _as_bounds(lower, upper)
        e = np.broadcast_to(np.asarray(eps, dtype=float), self.lower.shape).copy()
        if np.any(~np.isfinite(e)) or np.any(e <= 0):
            raise BoundsError(f"projection margin eps_theta must be finite and > 0; got {e}")
        self.eps = e
        for a in (self.lower, self.upper, self.eps):
            a.setflags(write=False)

    def _check(self, theta_hat) -> np.ndarray:
        th = np.asarray(theta_hat, dtype=float)
        if th.shape != self.lower.shape:
            raise ShapeError(f"theta_hat must have shape {self.lower.shape}; got {th.shape}")
        return th

    def __call__(self, theta_hat) -> np.ndarray:
        r""":math:`\hat\theta_\pi = \pi(\hat\theta)` (3.54)."""
        th = self._check(theta_hat)
        out = th.copy()
        hi = th > self.upper
        lo = th < self.lower
        e = self.eps
        # expm1 keeps pi(x) <= x just outside a bound (1 - exp(-u) loses the last bits for small u)
        out[hi] = self.upper[hi] - e[hi] * np.expm1(-(th[hi] - self.upper[hi]) / e[hi])
        out[lo] = self.lower[lo] + e[lo] * np.expm1((th[lo] - self.lower[lo]) / e[lo])
        return out

    def derivative(self, theta_hat, order: int = 1) -> np.ndarray:
        r"""Componentwise derivative :math:`\pi^{(j)}(\hat\theta)` of order ``order`` (1 or 2) (3.4).

        :math:`\pi` is :math:`C^1`; its second derivative jumps at the corners (0 inside, :math:`\mp
        1/\varepsilon_\theta` just outside), as (3.54) is only claimed to have a continuous first
        derivative.
        """
        th = self._check(theta_hat)
        e = self.eps
        if order == 1:
            d = np.ones_like(th)
            hi = th > self.upper
            lo = th < self.lower
            d[hi] = np.exp(-(th[hi] - self.upper[hi]) / e[hi])
            d[lo] = np.exp((th[lo] - self.lower[lo]) / e[lo])
            return d
        if order == 2:
            d = np.zeros_like(th)
            hi = th > self.upper
            lo = th < self.lower
            d[hi] = -np.exp(-(th[hi] - self.upper[hi]) / e[hi]) / e[hi]
            d[lo] = np.exp((th[lo] - self.lower[lo]) / e[lo]) / e[lo]
            return d
        raise ParameterError(f"order must be 1 or 2; got {order}")

    def lyapunov(self, theta_hat, theta, gamma) -> float:
        r"""The positive definite function :math:`V_\theta` of (2.32)/(3.5), in closed form.

        .. math::
            V_\theta(\tilde\theta,\theta)=\sum_i \frac{1}{\gamma_i}\int_0^{\tilde\theta_i}
            (\pi_i(\nu+\theta_i)-\theta_i)\,d\nu

        Args:
            theta_hat: estimate :math:`\hat\theta`, shape (p,).
            theta: true parameter, inside :math:`\Omega_\theta`, shape (p,).
            gamma: diagonal adaptation rates :math:`\gamma_i > 0`, shape (p,) or scalar.
        """
        th = self._check(theta_hat)
        t = np.asarray(theta, dtype=float)
        g = np.broadcast_to(np.asarray(gamma, dtype=float), th.shape)
        # F(x) = \int_theta^x (pi(s) - theta) ds, piecewise in closed form.
        total = 0.0
        for i in range(th.size):
            total += self._int_pi(th[i], t[i], i) / g[i]
        return float(total)

    def _int_pi(self, x: float, t: float, i: int) -> float:
        lo, up, e = self.lower[i], self.upper[i], self.eps[i]

        def prim(s):  # antiderivative of pi(s) - t
            if s > up:
                u = s - up
                return 0.5 * (up - t) ** 2 + (up - t) * u + e * u + e * e * np.expm1(-u / e)
            if s < lo:
                u = lo - s  # > 0
                return 0.5 * (lo - t) ** 2 - (lo - t) * u + e * u + e * e * np.expm1(-u / e)
            return 0.5 * (s - t) ** 2

        return float(prim(x) - prim(t))


class BoxProjection:
    r"""Discontinuous projection (4.24)/(7.28) onto a box, for a diagonal adaptation rate.

    .. math::
        \mathrm{Proj}(\bullet)_i = \begin{cases}
          0 & \hat\theta_i \ge \theta_{i,max} \text{ and } \bullet_i > 0 \\
          0 & \hat\theta_i \le \theta_{i,min} \text{ and } \bullet_i < 0 \\
          \bullet_i & \text{otherwise}
        \end{cases}

    applied to the unprojected rate :math:`\bullet = -\Gamma\tau`.
    """

    def __init__(self, lower, upper):
        self.lower, self.upper = _as_bounds(lower, upper)
        self.lower.setflags(write=False)
        self.upper.setflags(write=False)

    def rate(self, theta_hat: np.ndarray, raw_rate: np.ndarray) -> np.ndarray:
        r"""The projected rate :math:`\mathrm{Proj}(\text{raw\_rate})` at :math:`\hat\theta` (7.28)."""
        out = np.array(raw_rate, dtype=float, copy=True)
        out[(theta_hat >= self.upper) & (out > 0)] = 0.0
        out[(theta_hat <= self.lower) & (out < 0)] = 0.0
        return out

    def step(self, theta_hat: np.ndarray, raw_rate: np.ndarray, dt: float) -> np.ndarray:
        r"""One sampled update, which never leaves :math:`\bar\Omega_\theta`.

        :math:`\hat\theta_{k+1} = \mathrm{clip}(\hat\theta_k + \Delta t\,\mathrm{Proj}(\text{raw\_rate}))`.
        """
        return np.minimum(np.maximum(theta_hat + dt * raw_rate, self.lower), self.upper)

    def contains(self, theta_hat, tol: float = 0.0) -> bool:
        """True when ``theta_hat`` lies in the closed box (up to ``tol``)."""
        th = np.asarray(theta_hat, dtype=float)
        return bool(np.all(th >= self.lower - tol) and np.all(th <= self.upper + tol))
