r"""A small, generic sampled-data simulator for the Part I examples (chapters 2, 3 and 6).

The dissertation's simulations (sections 3.5 and 6.3) implement continuous control laws digitally:
"Sampling time is 1 ms", and "the only approximation comes from the discrete implementation of the
continuous control laws" [§6.3]. This module reproduces that set-up for any plant
:math:`\dot x = f(x, u, t)`:

* the controller is called once per period :math:`T_s` with the sampled state :math:`x(t_k)` and
  returns :math:`u_k`, held constant on :math:`[t_k, t_{k+1})` (zero-order hold);
* the controller integrates its own states (estimates :math:`\hat\theta`, reference filters, dynamic
  compensators) over one period when it is stepped;
* the plant ODE is integrated between samples with ``substeps`` classical Runge-Kutta 4 steps.

A divergence guard stops the run with :class:`~arc_pin.errors.DivergenceError` naming the time and
the offending signal as soon as a state, an input or a recorded controller signal is non-finite or
exceeds ``guard`` in magnitude. It never returns NaN samples.

This simulator is deliberately independent of the robot simulator :mod:`arc_pin.simulation`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from arc_pin.errors import DivergenceError, NonFiniteError, ShapeError, TimingError


class SampledController(Protocol):
    """What :func:`simulate_sampled` needs from a controller.

    ``reset(t0, x0)`` initializes the internal states (e.g. the trajectory initialization (3.48)),
    ``step(t, x)`` returns the held input :math:`u_k` and advances the internal states by one period,
    ``signals()`` returns the internal signals at the last ``step`` (before the advance), e.g.
    ``{"z": ..., "theta_hat": ...}``; each must keep its shape over the run.
    """

    dt: float

    def reset(self, t0: float, x0: np.ndarray) -> None: ...  # noqa: D102

    def step(self, t: float, x: np.ndarray) -> np.ndarray: ...  # noqa: D102

    def signals(self) -> dict[str, np.ndarray]: ...  # noqa: D102


@dataclass
class SampledResult:
    """Arrays of a sampled-data run, one row per control instant :math:`t_k = t_0 + k T_s`.

    Attributes:
        t: sample times [s], shape (N,).
        x: plant state at :math:`t_k`, shape (N, n).
        u: input held on :math:`[t_k, t_{k+1})`, shape (N, m).
        signals: controller signals at :math:`t_k` (e.g. ``"z"``, ``"theta_hat"``, ``"theta_hat_pi"``),
            each of shape (N, ...).
        diverged_at: time [s] at which the divergence guard fired, or ``None`` (only set when the run
            was made with ``stop_on_divergence=False``; the arrays then end at the last good sample).
        diverged_signal: name of the offending signal, or ``None``.
        meta: free-form JSON-able metadata.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    diverged_at: float | None = None
    diverged_signal: str | None = None
    meta: dict = field(default_factory=dict)

    def until(self, t_end: float) -> SampledResult:
        r"""The samples with :math:`t_k \le t_{end}` (a run is causal: this equals a shorter run)."""
        m = self.t <= t_end + 1e-12
        div = self.diverged_at if (self.diverged_at is not None and self.diverged_at <= t_end) else None
        return SampledResult(
            t=self.t[m],
            x=self.x[m],
            u=self.u[m],
            signals={k: v[m] for k, v in self.signals.items()},
            diverged_at=div,
            diverged_signal=self.diverged_signal if div is not None else None,
            meta=dict(self.meta),
        )

    @property
    def theta_hat(self) -> np.ndarray:
        r"""The parameter estimates :math:`\\hat\\theta(t_k)`, shape (N, p) (empty when not recorded)."""
        return self.signals.get("theta_hat", np.zeros((self.t.size, 0)))

    @property
    def z(self) -> np.ndarray:
        """The error variables :math:`z(t_k)`, shape (N, n_z) (empty when not recorded)."""
        return self.signals.get("z", np.zeros((self.t.size, 0)))


def _rk4(f: Callable, t: float, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    k1 = f(t, x, u)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1, u)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2, u)
    k4 = f(t + h, x + h * k3, u)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _check(name: str, v: np.ndarray, t: float, guard: float) -> None:
    if not np.all(np.isfinite(v)):
        raise DivergenceError(f"signal {name!r} became non-finite at t = {t:.4f} s", t=t, signal=name)
    m = float(np.max(np.abs(v))) if v.size else 0.0
    if m > guard:
        raise DivergenceError(
            f"signal {name!r} exceeded the divergence guard ({m:.3g} > {guard:.3g}) at t = {t:.4f} s",
            t=t,
            signal=name,
        )


