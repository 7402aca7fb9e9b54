r"""Gain adaptation with :math:`\sigma`-modification: (7.55) (PIDAC) and (7.66) (ARCAG).

The nonlinear PID adaptive controller (7.53) and the ARC with adjustable gains (7.65) replace the
constant feedback gains by estimates. With a diagonal :math:`\hat K_\sigma = \mathrm{diag}(\hat\theta_K)`,
:math:`Y_K(\sigma) = \mathrm{diag}(\sigma)` (7.54), and the laws are (7.55)

.. math::
    \dot{\hat f}_c &= \Gamma'_f\,[-\Gamma''_f(\hat f_c - f_{c0}) - \sigma] \\
    \dot{\hat\theta}_K &= \Gamma'_{\theta K}\,[-\Gamma''_{\theta K}(\hat\theta_K - \theta_{K0})
        + Y_K(\sigma)^T\sigma] \qquad (Y_K^T\sigma = \sigma\circ\sigma) \\
    \dot{\hat\gamma}_5 &= \Gamma'_\gamma\,[-\Gamma''_\gamma(\hat\gamma_5 - \gamma_{50})
        + \lVert x_\sigma\rVert^2\lVert\sigma\rVert^2]

(7.66) is the same without the :math:`\hat f_c` law. The leakage :math:`\Gamma''` (the
:math:`\sigma`-modification) keeps the estimates bounded under disturbances; with small
:math:`\Gamma''` the gains keep growing while the error is not zero, which is why §7.4.3 (d) warns
that final gains may become too large. All rates here are diagonal (vectors), as in §7.4.2.

**Shaped gains.** (7.54) only asks for :math:`\hat K_\sigma\sigma = Y_K(\sigma)\hat\theta_K` linear in
:math:`\hat\theta_K`. With an s.p.d. *shape* :math:`S` (e.g. the mean inertia :math:`\bar M`) and
:math:`T = S^{1/2}`, ``shape=S`` uses :math:`\hat K_\sigma = T\,\mathrm{diag}(\hat\theta_K)\,T`, i.e.
:math:`Y_K(\sigma) = T\,\mathrm{diag}(T\sigma)` and :math:`Y_K^T\sigma = (T\sigma)\circ(T\sigma)`: the same
law in inertia-weighted coordinates, where :math:`\hat\theta_K` are rates [1/s]. Without ``shape``
(the dissertation's choice) :math:`T = I`. Diagonal gains are a poor fit for arms with strongly
coupled inertia (see :func:`arc_pin.control.presets.inertia_scale`).

In sampled data the laws are integrated by forward Euler with the control period. The gain
:math:`\hat\theta_K` cannot become negative: its rate is at least :math:`-\Gamma'\Gamma''\hat\theta_K
+ \Gamma'\Gamma''\theta_{K0}` with :math:`\theta_{K0} > 0`, and :math:`\Delta T\,\Gamma'\Gamma'' < 1` is
checked at construction.
"""

from __future__ import annotations

import numpy as np

from arc_pin._jit import dot, jit, matvec
from arc_pin.errors import GainError

__all__ = ["GainAdaptation", "gain_feedback", "gain_step"]


# --- the per-step arithmetic, once (compiled by numba when installed) -----------------------------
@jit
def gain_feedback(x, sigma, T):
    r""":math:`\hat K_\sigma\sigma = Y_K(\sigma)\hat\theta_K` (7.54) (a new (n,) array).

    ``x = [\hat\theta_K (n); \hat\gamma_5; \hat f_c (n)]`` is the packed gain state; ``T`` is the
    (n, n) square root of the gain shape, or a (0, 0) array for the diagonal :math:`T = I`.
    """
    n = sigma.shape[0]
    if T.shape[0] == 0:
        return x[:n] * sigma
    return matvec(T, x[:n] * matvec(T, sigma, np.empty(n)), np.empty(n))


