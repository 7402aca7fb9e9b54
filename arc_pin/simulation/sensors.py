r"""Joint sensors of the sampled-data loop: encoder quantization, differenced + filtered velocity, noise.

The UCB/NSK SCARA of chapter 7 measured positions with resolver-to-digital converters giving
153,600 counts per revolution (4.09e-5 rad) and obtained the velocity "by the difference of two
consecutive position measurements with a first-order filter" (§7.3, [L8108-8110]). The filter's
cut-off is not given (U11 of docs/readings.md); :data:`DEFAULT_CUTOFF_HZ` is our documented choice.

At every control instant :math:`t_k` the :class:`Sensor` returns

.. math::

    q_m[k] &= \Delta_q \,\mathrm{round}\!\left((q(t_k) + n_q[k]) / \Delta_q\right),
    \qquad \Delta_q = 2\pi / N_\mathrm{counts} \\
    w[k] &= (q_m[k] - q_m[k-1]) / \Delta T \\
    \dot q_m[k] &= \dot q_m[k-1] + \alpha\,(w[k] - \dot q_m[k-1]) + n_v[k],
    \qquad \alpha = 1 - e^{-2\pi f_c \Delta T}

(the exact zero-order-hold discretization of :math:`1/(\tau s + 1)`, :math:`\tau = 1/(2\pi f_c)`:
DC gain 1, step response :math:`1 - e^{-k\Delta T/\tau}`). :math:`n_q, n_v` are optional seeded
Gaussian noises. :meth:`Sensor.ideal` returns the true state unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from arc_pin._jit import jit
from arc_pin.errors import NonFiniteError, ShapeError, SimulationError, TimingError

__all__ = ["Sensor", "DEFAULT_CUTOFF_HZ", "NSK_COUNTS_PER_REV"]

#: Encoder resolution of the NSK direct-drive motors of chapter 7 [counts/rev].
NSK_COUNTS_PER_REV = 153_600
#: Default cut-off of the first-order velocity filter [Hz] (not given in the text, U11 of docs/readings.md).
#: 100 Hz (τ ≈ 1.6 ms) keeps the filter lag well below the 20 rad/s sliding-mode corner of §7.4.2
#: while averaging the 0.041 rad/s velocity quantum (one count per 1 ms) over ~1.6 samples.
DEFAULT_CUTOFF_HZ = 100.0


def _per_joint(x, nv: int, name: str) -> np.ndarray | None:
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.full(nv, float(a))
    if a.shape != (nv,):
        raise ShapeError(f"{name}: expected a scalar or shape ({nv},), got {a.shape}")
    return a


@jit
def _quantize(q, inv_res, res):
    r""":math:`\mathrm{rint}(q / r)\,r` [rad]: ``q`` on the encoder grid :math:`r = 2\pi/\text{counts}`."""
    return np.rint(q * inv_res) * res


@jit
def _filtered(v, qm, q_prev, k, alpha):
    r""":math:`v + (q_m - q_{m,prev})\,k - \alpha v` (``k`` = α/ΔT): the filtered difference."""
    return v + (qm - q_prev) * k - alpha * v


@jit
def _encoder_step(q, dq, q_prev, v, inv_res, res, k, alpha, sq, sv, noise, qm_out, vm_out):
    r"""One encoder sample (:func:`_quantize`, :func:`_filtered`, the noises) in one compiled call.

    :math:`q_m` = ``_quantize(q + s_q n_q)`` into ``qm_out`` and ``q_prev`` (the previous sample,
    updated in place), the filtered difference into ``v`` (the filter's state, in place) and
    :math:`v + s_v n_v` into ``vm_out``. ``noise`` is the sample's row of standard normals
    ``[n_q, n_v]``; ``sq`` / ``sv`` are empty when there is no position / velocity noise (the
    row then has no such part). The operations are those of :meth:`Sensor._position`,
    :func:`_filtered` and :meth:`Sensor._velocity_out`.

    Returns whether the sums of ``q`` and ``dq`` are finite (the cheap test of :meth:`Sensor.measure`).
    """
    nq = sq.shape[0]
    if nq:
        qm_out[:] = _quantize(q + sq * noise[:nq], inv_res, res)
    else:
        qm_out[:] = _quantize(q, inv_res, res)
    v[:] = _filtered(v, qm_out, q_prev, k, alpha)
    q_prev[:] = qm_out
    if sv.shape[0]:
        vm_out[:] = v + sv * noise[nq:]
    else:
        vm_out[:] = v
    return math.isfinite(q.sum()) and math.isfinite(dq.sum())


#: rows of standard normals a noisy sensor draws at a time (one row per sample: the stream is the same)
_NOISE_ROWS = 256
_NONE = np.zeros(0)
_NONE.setflags(write=False)


class Sensor:
    """Encoder + differenced/filtered velocity + optional noise, sampled at the control instants.

    Args:
        counts_per_rev: encoder resolution [counts/rev] (scalar or per joint); None = no quantization.
        cutoff_hz: cut-off f_c [Hz] of the first-order velocity filter; None = raw differences
            (α = 1). Ignored when ``differentiate`` is False.
        differentiate: if True the velocity is obtained by differencing measured positions
            (the experiment); if False the true velocity (+ noise) is returned.
        position_noise_std: std of Gaussian noise on q before quantization [rad] (scalar/per joint).
        velocity_noise_std: std of Gaussian noise added to the velocity output [rad/s].
        seed: seed of the noise generator; the generator is re-seeded at every :meth:`reset` so
            that repeated simulations are identical.
    """

    def __init__(
        self,
        counts_per_rev=None,
        *,
        cutoff_hz: float | None = DEFAULT_CUTOFF_HZ,
        differentiate: bool = True,
        position_noise_std=None,
        velocity_noise_std=None,
        seed: int = 0,
    ):
        if counts_per_rev is not None:
            c = np.asarray(counts_per_rev, dtype=float)
            if c.ndim > 1 or c.size == 0 or not np.all(np.isfinite(c)) or np.any(c <= 0):
                raise SimulationError(
                    "counts_per_rev must be None or positive encoder counts per revolution "
                    f"(a scalar or one per joint), got {counts_per_rev!r}"
                )
        self.counts_per_rev = counts_per_rev
        if cutoff_hz is not None and not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise SimulationError(f"cutoff_hz must be None or a positive frequency [Hz], got {cutoff_hz!r}")
        self.cutoff_hz = None if cutoff_hz is None else float(cutoff_hz)
        self.differentiate = bool(differentiate)
        self.position_noise_std = position_noise_std
        self.velocity_noise_std = velocity_noise_std
        self.seed = int(seed)
        self._ideal = False
        self._ready = False

    @classmethod
    def ideal(cls) -> Sensor:
        """A sensor that returns the true state (q, dq) unchanged."""
        s = cls(None, cutoff_hz=None, differentiate=False)
        s._ideal = True
        return s

    @classmethod
    def from_robot(cls, robot, **kwargs) -> Sensor:
        """Encoder resolution from ``robot.metadata["encoder_counts_per_rev"]`` (else no quantization)."""
        meta = getattr(robot, "metadata", None) or {}
        return cls(meta.get("encoder_counts_per_rev"), **kwargs)

    @property
    def is_ideal(self) -> bool:
        """True if the sensor passes the true state through."""
        return self._ideal

    def describe(self) -> dict:
        """JSON-able description (recorded in ``Result.meta``)."""

        def _j(x):
            return None if x is None else np.asarray(x, dtype=float).tolist()

        return {
            "ideal": self._ideal,
            "counts_per_rev": _j(self.counts_per_rev),
            "cutoff_hz": self.cutoff_hz,
            "differentiate": self.differentiate,
            "position_noise_std": _j(self.position_noise_std),
            "velocity_noise_std": _j(self.velocity_noise_std),
            "seed": self.seed,
        }

    # -- loop interface ---------------------------------------------------------------------------
    def reset(self, q0: np.ndarray, dq0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Start a run at the true state (q0, dq0) with sampling period ``dt`` [s]; returns the first sample.

        The velocity filter starts at the true initial velocity (the experiment starts at rest).
        """
        q0 = np.asarray(q0, dtype=float)
        dq0 = np.asarray(dq0, dtype=float)
        if not (math.isfinite(dt) and dt > 0):
            raise TimingError(f"sensor sampling period must be positive [s], got {dt!r}")
        self.nq, self.nv, self.dt = q0.size, dq0.size, float(dt)
        self._ready = True
        if self._ideal:
            return q0.copy(), dq0.copy()
        if self.differentiate and self.nq != self.nv:
            raise ShapeError(
                f"differencing positions needs nq == nv, got nq={self.nq}, nv={self.nv}; "
                "use differentiate=False for robots with non-Euclidean joints"
            )
        if self.counts_per_rev is None:
            self._res = self._inv_res = None
        else:
            c = _per_joint(self.counts_per_rev, self.nq, "counts_per_rev")
            assert c is not None  # counts_per_rev is not None here
            if not np.all(np.isfinite(c)) or np.any(c <= 0):
                raise SimulationError(f"counts_per_rev must be positive [counts/rev], got {c}")
            self._res = 2.0 * math.pi / c
            self._inv_res = c / (2.0 * math.pi)
        self._sq = _per_joint(self.position_noise_std, self.nq, "position_noise_std")
        self._sv = _per_joint(self.velocity_noise_std, self.nv, "velocity_noise_std")
        for nm, s in (("position_noise_std", self._sq), ("velocity_noise_std", self._sv)):
            if s is not None and (not np.all(np.isfinite(s)) or np.any(s < 0)):
                raise SimulationError(f"{nm} must be finite and >= 0, got {s}")
        self.alpha = 1.0 if self.cutoff_hz is None else 1.0 - math.exp(-2.0 * math.pi * self.cutoff_hz * dt)
        self._rng = np.random.default_rng(self.seed)
        self._width = (0 if self._sq is None else self.nq) + (0 if self._sv is None else self.nv)
        self._noise, self._row = np.zeros((0, self._width)), 0
        self._noise_row = _NONE
        qm = self._position(q0)
        self._q_prev = qm
        self._v = dq0.copy()
        return qm.copy(), self._velocity_out(dq0.copy())

    def quantize(self, q: np.ndarray) -> np.ndarray:
        """Round ``q`` [rad] to the encoder grid ``2π/counts_per_rev`` (identity without an encoder)."""
        if self._res is None:
            return np.array(q, dtype=float)
        return _quantize(np.asarray(q, dtype=float), self._inv_res, self._res)

    def _draw(self) -> np.ndarray:
        r"""The next sample's row of standard normals ``[n_q, n_v]`` (``_width`` of them).

        Drawn :data:`_NOISE_ROWS` rows at a time: ``standard_normal((m, w))`` is the stream of m
        draws of w, so the noise is the one a draw per sample gives (a test holds this).
        """
        i = self._row
        if i == self._noise.shape[0]:
            self._noise, i = self._rng.standard_normal((_NOISE_ROWS, self._width)), 0
        self._row = i + 1
        return self._noise[i]

    def _position(self, q: np.ndarray) -> np.ndarray:
        """``quantize(q + s_q n_q)`` [rad]; the sample's noise row is drawn here (kept for the velocity)."""
        if self._width:
            self._noise_row = self._draw()
        if self._sq is not None:
            q = q + self._sq * self._noise_row[: self.nq]
        return self.quantize(q)

    def _velocity_out(self, v: np.ndarray) -> np.ndarray:
        if self._sv is not None:
            return v + self._sv * self._noise_row[self._width - self.nv :]
        return v

    def measure(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Next sample (one control period after the previous one): ``(q_meas (nq,), dq_meas (nv,))``."""
        if not self._ready:
            raise SimulationError("Sensor.measure called before Sensor.reset")
        if self._ideal:
            return q.copy(), dq.copy()
        if self.differentiate and self._res is not None:  # one compiled call
            qm, vm = np.empty(self.nq), np.empty(self.nv)  # written by the compiled call (new: the caller's)
            finite = _encoder_step(
                q,
                dq,
                self._q_prev,
                self._v,
                self._inv_res,
                self._res,
                self.alpha / self.dt,
                self.alpha,
                _NONE if self._sq is None else self._sq,
                _NONE if self._sv is None else self._sv,
                self._draw() if self._width else _NONE,
                qm,
                vm,
            )
            if not finite and not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
                raise NonFiniteError("sensor input (true q, dq) is not finite")
            return qm, vm
        if not (math.isfinite(q.sum()) and math.isfinite(dq.sum())) and not (
            np.all(np.isfinite(q)) and np.all(np.isfinite(dq))
        ):
            raise NonFiniteError("sensor input (true q, dq) is not finite")
        qm = self._position(q)
        if self.differentiate:
            # v <- v + α (w − v), w = (q_m[k] − q_m[k−1]) / ΔT
            self._v = _filtered(self._v, qm, self._q_prev, self.alpha / self.dt, self.alpha)
            v = self._v
        else:
            v = dq
        self._q_prev = qm
        return qm.copy(), self._velocity_out(np.array(v))  # copies: the caller may modify them