def simulate_sampled(
    plant: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    controller: SampledController,
    x0,
    t_final: float,
    *,
    t0: float = 0.0,
    substeps: int = 4,
    guard: float = 1e8,
    stop_on_divergence: bool = True,
    progress: bool = False,
) -> SampledResult:
    r"""Run ``controller`` on ``plant`` with a zero-order hold at ``controller.dt``.

    Args:
        plant: right-hand side :math:`f(t, x, u)` of the true plant, returning shape (n,).
        controller: a :class:`SampledController`; its ``dt`` [s] is the sampling period.
        x0: initial plant state, shape (n,).
        t_final: horizon [s] (the run records :math:`\lfloor (t_f - t_0)/T_s \rfloor + 1` samples).
        t0: initial time [s].
        substeps: RK4 steps per sampling period for the plant (>= 1).
        guard: magnitude above which a state, input or signal counts as diverged.
        stop_on_divergence: raise :class:`DivergenceError` (default) or stop and return the samples
            recorded so far with ``diverged_at``/``diverged_signal`` set.
        progress: print a one-line progress indicator.

    Returns:
        A :class:`SampledResult`.

    Raises:
        DivergenceError: a state, input or signal became non-finite or exceeded ``guard``, or the
            controller raised :class:`~arc_pin.errors.NonFiniteError` (``.t`` [s] and ``.signal`` name it).
        TimingError: non-positive ``dt``, ``substeps`` or horizon.
        ShapeError: ``x0`` or the plant output have the wrong shape.
    """
    dt = float(controller.dt)
    if not (dt > 0 and np.isfinite(dt)):
        raise TimingError(f"controller.dt must be a finite positive period [s]; got {dt}")
    if int(substeps) < 1:
        raise TimingError(f"substeps must be >= 1; got {substeps}")
    if not (t_final > t0):
        raise TimingError(f"t_final must exceed t0; got t0={t0}, t_final={t_final}")
    x = np.array(x0, dtype=float).reshape(-1)
    if x.size == 0:
        raise ShapeError("x0 must be a non-empty state vector")
    _check("x", x, t0, guard)
    n_steps = int(np.floor((t_final - t0) / dt + 1e-9)) + 1
    h = dt / int(substeps)

    controller.reset(t0, x.copy())
    ts, xs, us = [], [], []
    sigs: dict[str, list] = {}
    div_t = div_sig = None
    report_every = max(1, n_steps // 20)
    try:
        for k in range(n_steps):
            t = t0 + k * dt
            try:
                u = np.atleast_1d(np.asarray(controller.step(t, x.copy()), dtype=float))
            except NonFiniteError as exc:  # the law itself became undefined (e.g. a singular gain)
                raise DivergenceError(f"controller failed at t = {t:.4f} s: {exc}", t=t, signal="u") from exc
            _check("u", u, t, guard)
            s = controller.signals()
            for name, v in s.items():
                _check(name, np.asarray(v, dtype=float), t, guard)
            ts.append(t)
            xs.append(x.copy())
            us.append(u.copy())
            for name, v in s.items():
                sigs.setdefault(name, []).append(np.array(v, dtype=float, copy=True))
            if k == n_steps - 1:
                break
            for j in range(int(substeps)):
                x = _rk4(plant, t + j * h, x, u, h)
            if x.shape != xs[0].shape:
                raise ShapeError(f"plant must return shape {xs[0].shape}; got {x.shape}")
            _check("x", x, t + dt, guard)
            if progress and k % report_every == 0:
                print(f"\r  t = {t:7.3f} s", end="", flush=True)
    except DivergenceError as exc:
        if stop_on_divergence:
            raise
        div_t, div_sig = exc.t, exc.signal
    if progress:
        print("\r", end="", flush=True)
    if not ts:
        raise DivergenceError(f"diverged at the first sample t = {t0} s", t=div_t, signal=div_sig)
    return SampledResult(
        t=np.asarray(ts),
        x=np.asarray(xs),
        u=np.asarray(us),
        signals={k: np.asarray(v) for k, v in sigs.items()},
        diverged_at=div_t,
        diverged_signal=div_sig,
        meta={"dt": dt, "substeps": int(substeps), "integrator": "rk4"},
    )