@jit
def gain_step(x, sigma, xs2, dt, T, K0, rate_K, leak_K, g5, fc0, rate_fc, leak_fc):
    r"""One forward-Euler step of (7.55) (``fc0`` of size n) or (7.66) (``fc0`` empty), in place on ``x``.

    .. math::
        \hat\theta_K^+ = \hat\theta_K + \Delta T\,\Gamma'_{\theta K}[(T\sigma)\circ(T\sigma)
            - \Gamma''_{\theta K}(\hat\theta_K - \theta_{K0})],\quad
        \hat\gamma_5^+ = \hat\gamma_5 + \Delta T\,\Gamma'_\gamma[\lVert x_\sigma\rVert^2\lVert\sigma\rVert^2
            - \Gamma''_\gamma(\hat\gamma_5 - \gamma_{50})],\quad
        \hat f_c^+ = \hat f_c + \Delta T\,\Gamma'_f[-\Gamma''_f(\hat f_c - f_{c0}) - \sigma]

    Args:
        x: the packed state ``[theta_K (n); gamma5_hat; f_c hat (n)]`` (updated in place).
        sigma: :math:`\sigma` (n,).
        xs2: :math:`\lVert x_\sigma\rVert^2`.
        dt: :math:`\Delta T` [s].
        T: as in :func:`gain_feedback`.
        K0: :math:`\theta_{K0}` (n,).
        rate_K: :math:`\Gamma'_{\theta K}` (n,).
        leak_K: :math:`\Gamma''_{\theta K}` (n,).
        g5: ``[gamma5_0, rate_gamma5, leak_gamma5]``.
        fc0: :math:`f_{c0}` (n,), or empty for (7.66).
        rate_fc: :math:`\Gamma'_f` (n,) or empty.
        leak_fc: :math:`\Gamma''_f` (n,) or empty.
    """
    n = sigma.shape[0]
    ts = sigma if T.shape[0] == 0 else matvec(T, sigma, np.empty(n))
    K = x[:n]
    x[:n] = K + (dt * rate_K) * (ts * ts - leak_K * (K - K0))
    g5h = x[n]
    x[n] = g5h + dt * g5[1] * (xs2 * dot(sigma, sigma) - g5[2] * (g5h - g5[0]))
    if fc0.shape[0] != 0:
        f = x[n + 1 :]
        x[n + 1 :] = f + (dt * rate_fc) * (-leak_fc * (f - fc0) - sigma)


