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

from arc_pin._jit import clip, jit
from arc_pin.errors import BoundsError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "smooth_project",
    "box_clip",
    "box_rate",
    "SmoothProjection",
    "BoxProjection",
    "SmoothProjectionCk",
]


# --- the per-step arithmetic (plain array functions; compiled by numba when installed) ----------
@jit
def smooth_project(theta_hat, lower, upper, eps):
    r""":math:`\hat\theta_\pi = \pi(\hat\theta)` of (3.54), componentwise; a new (p,) array.

    ``expm1`` keeps :math:`\pi(x) \le x` just outside a bound (``1 - exp(-u)`` loses the last bits for
    small u); its argument is clipped at 0 so that the branch not taken cannot overflow.
    """
    above = upper - eps * np.expm1(np.minimum(-(theta_hat - upper) / eps, 0.0))
    below = lower + eps * np.expm1(np.minimum((theta_hat - lower) / eps, 0.0))
    return np.where(theta_hat > upper, above, np.where(theta_hat < lower, below, theta_hat))


@jit
def box_clip(theta, lower, upper, out):
    r"""``out`` = the clip of :math:`\theta` onto the closed box :math:`[\theta_{min}, \theta_{max}]`.

    After a forward-Euler step this is the discrete (7.28): a component at its bound with an outward
    rate stays at the bound. ``out`` may be ``theta`` itself; returns ``out``.
    """
    return clip(theta, lower, upper, out)


@jit
def box_rate(theta_hat, raw_rate, lower, upper):
    r""":math:`\mathrm{Proj}(\bullet)` of (4.24)/(7.28): zero the outward components at a bound."""
    out_up = (theta_hat >= upper) & (raw_rate > 0.0)
    out_lo = (theta_hat <= lower) & (raw_rate < 0.0)
    return np.where(out_up | out_lo, 0.0, raw_rate)


