r"""Robust terms: continuous replacements of the discontinuous sliding-mode term.

A robust term :math:`\bar h` replaces :math:`-h\,\sigma/\lVert\sigma\rVert` (or :math:`-h\,\mathrm{sgn}
(z)` in the scalar case) and must satisfy, for a prescribed accuracy :math:`\varepsilon(t) > 0`
(scalar form (2.15), vector form Definition 2, (7.18)):

.. math::
    \text{(i)}\ \sigma^T \bar h \le 0, \qquad
    \text{(ii)}\ h\lVert\sigma\rVert + \sigma^T \bar h \le \varepsilon .

(i) says the term only dissipates, (ii) that it dominates any uncertainty bounded by :math:`h` up
to :math:`\varepsilon`. Each class below returns :math:`\bar h` (the value *added* to the control)
and reports its :math:`\varepsilon` in :meth:`epsilon`; ``tests/control/test_robust.py`` checks
(i) and (ii) on sampled inputs.

Scalar forms used by the first-order and backstepping designs (chapters 2, 3, 6) return
:math:`\varphi_h(h\,\mathrm{sgn}\,z)` so that :math:`u_s = -kz - \varphi_h`.
"""

from __future__ import annotations

import math

import numpy as np

from arc_pin._jit import dot, jit, matvec
from arc_pin.errors import GainError

#: The constant of :math:`0 \le |u| - u\tanh(u/\varepsilon) \le \kappa\varepsilon` (2.22).
KAPPA = 0.2785


# --- scalar forms (chapter 2) -------------------------------------------------------------------
def sat(v):
    """Unit saturation, ``sat(v) = v`` for ``|v| <= 1`` else ``sign(v)``."""
    return np.minimum(np.maximum(v, -1.0), 1.0)


def continuous_modification(z, h, eps, eps_h: float = 1e-9):
    r"""Boundary-layer (CM) term (2.20).

    :math:`\varphi_h = h\,\mathrm{sat}((h+\varepsilon_h) z/(4\varepsilon))`.

    Satisfies (2.15) with accuracy ``eps``; ``eps_h > 0`` avoids a zero-width layer when ``h = 0``.
    """
    return h * sat((h + eps_h) * z / (4.0 * eps))


def smooth_modification(z, h, eps):
    r"""Smooth (SM) term (2.23): :math:`\varphi_h = h\tanh(\kappa h z/\varepsilon)`, accuracy ``eps``."""
    return h * np.tanh(KAPPA * h * z / eps)


# --- vector forms (chapter 7): the per-step arithmetic, once --------------------------------------
@jit
def boundary_layer(sigma, h_s, delta, beta1):
    r""":math:`\bar h = -(1+\beta_1 h_s)\,h_s\,\sigma/(\lVert\sigma\rVert + \Delta)` (7.19) (a new array)."""
    ns = math.sqrt(dot(sigma, sigma))
    return -(1.0 + beta1 * h_s) * h_s / (ns + delta) * sigma


@jit
def tanh_robust(sigma, h_s, eps):
    r""":math:`\bar h_i = -h_s\tanh(h_s\sigma_i/\varepsilon_i)` (7.20); ``eps`` (n,) or (1,)."""
    return -h_s * np.tanh(h_s * sigma / eps)


@jit
def modified_boundary_layer(sigma, h_s, Ks, delta, eps1, eps2):
    r""":math:`\bar h` of (7.22) with :math:`\Delta_h = \Delta/(h_s + \varepsilon_1)` (a new array)."""
    ns = math.sqrt(dot(sigma, sigma))
    dh = delta / (h_s + eps1)
    if ns <= dh:  # -K_s sigma, one array
        out = matvec(Ks, sigma, np.empty(sigma.shape[0]))
        out *= -1.0
        return out
    if ns <= (1.0 + eps2) * dh:
        c1 = (ns - dh) / (eps2 * dh)
        return -(1.0 - c1) * matvec(Ks, sigma, np.empty(sigma.shape[0])) - (c1 * h_s / ns) * sigma
    return -(h_s / ns) * sigma


def _vec(sigma) -> np.ndarray:
    return np.ascontiguousarray(sigma, dtype=float)


class NoRobust:
    r"""No robust term (:math:`\bar h = 0`): SLAC, DCAL, NPID, PIDAC."""

    name = "none"

    def __call__(self, sigma: np.ndarray, h_s: float) -> np.ndarray:
        """The zero vector of the shape of ``sigma``."""
        return np.zeros_like(sigma)

    def epsilon(self, h_s: float = 0.0) -> float:
        """No guarantee: (ii) holds only for h = 0, so the accuracy is infinite."""
        return math.inf


