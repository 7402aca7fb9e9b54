"""Desired joint trajectories ``t -> (qd, dqd, ddqd)`` with analytic third derivative.

Every trajectory is a :class:`Trajectory`: calling it at a time ``t`` [s] returns the desired
position ``qd`` (nq,) [rad], velocity ``dqd`` (nv,) [rad/s] and acceleration ``ddqd`` (nv,)
[rad/s²]; :meth:`Trajectory.jerk` returns the third derivative (nv,) [rad/s³] for laws that need
it (e.g. the on-line initialisation of the compensator state (7.12) or backstepping). The
outputs are validated (shape and finiteness) and a violation raises
:class:`~arc_pin.errors.TrajectoryError`, so that a bad trajectory never reaches a controller as
a NaN torque. The arms arc_pin targets have revolute/prismatic joints, so ``nq == nv``.

Provided here:

* :func:`chapter7_trajectory` — the test trajectory of the UCB/NSK SCARA experiment (§7.4.1).
* :class:`Sinusoid` — per-joint ``q0 + A sin(2π f t + φ)`` with an optional smooth start.
* :class:`PointToPoint` — quintic (minimum-jerk) rest-to-rest motion.
* :class:`MultiSine` and :func:`exciting_trajectory` — finite Fourier series that stay within the
  joint position and velocity limits of any arm (payload/parameter identification runs).
* :class:`FunctionTrajectory` / :func:`as_trajectory` — wrap a user callable with shape checks.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from arc_pin.errors import NonFiniteError, ShapeError, TrajectoryError

__all__ = [
    "Trajectory",
    "ExpSmoothedCosine",
    "chapter7_trajectory",
    "Sinusoid",
    "PointToPoint",
    "MultiSine",
    "exciting_trajectory",
    "FunctionTrajectory",
    "as_trajectory",
]


def _vec(x: Any, n: int | None, name: str) -> np.ndarray:
    """Return ``x`` as a finite float vector of length ``n`` (scalars are broadcast)."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 and n is not None:
        a = np.full(n, float(a))
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        exp = f"({n},)" if n is not None else "(n,)"
        raise ShapeError(f"{name}: expected shape {exp} or a scalar, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name}: expected finite values, got {a}")
    return a.copy()


def _check_time(t: Any) -> float:
    try:
        tf = float(t)
    except (TypeError, ValueError):
        raise TrajectoryError(f"time t must be a real number [s], got {t!r}") from None
    if not math.isfinite(tf):
        raise TrajectoryError(f"time t must be finite [s], got {tf}")
    return tf


