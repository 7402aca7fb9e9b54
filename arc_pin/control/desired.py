r"""The desired trajectory on the control grid, the samples the chapter-7 step reads.

The samples (and, for ``"desired"`` compensation, the model terms at the desired state) that
:class:`~arc_pin.control.controller.ARCController` reads every step.

A sample at :math:`t_k = t_0 + k\Delta T` is ``[q_d, \dot q_d, \ddot q_d]`` and, for the
desired-compensation laws (DCARC (7.34), DCAL, DCRC, ARCAG), :math:`Y(q_d, \dot q_d, \dot q_d,
\ddot q_d)`, :math:`f_0`, :math:`h_\theta` (7.32) and :math:`\Delta T\,\Gamma Y^T` (7.36), laid out
by :func:`~arc_pin.control.law.sample_layout`. They depend on the trajectory only, so they are
computed once per grid point: lazily in :meth:`DesiredSamples._at`, or for a whole horizon by
:meth:`DesiredSamples.precompute` (what :func:`arc_pin.simulate` does). Both go through
:meth:`DesiredSamples._derive_rows`: one Pinocchio regressor call per point, then one compiled call
(:func:`~arc_pin.control.law.desired_rows`) for all the points given. The cache is bounded by
``cache_mb`` (measured in ``tests/control/test_desired.py``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from arc_pin.control import law
from arc_pin.errors import NonFiniteError, NotResetError, ShapeError, TrajectoryError

__all__ = ["DesiredSamples"]

#: bytes a cache entry costs beyond its array's data (the ndarray object and the dict slot), measured
#: with tracemalloc (233 B on CPython 3.11 / NumPy 2); tests/control/test_controller.py holds the bound
_CACHE_ENTRY_OVERHEAD = 256

_pin_regressor = pin.computeJointTorqueRegressor
#: grid points whose desired samples :meth:`DesiredSamples.precompute` forms in one compiled call
_BLOCK = 512


class DesiredSamples:
    """The desired-trajectory cache of :class:`~arc_pin.control.controller.ARCController` (a mixin).

    It reads the controller's ``trajectory``, ``nv``, ``p``, ``name``, ``control_dt``,
    ``compensation``, ``regressor``, ``spec``, ``theta_M``, ``Gamma`` and ``_t0`` (set at reset),
    and owns ``_cache`` (grid index -> sample), ``_grid``, ``cache_mb`` [MB] and ``_cache_cap``.
    """

    trajectory: Any
    nv: int
    p: int
    name: str
    control_dt: float
    compensation: str
    regressor: Any
    spec: law.LawSpec
    theta_M: np.ndarray
    Gamma: np.ndarray
    _t0: float | None
    _cache: dict[int, np.ndarray]
    _grid: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    cache_mb: float
    _cache_cap: int | None
    _constants: tuple[int, np.ndarray, bool]
    _desired_sl: Any  # the SpaceRegressor behind `regressor` (set by the controller), or None

    def _sample(self, t: float) -> np.ndarray:
        r"""One sample of the desired trajectory at ``t`` (see :func:`~arc_pin.control.law.sample_layout`)."""
        out = self.trajectory(t)
        n = self.nv
        try:
            qd, dqd, ddqd = out
            tr = np.concatenate((qd, dqd, ddqd), dtype=float)  # one array, one finiteness test
        except (TypeError, ValueError):
            tr = None
        if tr is None or tr.shape != (3 * n,) or np.shape(qd) != (n,) or np.shape(dqd) != (n,):
            try:
                qd, dqd, ddqd = (np.asarray(a, dtype=float) for a in out)
            except (TypeError, ValueError):
                raise TrajectoryError(
                    f"trajectory({t}) must return (qd, dqd, ddqd); got {type(out).__name__}"
                ) from None
            raise TrajectoryError(
                f"trajectory({t}) must return three arrays of shape ({n},); got "
                f"{qd.shape}, {dqd.shape}, {ddqd.shape}"
            )
        if not math.isfinite(tr.sum()) and not np.all(np.isfinite(tr)):  # a sum that overflowed is fine
            raise TrajectoryError(
                f"trajectory({t}) returned non-finite values: qd={qd}, dqd={dqd}, ddqd={ddqd}"
            )
        if self.compensation != "desired":
            return tr
        qd, dqd, ddqd = tr[:n], tr[n : 2 * n], tr[2 * n :]
        return self._derive(t, qd, dqd, ddqd)

    def _derive(self, t: float, qd: np.ndarray, dqd: np.ndarray, ddqd: np.ndarray) -> np.ndarray:
        """The cached sample of the checked ``qd, dqd, ddqd`` (n,) at ``t`` (with Y, f0, h_θ, ΔTΓYᵀ)."""
        if self.compensation != "desired":
            return np.concatenate([qd, dqd, ddqd])
        out = np.empty(self._desired_constants()[0])
        self._derive_rows(t, 0.0, qd[None], dqd[None], ddqd[None], out[None])
        return out

    def _derive_rows(self, t0: float, dt: float, qd, dqd, ddqd, out: np.ndarray) -> None:
        r"""The ``"desired"`` samples of m grid points ``t0 + i dt`` into ``out`` (m, size); inputs (m, n).

        With the space's own regressor (:attr:`_desired_sl`, a
        :class:`~arc_pin.parameters.space.SpaceRegressor`), one Pinocchio call per point forms
        :math:`Y_{SL}(q_d, \dot q_d, \ddot q_d)` and one compiled call,
        :func:`~arc_pin.control.law.desired_rows`, forms every sample; a user's regressor is called
        point by point, then :func:`~arc_pin.control.law.desired_sample`. Both give the same numbers
        as the space's regressor called point by point.

        Raises:
            NonFiniteError: the regressor is not finite at a point (the first one is named).
        """
        size, dt_gamma, bound = self._desired_constants()
        m = qd.shape[0]
        reg = self._desired_sl
        bad = -1
        if reg is not None:
            sl = reg.slotine_li
            model, data = sl.model, sl.data
            Ysl = np.empty((m, self.nv, 10 * reg.space.nb if reg.layout.needs_rigid_body else 0))
            if Ysl.shape[2]:
                for i in range(m):
                    Ysl[i] = _pin_regressor(model, data, qd[i], dqd[i], ddqd[i])
            ints, floats = reg.layout.args()
            bad = law.desired_rows(qd, dqd, ddqd, Ysl, ints, floats, self.theta_M, dt_gamma, bound, out)
        else:
            theta_M = self.theta_M
            for i in range(m):
                f0, Y = self._call_regressor(qd[i], dqd[i], dqd[i], ddqd[i])
                if not law.desired_sample(qd[i], dqd[i], ddqd[i], Y, f0, theta_M, dt_gamma, bound, out[i]):
                    bad = i
                    break
        if bad >= 0:
            raise NonFiniteError(
                f"the regressor returned non-finite values at the desired state t={t0 + bad * dt}"
            )

    def _sample_size(self) -> int:
        """Floats per sample (:func:`~arc_pin.control.law.sample_layout`)."""
        n, p = self.nv, self.p
        return 3 * n + (2 * n * p + n + 1 if self.compensation == "desired" else 0)

    def _desired_constants(self) -> tuple[int, np.ndarray, bool]:
        r"""``(floats per sample, the diagonal of ΔT Γ (p,), robust term present)``, made once."""
        try:
            return self._constants
        except AttributeError:
            rob = bool(self.spec.codes[law.C_ROBUST] != law.R_NONE)  # then h_θ is cached with each sample
            self._constants = (self._sample_size(), self.control_dt * self.Gamma, rob)
            return self._constants

    def _call_regressor(self, q, dq, dqr, ddqr) -> tuple[np.ndarray, np.ndarray]:
        reg: Any = self.regressor
        f0, Y = reg(q, dq, dqr, ddqr)
        f0, Y = np.ascontiguousarray(f0, dtype=float), np.ascontiguousarray(Y, dtype=float)
        n, p = self.nv, self.p
        if Y.shape != (n, p) or f0.shape != (n,):
            raise ShapeError(f"regressor must return f0 ({n},) and Y ({n}, {p}); got {f0.shape}, {Y.shape}")
        return f0, Y

    def _at(self, t: float) -> np.ndarray:
        t0 = self._t0
        if t0 is None:
            raise NotResetError(f"{self.name}: call reset(t0, q, dq) first")
        kf = (t - t0) / self.control_dt
        k = round(kf)
        if abs(kf - k) >= 1e-6:
            return self._sample(t)
        tr = self._cache.get(k)
        if tr is None:
            g = self._grid
            if g is not None and 0 <= k < g[0].shape[0]:  # a point of the grid given to precompute
                tr = self._derive(t0 + k * self.control_dt, g[0][k], g[1][k], g[2][k])
            else:
                tr = self._sample(t0 + k * self.control_dt)
            self._store(k, tr)
        return tr

    def _store(self, k: int, tr: np.ndarray) -> None:
        """Insert grid point ``k``; beyond :attr:`cache_mb` the oldest entries are dropped."""
        cache = self._cache
        if self._cache_cap is None:
            self._cache_cap = max(1000, int(self.cache_mb * 1e6 / (tr.nbytes + _CACHE_ENTRY_OVERHEAD)))
        if len(cache) >= self._cache_cap:
            del cache[next(iter(cache))]
        cache[k] = tr

    def precompute(self, t_final: float, samples=None) -> None:
        r"""Fill the cache of the desired trajectory on the control grid up to ``t_final`` [s].

        The cache holds :math:`q_d, \dot q_d, \ddot q_d` (and, for ``"desired"`` compensation,
        :math:`f_0, Y, h_\theta` at the desired trajectory).

        Args:
            t_final: end of the grid [s] (the grid is :math:`t_0 + k\,\Delta T \le t_f`).
            samples: ``(qd, dqd, ddqd)``, each (N, n), the desired trajectory already evaluated at
                :math:`t_0 + k\,\Delta T`, k = 0..N-1 (what :func:`~arc_pin.simulate` hands over:
                it evaluates the grid once for the controller and the records). None: the trajectory's
                ``sample`` method evaluates the grid in one pass (one call per point without one).

        Needs :meth:`reset` first (the grid starts at :math:`t_0`). Without it the same values are
        computed lazily, once per grid point. The cache holds at most :attr:`cache_mb` megabytes
        (64 by default; about 8 kB per point for the Panda's 70 link parameters); points of a given
        grid beyond that are derived lazily, once per period, from ``samples``.

        Raises:
            NotResetError: before :meth:`reset`.
            TrajectoryError: ``samples`` of the wrong shape or with non-finite values.
        """
        if self._t0 is None:
            raise NotResetError("precompute needs reset(t0, q, dq) first (the grid starts at t0)")
        t0, dt, n = self._t0, self.control_dt, self.nv
        N = int(math.floor((t_final - t0) / dt + 1e-9)) + 1
        if samples is None:
            sample = getattr(self.trajectory, "sample", None)
            ts = t0 + np.arange(N) * dt
            samples = (
                sample(ts) if callable(sample) else tuple(zip(*(self.trajectory(t) for t in ts), strict=True))
            )
        g = tuple(np.ascontiguousarray(a, dtype=float) for a in samples)
        if len(g) != 3 or any(a.ndim != 2 or a.shape[1] != n or a.shape[0] != g[0].shape[0] for a in g):
            raise TrajectoryError(f"samples must be (qd, dqd, ddqd), each of shape (N, {n})")
        if not all(bool(np.isfinite(a).all()) for a in g):
            raise TrajectoryError("samples of the desired trajectory must be finite")
        self._grid = g
        N = min(N, g[0].shape[0])
        if self.compensation != "desired":  # rows of one (N, 3n) array: no per-point work
            rows = np.hstack(g)
            cap = max(1000, int(self.cache_mb * 1e6 / (rows[0].nbytes + _CACHE_ENTRY_OVERHEAD)))
            for k in range(min(N, cap)):
                if k not in self._cache:
                    self._store(k, rows[k].copy())  # a copy: a view would keep all N rows alive
            return
        n_p = self._sample_size()
        m = min(N, max(1000, int(self.cache_mb * 1e6 / (8 * n_p + _CACHE_ENTRY_OVERHEAD))))
        # the rest lazily, from the grid; blocks of _BLOCK points bound the scratch (the Panda's
        # Pinocchio regressor is 7 x 70 floats a point: 235 MB for a whole 60 s grid at 1 ms)
        for a in range(0, m, _BLOCK):
            todo = [k for k in range(a, min(a + _BLOCK, m)) if k not in self._cache]
            if not todo:
                continue
            k0, k1 = todo[0], todo[-1] + 1
            rows = np.empty((k1 - k0, n_p))
            self._derive_rows(t0 + k0 * dt, dt, g[0][k0:k1], g[1][k0:k1], g[2][k0:k1], rows)
            for k in todo:
                self._store(k, rows[k - k0].copy())  # copies: the cache's bound counts each entry