def _as_bounds(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    lo = np.atleast_1d(np.asarray(lower, dtype=float))
    up = np.atleast_1d(np.asarray(upper, dtype=float))
    if lo.ndim != 1 or lo.shape != up.shape:
        raise ShapeError(f"bounds must be 1-D of equal length; got lower {lo.shape} and upper {up.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(up))):
        raise NonFiniteError(f"bounds must be finite; got lower={lo}, upper={up}")
    if np.any(lo >= up):
        bad = np.flatnonzero(lo >= up)
        raise BoundsError(
            f"expected theta_min < theta_max componentwise; violated at index {bad.tolist()} "
            f"(lower={lo[bad].tolist()}, upper={up[bad].tolist()})"
        )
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
        th = np.ascontiguousarray(theta_hat, dtype=float)
        if th.shape != self.lower.shape:
            raise ShapeError(f"theta_hat must have shape {self.lower.shape}; got {th.shape}")
        return th

    def __call__(self, theta_hat) -> np.ndarray:
        r""":math:`\hat\theta_\pi = \pi(\hat\theta)` (3.54)."""
        return smooth_project(self._check(theta_hat), self.lower, self.upper, self.eps)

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
        th = np.ascontiguousarray(theta_hat, dtype=float)
        return box_rate(th, np.ascontiguousarray(raw_rate, dtype=float), self.lower, self.upper)

    def step(self, theta_hat: np.ndarray, raw_rate: np.ndarray, dt: float) -> np.ndarray:
        r"""One sampled update, which never leaves :math:`\bar\Omega_\theta`.

        :math:`\hat\theta_{k+1} = \mathrm{clip}(\hat\theta_k + \Delta t\,\mathrm{Proj}(\text{raw\_rate}))`.
        """
        th = np.asarray(theta_hat, dtype=float) + dt * np.asarray(raw_rate, dtype=float)
        return box_clip(th, self.lower, self.upper, th)

    def contains(self, theta_hat, tol: float = 0.0) -> bool:
        """True when ``theta_hat`` lies in the closed box (up to ``tol``)."""
        th = np.asarray(theta_hat, dtype=float)
        return bool(np.all(th >= self.lower - tol) and np.all(th <= self.upper + tol))


def _smoothstep(k: int) -> np.polynomial.Polynomial:
    r"""The smoothstep polynomial :math:`S_k` of degree 2k+1, rising from 0 to 1 on [0, 1].

    :math:`S_k^{(j)}(0) = S_k^{(j)}(1) = 0` for j = 1..k, and
    :math:`S_k(x) = x^{k+1}\sum_{j=0}^{k}\binom{k+j}{j}\binom{2k+1}{k-j}(-x)^j`.
    """
    from math import comb

    coef = np.zeros(2 * k + 2)
    for j in range(k + 1):
        coef[k + 1 + j] = comb(k + j, j) * comb(2 * k + 1, k - j) * (-1) ** j
    return np.polynomial.Polynomial(coef)


class SmoothProjectionCk(SmoothProjection):
    r"""A smooth projection with continuous derivatives up to any order ``k`` (for backstepping, (3.3)).

    (3.3) asks for a :math:`\pi` whose derivatives up to order n-1 exist and are bounded; the map
    (3.54) is only :math:`C^1` (its second derivative jumps at the bounds), so a backstepping ARC of
    relative degree :math:`n \ge 3` needs another map. This one is the identity on
    :math:`[\theta_{min}, \theta_{max}]` and, with
    :math:`u = (\hat\theta_i - \theta_{i,max})/\varepsilon_{\theta i}` above the box (mirrored below it),

    .. math::
        \pi_i = \theta_{i,max} + \varepsilon_{\theta i}\,g(u), \qquad
        g'(u) = 1 - S_k(u/2) \text{ on } [0, 2], \quad g(u) = 1 \text{ for } u \ge 2,

    with :math:`S_k` the smoothstep polynomial of degree 2k+1. So :math:`g(0) = 0`, :math:`g'(0) = 1`,
    every higher derivative of :math:`g` is 0 at both ends up to order k+1, :math:`0 \le g' \le 1`
    (nondecreasing), and :math:`g(2) = 1`: the range is exactly
    :math:`[\theta_{min} - \varepsilon_\theta, \theta_{max} + \varepsilon_\theta]` and :math:`\pi` is
    :math:`C^{k+1}` with bounded derivatives. :meth:`derivative` gives any order.

    Args:
        lower, upper, eps: as :class:`SmoothProjection`.
        k: smoothness order (>= 1); :math:`\pi \in C^{k+1}`.
    """

    def __init__(self, lower, upper, eps, k: int = 2):
        super().__init__(lower, upper, eps)
        if int(k) != k or k < 1:
            raise ParameterError(f"smoothness order k must be an integer >= 1; got {k!r}")
        self.k = int(k)
        self.max_order = self.k + 1
        dg = 1.0 - _smoothstep(self.k)(np.polynomial.Polynomial([0.0, 0.5]))  # g'(u) on [0, 2]
        self._g = [dg.integ()]  # g, g(0) = 0
        self._g.append(dg)
        for _ in range(self.max_order + 1):
            self._g.append(self._g[-1].deriv())

    def _g_of(self, u: np.ndarray, order: int) -> np.ndarray:
        """:math:`g^{(order)}(u)` for u >= 0 (constant 1 / 0 beyond u = 2)."""
        poly = self._g[order] if order < len(self._g) else np.polynomial.Polynomial([0.0])
        out = poly(np.minimum(u, 2.0))
        if order == 0:  # g rises monotonically to exactly 1; the clip removes polynomial rounding above 1
            return np.where(u >= 2.0, 1.0, np.minimum(out, 1.0))
        return np.where(u >= 2.0, 0.0, out)

    def __call__(self, theta_hat) -> np.ndarray:
        r""":math:`\hat\theta_\pi = \pi(\hat\theta)`."""
        th = self._check(theta_hat)
        out = th.copy()
        hi, lo = th > self.upper, th < self.lower
        e = self.eps
        out[hi] = self.upper[hi] + e[hi] * self._g_of((th[hi] - self.upper[hi]) / e[hi], 0)
        out[lo] = self.lower[lo] - e[lo] * self._g_of((self.lower[lo] - th[lo]) / e[lo], 0)
        return out

    def derivative(self, theta_hat, order: int = 1) -> np.ndarray:
        r"""Componentwise :math:`\pi^{(j)}(\hat\theta)` for any order j >= 1 (continuous up to k+1)."""
        th = self._check(theta_hat)
        if int(order) != order or order < 1:
            raise ParameterError(f"order must be an integer >= 1; got {order}")
        d = np.full_like(th, 1.0 if order == 1 else 0.0)
        hi, lo = th > self.upper, th < self.lower
        e = self.eps
        d[hi] = self._g_of((th[hi] - self.upper[hi]) / e[hi], order) / e[hi] ** (order - 1)
        # below the box pi = lower - e g(-(x - lower)/e): the j-th derivative carries (-1)^(j+1)
        d[lo] = (
            (-1.0) ** (order + 1)
            * self._g_of((self.lower[lo] - th[lo]) / e[lo], order)
            / e[lo] ** (order - 1)
        )
        return d

    def lyapunov(self, theta_hat, theta, gamma) -> float:
        r""":math:`V_\theta` of (3.5) for this map, by Gauss–Legendre quadrature of (π(ν+θ) − θ)."""
        th = self._check(theta_hat)
        t = np.asarray(theta, dtype=float)
        g = np.broadcast_to(np.asarray(gamma, dtype=float), th.shape)
        x, w = np.polynomial.legendre.leggauss(32)
        total = 0.0
        for i in range(th.size):
            # integrate piecewise: the integrand is a polynomial on each piece, so the rule is exact
            knots = sorted(
                {
                    t[i],
                    th[i],
                    *(
                        b
                        for b in (
                            self.lower[i],
                            self.upper[i],
                            self.upper[i] + 2 * self.eps[i],
                            self.lower[i] - 2 * self.eps[i],
                        )
                        if min(t[i], th[i]) < b < max(t[i], th[i])
                    ),
                }
            )
            sign = 1.0 if th[i] >= t[i] else -1.0
            for a, b in zip(knots[:-1], knots[1:], strict=False):
                s = 0.5 * (b - a) * x + 0.5 * (a + b)
                vals = np.array([self._component(i, v) for v in s]) - t[i]
                total += sign * 0.5 * (b - a) * float(w @ vals) / g[i]
        return float(total)

    def _component(self, i: int, v: float) -> float:
        lo, up, e = self.lower[i], self.upper[i], self.eps[i]
        if v > up:
            return float(up + e * self._g_of(np.array([(v - up) / e]), 0)[0])
        if v < lo:
            return float(lo - e * self._g_of(np.array([(lo - v) / e]), 0)[0])
        return float(v)