class Trajectory:
    """Base class of the desired joint trajectories (the protocol of ``docs/CONTRACTS.md``).

    Subclasses implement :meth:`_evaluate` returning ``(qd, dqd, ddqd, jerk)`` at a validated float
    time; :meth:`__call__` and :meth:`jerk` check the shapes and finiteness of what comes out.

    Attributes:
        nv: number of joints (velocity dimension); ``nq == nv`` for these joint-space trajectories.
    """

    nv: int
    nq: int

    def __init__(self, nv: int, nq: int | None = None):
        if int(nv) != nv or nv < 1:
            raise ShapeError(f"trajectory dimension nv must be a positive integer, got {nv!r}")
        self.nv = int(nv)
        self.nq = int(nv if nq is None else nq)

    # -- to implement ------------------------------------------------------------------------
    def _evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        raise NotImplementedError

    # -- public, validated ------------------------------------------------------------------
    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired ``(qd (nq,) [rad], dqd (nv,) [rad/s], ddqd (nv,) [rad/s²])`` at time ``t`` [s]."""
        qd, dqd, ddqd, _ = self._evaluate(_check_time(t))
        return (
            self._checked(qd, self.nq, "qd", t),
            self._checked(dqd, self.nv, "dqd", t),
            self._checked(ddqd, self.nv, "ddqd", t),
        )

    def jerk(self, t: float) -> np.ndarray:
        """Third derivative of the desired position (nv,) [rad/s³] at time ``t`` [s]."""
        j = self._evaluate(_check_time(t))[3]
        if j is None:
            raise TrajectoryError(f"{type(self).__name__} has no third derivative (jerk) available")
        return self._checked(j, self.nv, "jerk", t)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Evaluate at every time of ``t`` (N,) [s]; returns arrays (N, nq), (N, nv), (N, nv).

        Subclasses with a closed form evaluate the whole grid in one vectorized pass
        (:meth:`_sample_grid`); the others call :meth:`__call__` at each time.
        """
        ts = np.asarray(t, dtype=float).ravel()
        grid = self._sample_grid(ts)
        if grid is not None:
            if not all(bool(np.isfinite(a).all()) for a in grid):
                raise TrajectoryError(f"{type(self).__name__}: non-finite values on the sampled grid")
            return grid
        out = [self(float(tk)) for tk in ts]
        if not out:
            return np.zeros((0, self.nq)), np.zeros((0, self.nv)), np.zeros((0, self.nv))
        return tuple(np.array(c) for c in zip(*out, strict=True))  # type: ignore[return-value]

    def _sample_grid(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(qd, dqd, ddqd)`` (N, n) at the times ``t`` (N,) in one pass, or None (no closed form)."""
        return None

    @staticmethod
    def _checked(x: Any, n: int, name: str, t: float) -> np.ndarray:
        # fast path (the common case, a few hundred ns): a float vector of the right shape whose
        # sum is finite (NaN/inf propagate into the sum; an overflowing sum falls to the full check)
        if type(x) is np.ndarray and x.shape == (n,) and x.dtype == np.float64 and math.isfinite(x.sum()):
            return x
        a = np.asarray(x, dtype=float)
        if a.shape != (n,):
            if a.size == n and a.ndim <= 2:
                a = a.reshape(n)
            else:
                raise TrajectoryError(
                    f"trajectory output {name} at t={t} s: expected shape ({n},), got {a.shape}"
                )
        if not np.all(np.isfinite(a)):
            raise TrajectoryError(f"trajectory output {name} at t={t} s: expected finite values, got {a}")
        return a


class ExpSmoothedCosine(Trajectory):
    r"""Per-joint sinusoid with an exponentially smoothed start, the family of §7.4.1.

    .. math::

        q_{d,i}(t) = a_i \left(c_i - b_i e^{-\lambda t} - \cos(\omega_i t - \varphi_i)\right)

    With :math:`\varphi_i = \arctan(\omega_i/\lambda)`, :math:`b_i = \omega_i \sin\varphi_i / \lambda`
    and :math:`c_i = b_i + \cos\varphi_i` the trajectory starts at rest at zero
    (:math:`q_d(0) = \dot q_d(0) = \ddot q_d(0) = 0`), see :meth:`from_frequencies`.

    Args:
        amplitude: a (n,) [rad].
        offset: c (n,) [-].
        exp_coeff: b (n,) [-].
        omega: ω (n,) [rad/s].
        phase: φ (n,) [rad].
        rate: λ [1/s] of the smoothing exponential.
    """

    def __init__(self, amplitude, offset, exp_coeff, omega, phase, rate: float = 5.0):
        a = np.asarray(amplitude, dtype=float)
        n = int(a.size) if a.ndim else int(np.asarray(omega, dtype=float).size)
        super().__init__(n)
        self.a = _vec(amplitude, n, "amplitude")
        self.c = _vec(offset, n, "offset")
        self.b = _vec(exp_coeff, n, "exp_coeff")
        self.omega = _vec(omega, n, "omega")
        self.phase = _vec(phase, n, "phase")
        self.rate = float(rate)
        if not math.isfinite(self.rate) or self.rate <= 0:
            raise TrajectoryError(f"rate must be a positive finite number [1/s], got {rate!r}")
        # rows: q, dq, ddq, jerk = K0 + Ke e^{-λt} + Kc cos(ωt − φ) + Ks sin(ωt − φ)
        lam, w, a, b = self.rate, self.omega, self.a, self.b
        z = np.zeros(n)
        self._K0 = np.stack([a * self.c, z, z, z])
        self._Ke = np.stack([-a * b, lam * a * b, -(lam**2) * a * b, lam**3 * a * b])
        self._Kc = np.stack([-a, z, a * w**2, z])
        self._Ks = np.stack([z, a * w, z, -a * w**3])

    @classmethod
    def from_frequencies(cls, amplitude, omega, rate: float = 5.0) -> ExpSmoothedCosine:
        """Build the member that starts at rest at zero, from amplitudes [rad] and ω [rad/s]."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        phi = np.arctan(w / rate)
        b = w * np.sin(phi) / rate
        return cls(amplitude, b + np.cos(phi), b, w, phi, rate)

    def _evaluate(self, t: float):
        arg = self.omega * t - self.phase
        out = self._K0 + self._Ke * math.exp(-self.rate * t) + self._Kc * np.cos(arg) + self._Ks * np.sin(arg)
        return out[0], out[1], out[2], out[3]

    def _sample_grid(self, t: np.ndarray):
        # the same elementwise operations as _evaluate, on (N, 1, n) grids: equal bit for bit
        if t.size and not np.isfinite(t).all():
            raise TrajectoryError("time t must be finite [s]")
        arg = (self.omega * t[:, None] - self.phase)[:, None, :]
        e = np.exp(-self.rate * t)[:, None, None]
        out = self._K0[:3] + self._Ke[:3] * e + self._Kc[:3] * np.cos(arg) + self._Ks[:3] * np.sin(arg)
        return out[:, 0], out[:, 1], out[:, 2]


def chapter7_trajectory(amplitude2: float = 1.0) -> ExpSmoothedCosine:
    r"""The desired joint trajectories of the SCARA experiment, §7.4.1.

    .. math::

        q_{d1}(t) &= 1.5\,\left(1.181 - 0.3343\,e^{-5t} - \cos(\pi t - 0.561)\right) \\
        q_{d2}(t) &= 1.3045 - 0.538\,e^{-5t} - \cos\!\left(\tfrac{4}{3}\pi t - 0.697\right)

    in [rad], with analytic first, second and third derivatives. The printed constants make both
    joints start (to about 3e-4 rad) at rest at zero: φ = atan(ω/5), b = ω sin φ / 5,
    c = b + cos φ.

    Reading U9 (docs/readings.md): the printed q_d2 has an unmatched ")" that may hide an amplitude
    factor like q_d1's 1.5. Our reading: amplitude 1 for joint 2 (the constants are consistent
    for any factor); ``amplitude2`` lets a user try another reading.

    Args:
        amplitude2: amplitude factor of joint 2 [-] (1.0 = our reading of the text).

    Returns:
        A 2-joint :class:`Trajectory`.
    """
    return ExpSmoothedCosine(
        amplitude=[1.5, float(amplitude2)],
        offset=[1.181, 1.3045],
        exp_coeff=[0.3343, 0.538],
        omega=[math.pi, 4.0 * math.pi / 3.0],
        phase=[0.561, 0.697],
        rate=5.0,
    )


class _SmoothStart:
    r"""Additive start correction :math:`r(t) = (c_0 + c_1 t + c_2 t^2) e^{-\lambda t}`.

    The coefficients are chosen so that :math:`r(0), \dot r(0), \ddot r(0)` equal given values;
    the correction and its derivatives vanish exponentially with rate λ [1/s].
    """

    def __init__(self, d0: np.ndarray, d1: np.ndarray, d2: np.ndarray, rate: float):
        lam = float(rate)
        self.lam = lam
        self.c0 = d0
        self.c1 = d1 + lam * d0
        self.c2 = 0.5 * (d2 + 2.0 * lam * self.c1 - lam * lam * d0)

    def __call__(self, t: float):
        lam = self.lam
        e = math.exp(-lam * t)
        p = self.c0 + self.c1 * t + self.c2 * t * t
        p1 = self.c1 + 2.0 * self.c2 * t
        p2 = 2.0 * self.c2
        return (
            p * e,
            (p1 - lam * p) * e,
            (p2 - 2 * lam * p1 + lam * lam * p) * e,
            (-3 * lam * p2 + 3 * lam * lam * p1 - lam**3 * p) * e,
        )


class Sinusoid(Trajectory):
    r"""Per-joint sinusoid with an optional smooth start.

    .. math::

        q_{d,i}(t) = q_{0,i} + A_i \sin(2\pi f_i t + \phi_i) + r_i(t), \qquad
        r_i(t) = (c_{0i} + c_{1i} t + c_{2i} t^2)\, e^{-\lambda t}

    Without ``initial`` the correction r is zero. With ``initial`` the coefficients of r are
    chosen so that :math:`q_d(0), \dot q_d(0), \ddot q_d(0)` equal the given initial state (the
    same idea as the smoothed start of §7.4.1); r decays with rate λ = ``start_rate``.

    Args:
        q0: offset (n,) [rad] (a scalar is broadcast only if ``amplitude`` fixes n).
        amplitude: A (n,) [rad].
        freq_hz: f (n,) [Hz].
        phase: φ (n,) [rad].
        initial: None, an initial position (n,) [rad] (start at rest there), or a tuple
            ``(q, dq, ddq)`` of the initial desired position, velocity and acceleration.
        start_rate: λ [1/s] of the start correction.
    """

    def __init__(self, q0, amplitude, freq_hz, phase=0.0, *, initial=None, start_rate: float = 5.0):
        n = max(np.asarray(x, dtype=float).size for x in (q0, amplitude, freq_hz, phase))
        super().__init__(n)
        self.q0 = _vec(q0, n, "q0")
        self.amplitude = _vec(amplitude, n, "amplitude")
        self.freq_hz = _vec(freq_hz, n, "freq_hz")
        self.phase = _vec(phase, n, "phase")
        self.omega = 2.0 * math.pi * self.freq_hz
        self._start = None
        if initial is not None:
            if not (math.isfinite(start_rate) and start_rate > 0):
                raise TrajectoryError(f"start_rate must be positive and finite [1/s], got {start_rate!r}")
            if isinstance(initial, tuple):
                if len(initial) != 3:
                    raise ShapeError(f"initial: expected (q, dq, ddq), got a tuple of length {len(initial)}")
                qi, dqi, ddqi = (
                    _vec(x, n, nm)
                    for x, nm in zip(initial, ("initial q", "initial dq", "initial ddq"), strict=True)
                )
            else:
                qi, dqi, ddqi = _vec(initial, n, "initial"), np.zeros(n), np.zeros(n)
            s0, s1, s2, _ = self._plain(0.0)
            self._start = _SmoothStart(qi - s0, dqi - s1, ddqi - s2, start_rate)

    def _plain(self, t: float):
        arg = self.omega * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        w, a = self.omega, self.amplitude
        return self.q0 + a * s, a * w * c, -a * w * w * s, -a * w**3 * c

    def _evaluate(self, t: float):
        out = self._plain(t)
        if self._start is None:
            return out
        r = self._start(t)
        return tuple(x + y for x, y in zip(out, r, strict=True))


class PointToPoint(Trajectory):
    r"""Quintic (minimum-jerk) rest-to-rest motion from ``q0`` to ``q1`` in ``T`` seconds.

    .. math::

        q_d(t) = q_0 + (q_1 - q_0)\, s(\tau), \quad s(\tau) = 10\tau^3 - 15\tau^4 + 6\tau^5,
        \quad \tau = \mathrm{clip}((t - t_0)/T, 0, 1)

    Velocity and acceleration are zero at both ends; the position is held outside
    :math:`[t_0, t_0 + T]`.

    Args:
        q0: start (n,) [rad].
        q1: goal (n,) [rad].
        T: duration [s] (> 0).
        t0: start time [s].
    """

    def __init__(self, q0, q1, T: float, t0: float = 0.0):
        n = max(np.asarray(q0, dtype=float).size, np.asarray(q1, dtype=float).size)
        super().__init__(n)
        self.q0 = _vec(q0, n, "q0")
        self.q1 = _vec(q1, n, "q1")
        if not (math.isfinite(T) and T > 0):
            raise TrajectoryError(f"duration T must be positive and finite [s], got {T!r}")
        if not math.isfinite(t0):
            raise TrajectoryError(f"start time t0 must be finite [s], got {t0!r}")
        self.T, self.t0 = float(T), float(t0)

    def _evaluate(self, t: float):
        T, dq = self.T, self.q1 - self.q0
        tau = (t - self.t0) / T
        if tau <= 0.0 or tau >= 1.0:
            z = np.zeros(self.nv)
            return (self.q0.copy() if tau <= 0.0 else self.q1.copy()), z, z.copy(), z.copy()
        s = tau**3 * (10 - 15 * tau + 6 * tau * tau)
        s1 = 30 * tau**2 * (1 - tau) ** 2 / T
        s2 = 60 * tau * (1 - 3 * tau + 2 * tau * tau) / T**2
        s3 = 60 * (1 - 6 * tau + 6 * tau * tau) / T**3
        return self.q0 + dq * s, dq * s1, dq * s2, dq * s3


class MultiSine(Trajectory):
    r"""Finite Fourier series per joint (a classic "exciting" trajectory for identification).

    .. math::

        q_{d,i}(t) = c_i + \sum_{l=1}^{L} \left(a_{il} \sin(l\,\omega_f t)
        + b_{il} \cos(l\,\omega_f t)\right), \qquad \omega_f = 2\pi f_0

    The motion is periodic with period 1/f0 and all derivatives are analytic. A bound on the
    excursion is :math:`\sum_l (|a_{il}| + |b_{il}|)`, and on the velocity
    :math:`\sum_l l\,\omega_f (|a_{il}| + |b_{il}|)` (used by :func:`exciting_trajectory`).

    Args:
        offset: c (n,) [rad].
        sin_coeffs: a (n, L) [rad].
        cos_coeffs: b (n, L) [rad].
        base_freq_hz: f0 [Hz].
    """

    def __init__(self, offset, sin_coeffs, cos_coeffs, base_freq_hz: float):
        a = np.atleast_2d(np.asarray(sin_coeffs, dtype=float))
        b = np.atleast_2d(np.asarray(cos_coeffs, dtype=float))
        if a.shape != b.shape:
            raise ShapeError(
                f"sin_coeffs and cos_coeffs must have the same shape (n, L), got {a.shape} and {b.shape}"
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise NonFiniteError("MultiSine coefficients must be finite")
        n = a.shape[0]
        super().__init__(n)
        self.offset = _vec(offset, n, "offset")
        if not (math.isfinite(base_freq_hz) and base_freq_hz > 0):
            raise TrajectoryError(f"base_freq_hz must be positive and finite [Hz], got {base_freq_hz!r}")
        self.a, self.b, self.base_freq_hz = a, b, float(base_freq_hz)
        self._w = 2.0 * math.pi * self.base_freq_hz * np.arange(1, a.shape[1] + 1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        r"""Guaranteed bounds (n,), (n,): max :math:`|q_d - c|` [rad] and max :math:`|\dot q_d|` [rad/s]."""
        amp = np.abs(self.a) + np.abs(self.b)
        return amp.sum(axis=1), (amp * self._w).sum(axis=1)

    def acceleration_bound(self) -> np.ndarray:
        r"""Guaranteed bound (n,) on :math:`|\ddot q_d|` [rad/s²].

        It is :math:`\sum_l (l\omega_f)^2 (|a_{il}| + |b_{il}|)`.
        """
        return ((np.abs(self.a) + np.abs(self.b)) * self._w**2).sum(axis=1)

    def _evaluate(self, t: float):
        w = self._w
        s, c = np.sin(w * t), np.cos(w * t)
        a, b = self.a, self.b
        q = self.offset + a @ s + b @ c
        dq = a @ (w * c) - b @ (w * s)
        ddq = -(a @ (w * w * s) + b @ (w * w * c))
        jerk = -(a @ (w**3 * c)) + b @ (w**3 * s)
        return q, dq, ddq, jerk

    def _sample_grid(self, t: np.ndarray):
        # one matrix product per output on the (N, L) grid (equal to _evaluate to rounding, ~1e-16)
        if t.size and not np.isfinite(t).all():
            raise TrajectoryError("time t must be finite [s]")
        w = self._w
        wt = t[:, None] * w
        s, c = np.sin(wt), np.cos(wt)
        at, bt = self.a.T, self.b.T
        q = self.offset + s @ at + c @ bt
        dq = (c * w) @ at - (s * w) @ bt
        ddq = -((s * (w * w)) @ at + (c * (w * w)) @ bt)
        return q, dq, ddq


class FunctionTrajectory(Trajectory):
    """Wrap a user callable ``t -> (qd, dqd, ddqd)`` with shape and finiteness checks.

    Args:
        fn: callable of the time [s] returning ``(qd (nq,), dqd (nv,), ddqd (nv,))``.
        nv: joint dimension; if None it is read from ``fn(0.0)``.
        jerk: optional callable ``t -> (nv,)`` third derivative [rad/s³].
        nq: position dimension (defaults to nv).
    """

    def __init__(
        self,
        fn: Callable[[float], Any],
        nv: int | None = None,
        *,
        jerk: Callable[[float], Any] | None = None,
        nq: int | None = None,
    ):
        if not callable(fn):
            raise TrajectoryError(f"expected a callable t -> (qd, dqd, ddqd), got {type(fn).__name__}")
        if nv is None:
            out = fn(0.0)
            if not isinstance(out, (tuple, list)) or len(out) != 3:
                raise TrajectoryError("the trajectory callable must return a tuple (qd, dqd, ddqd)")
            nv = int(np.asarray(out[1]).size)
            nq = int(np.asarray(out[0]).size) if nq is None else nq
        super().__init__(nv, nq)
        self._fn, self._jerk = fn, jerk

    def _evaluate(self, t: float):
        out = self._fn(t)
        if not isinstance(out, (tuple, list)) or len(out) != 3:
            raise TrajectoryError(
                f"the trajectory callable must return a tuple (qd, dqd, ddqd) at t={t} s, "
                f"got {type(out).__name__}"
            )
        return out[0], out[1], out[2], (None if self._jerk is None else self._jerk(t))


def as_trajectory(obj: Any, nv: int | None = None) -> Trajectory:
    """Return ``obj`` if it is a :class:`Trajectory`, else wrap a callable in :class:`FunctionTrajectory`.

    Args:
        obj: a Trajectory or a callable ``t -> (qd, dqd, ddqd)``.
        nv: expected joint dimension (checked when given).
    """
    traj = obj if isinstance(obj, Trajectory) else FunctionTrajectory(obj, nv)
    if nv is not None and traj.nv != nv:
        raise TrajectoryError(f"trajectory has nv={traj.nv}, expected nv={nv}")
    return traj


# exciting_trajectory lives in arc_pin.excitation (it needs the robot's dynamics); re-exported here
from arc_pin.excitation import exciting_trajectory  # noqa: E402