def _vec(name: str, value, n: int, *, positive: bool = True) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.ndim == 2 and a.shape == (n, n):
        if np.count_nonzero(a - np.diag(np.diag(a))):
            raise GainError(f"{name} must be diagonal (gain adaptation uses diagonal rates); got {a}")
        a = np.diag(a).copy()
    if a.shape != (n,):
        raise GainError(
            f"{name} must be a scalar, a vector of length {n} or a diagonal ({n},{n}) "
            f"matrix; got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise GainError(f"{name} must be finite; got {a}")
    if positive and np.any(a <= 0):
        raise GainError(f"{name} must be > 0 componentwise; got {a}")
    return a


class GainAdaptation:
    r"""The :math:`\sigma`-modified gain laws (7.55) (with ``fc0``) or (7.66) (without).

    Args:
        nv: number of joints.
        K0: :math:`\theta_{K0}`, initial diagonal of :math:`\hat K_\sigma` [N·m·s/rad], (n,).
        rate_K: :math:`\Gamma'_{\theta K}` (diagonal, (n,)).
        leak_K: :math:`\Gamma''_{\theta K}` (diagonal, (n,)).
        gamma5_0: :math:`\gamma_{50} > 0`.
        rate_gamma5: :math:`\Gamma'_\gamma > 0`.
        leak_gamma5: :math:`\Gamma''_\gamma > 0`.
        fc0: :math:`f_{c0}` [N·m], (n,), or ``None`` for (7.66) (no :math:`\hat f_c`).
        rate_fc: :math:`\Gamma'_f` (diagonal, (n,)); required with ``fc0``.
        leak_fc: :math:`\Gamma''_f` (diagonal, (n,)); required with ``fc0``.
        shape: optional s.p.d. (n, n) :math:`S`; then :math:`\hat K_\sigma = S^{1/2}\mathrm{diag}
            (\hat\theta_K)S^{1/2}` (see the module docstring).
    """

    def __init__(
        self,
        nv: int,
        K0,
        rate_K,
        leak_K,
        gamma5_0: float,
        rate_gamma5: float,
        leak_gamma5: float,
        fc0=None,
        rate_fc=None,
        leak_fc=None,
        shape=None,
    ):
        n = self.nv = int(nv)
        if shape is None:
            self.T = None
        else:
            S = np.asarray(shape, dtype=float)
            if S.shape != (n, n) or not np.all(np.isfinite(S)) or not np.allclose(S, S.T):
                raise GainError(f"shape must be a finite symmetric ({n},{n}) matrix; got {S.shape}")
            w, V = np.linalg.eigh(0.5 * (S + S.T))
            if w.min() <= 0:
                raise GainError(f"shape must be positive definite; smallest eigenvalue {w.min()}")
            self.T = (V * np.sqrt(w)) @ V.T
        self.K0 = _vec("theta_K0", K0, n)
        self.rate_K = _vec("Gamma'_thetaK", rate_K, n)
        self.leak_K = _vec("Gamma''_thetaK", leak_K, n)
        self.gamma5_0 = float(_vec("gamma5_0", gamma5_0, 1)[0])
        self.rate_gamma5 = float(_vec("Gamma'_gamma", rate_gamma5, 1)[0])
        self.leak_gamma5 = float(_vec("Gamma''_gamma", leak_gamma5, 1)[0])
        self.adapt_fc = fc0 is not None
        if self.adapt_fc:
            if rate_fc is None or leak_fc is None:
                raise GainError("fc adaptation (7.55) needs rate_fc (Gamma'_f) and leak_fc (Gamma''_f)")
            self.fc0 = _vec("f_c0", fc0, n, positive=False)
            self.rate_fc = _vec("Gamma'_f", rate_fc, n)
            self.leak_fc = _vec("Gamma''_f", leak_fc, n)
        empty = np.zeros(0)
        self._T = np.zeros((0, 0)) if self.T is None else np.ascontiguousarray(self.T)
        self._law = (
            self._T,
            self.K0,
            self.rate_K,
            self.leak_K,
            np.array([self.gamma5_0, self.rate_gamma5, self.leak_gamma5]),
            self.fc0 if self.adapt_fc else empty,
            self.rate_fc if self.adapt_fc else empty,
            self.leak_fc if self.adapt_fc else empty,
        )
        self.reset()

    def check_step(self, dt: float) -> None:
        """Refuse a control period for which the forward-Euler leakage overshoots (dt Γ'Γ'' ≥ 1)."""
        worst = max(
            float(np.max(self.rate_K * self.leak_K)),
            self.rate_gamma5 * self.leak_gamma5,
            float(np.max(self.rate_fc * self.leak_fc)) if self.adapt_fc else 0.0,
        )
        if dt * worst >= 1.0:
            raise GainError(
                f"gain adaptation too fast for control_dt={dt} s: max Gamma'*Gamma'' = {worst} "
                f"needs dt*Gamma'*Gamma'' < 1"
            )

    def reset(self) -> None:
        r"""Start from the initial estimates :math:`\theta_{K0}, \gamma_{50}, f_{c0}`."""
        n = self.nv
        # one packed state [theta_K (n), gamma5_hat, f_c hat (n)], the layout of gain_step
        x = self.__dict__.get("_x")
        if x is None:
            x = self._x = np.zeros(2 * n + 1)
        x[:n] = self.K0
        x[n] = self.gamma5_0
        x[n + 1 :] = self.fc0 if self.adapt_fc else 0.0

    @property
    def K_hat(self) -> np.ndarray:
        r""":math:`\hat\theta_K` (n,) (a view of the state: updated in place)."""
        return self._x[: self.nv]

    @K_hat.setter
    def K_hat(self, value) -> None:
        self._x[: self.nv] = value

    @property
    def gamma5_hat(self) -> float:
        r""":math:`\hat\gamma_5`."""
        return float(self._x[self.nv])

    @gamma5_hat.setter
    def gamma5_hat(self, value: float) -> None:
        self._x[self.nv] = value

    @property
    def fc_hat(self) -> np.ndarray | None:
        r""":math:`\hat f_c` (n,) (a view of the state), ``None`` for (7.66)."""
        return self._x[self.nv + 1 :] if self.adapt_fc else None

    @fc_hat.setter
    def fc_hat(self, value) -> None:
        if not self.adapt_fc:
            raise GainError("this gain law (7.66) has no f_c estimate")
        self._x[self.nv + 1 :] = value

    def feedback(self, sigma: np.ndarray) -> np.ndarray:
        r""":math:`\hat K_\sigma\sigma = Y_K(\sigma)\hat\theta_K` (7.54)."""
        return gain_feedback(self._x, np.ascontiguousarray(sigma, dtype=float), self.T_matrix)

    def K_matrix(self) -> np.ndarray:
        r"""The current :math:`\hat K_\sigma` (n, n)."""
        if self.T is None:
            return np.diag(self.K_hat)
        return self.T @ np.diag(self.K_hat) @ self.T

    def update(self, sigma: np.ndarray, xs2: float, dt: float) -> None:
        r"""One forward-Euler step of (7.55)/(7.66); ``xs2`` is :math:`\lVert x_\sigma\rVert^2`."""
        gain_step(
            self._x, np.ascontiguousarray(sigma, dtype=float), float(xs2), float(dt), *self.law_arrays()
        )

    @property
    def T_matrix(self) -> np.ndarray:
        """:math:`T = S^{1/2}` (n, n), or a (0, 0) array for the diagonal law (:math:`T = I`)."""
        return self._T

    def law_arrays(self) -> tuple[np.ndarray, ...]:
        """``(T, K0, rate_K, leak_K, g5, fc0, rate_fc, leak_fc)``: the constants of :func:`gain_step`."""
        return self._law

    def initial_state(self) -> np.ndarray:
        r"""The packed initial state ``[theta_K0 (n); gamma5_0; f_c0 (n) or 0]`` (a new array)."""
        n = self.nv
        x = np.zeros(2 * n + 1)
        x[:n] = self.K0
        x[n] = self.gamma5_0
        if self.adapt_fc:
            x[n + 1 :] = self.fc0
        return x