class BoundaryLayer:
    r"""Vector boundary layer (7.19).

    :math:`\bar h = -(1+\beta_1 h)\,h\,\sigma/(\lVert\sigma\rVert + \Delta)`.

    Satisfies (7.18) with :math:`\varepsilon = \Delta/(4\beta_1)`.

    Args:
        delta: boundary-layer thickness :math:`\Delta > 0`, in the units of :math:`\sigma` [rad/s].
        beta1: :math:`\beta_1 > 0` [1/(N·m)].
    """

    name = "boundary_layer"

    def __init__(self, delta: float, beta1: float = 1.0):
        if not (delta > 0 and beta1 > 0):
            raise GainError(f"BoundaryLayer needs delta > 0 and beta1 > 0; got {delta}, {beta1}")
        self.delta, self.beta1 = float(delta), float(beta1)

    def __call__(self, sigma: np.ndarray, h_s: float) -> np.ndarray:
        r""":math:`\bar h` of (7.19) for the bound ``h_s`` [N·m]."""
        return boundary_layer(_vec(sigma), float(h_s), self.delta, self.beta1)

    def epsilon(self, h_s: float = 0.0) -> float:
        r""":math:`\varepsilon = \Delta/(4\beta_1)`."""
        return self.delta / (4.0 * self.beta1)


class TanhRobust:
    r"""Smooth vector term (7.20).

    :math:`\bar h_i = -h\tanh(h\sigma_i/\varepsilon_i)`, :math:`\varepsilon = \kappa\sum\varepsilon_i`.

    Args:
        eps: :math:`\varepsilon_i > 0`, scalar or one per joint [N·m·rad/s].
    """

    name = "tanh"

    def __init__(self, eps):
        e = np.ascontiguousarray(np.atleast_1d(np.asarray(eps, dtype=float)))
        if np.any(e <= 0) or not np.all(np.isfinite(e)):
            raise GainError(f"TanhRobust needs eps_i > 0; got {e}")
        self.eps = e

    def __call__(self, sigma: np.ndarray, h_s: float) -> np.ndarray:
        r""":math:`\bar h_i = -h_s\tanh(h_s\sigma_i/\varepsilon_i)` (7.20)."""
        return tanh_robust(_vec(sigma), float(h_s), self.eps)

    def epsilon(self, h_s: float = 0.0, n: int | None = None) -> float:
        r""":math:`\varepsilon = \kappa\sum_i\varepsilon_i` (7.21); ``n`` joints when one scalar is shared."""
        k = self.eps.size if self.eps.size > 1 else (n or 1)
        return KAPPA * float(np.sum(np.broadcast_to(self.eps, (k,))))


class ModifiedBoundaryLayer:
    r"""Boundary layer with a fixed linear gain near :math:`\sigma = 0` (7.22).

    With :math:`\Delta_h = \Delta/(h_s + \varepsilon_1)` and :math:`c_1 = (\lVert\sigma\rVert -
    \Delta_h)/(\varepsilon_2\Delta_h)`:

    .. math::
        \bar h = \begin{cases}
          -K_s\sigma & \lVert\sigma\rVert \le \Delta_h \\
          -(1-c_1)K_s\sigma - c_1 h_s\,\sigma/\lVert\sigma\rVert
            & \Delta_h < \lVert\sigma\rVert \le (1+\varepsilon_2)\Delta_h\\
          -h_s\,\sigma/\lVert\sigma\rVert & \lVert\sigma\rVert > (1+\varepsilon_2)\Delta_h
        \end{cases}

    It satisfies (7.18) with :math:`\varepsilon = (1+\varepsilon_2)\Delta`. Near :math:`\sigma = 0` the
    gain :math:`K_s` can be tuned per joint up to the chattering limit; far from it the unit-vector
    law keeps the global guarantee.

    Args:
        Ks: symmetric positive definite gain, shape (n, n) or its diagonal (n,) [N·m·s/rad].
        delta: :math:`\Delta > 0` [N·m·rad/s].
        eps1: :math:`\varepsilon_1 > 0` [N·m].
        eps2: :math:`\varepsilon_2 > 0` (dimensionless).
    """

    name = "modified"

    def __init__(self, Ks, delta: float, eps1: float = 1.0, eps2: float = 0.5):
        K = np.asarray(Ks, dtype=float)
        self.Ks = np.ascontiguousarray(np.diag(K) if K.ndim == 1 else K)
        if not (delta > 0 and eps1 > 0 and eps2 > 0):
            raise GainError(f"ModifiedBoundaryLayer needs delta, eps1, eps2 > 0; got {delta}, {eps1}, {eps2}")
        self.delta, self.eps1, self.eps2 = float(delta), float(eps1), float(eps2)

    def __call__(self, sigma: np.ndarray, h_s: float) -> np.ndarray:
        r""":math:`\bar h` of (7.22) for the bound ``h_s`` [N·m]."""
        return modified_boundary_layer(_vec(sigma), float(h_s), self.Ks, self.delta, self.eps1, self.eps2)

    def epsilon(self, h_s: float = 0.0) -> float:
        r""":math:`\varepsilon = (1+\varepsilon_2)\Delta`."""
        return (1.0 + self.eps2) * self.delta
