r"""A plant you write down yourself: :math:`\dot x = f(t, x, u)` (the Part I examples, chapters 2, 3, 6).

The dissertation's simulations (sections 3.5 and 6.3) implement continuous control laws digitally:
"Sampling time is 1 ms", and "the only approximation comes from the discrete implementation of the
continuous control laws" [§6.3]. :class:`StateSpacePlant` is that plant for
:func:`arc_pin.simulate`: the input is held over each control period (zero-order hold) and the ODE
is integrated between samples by :func:`~arc_pin.simulation.integrators.rk4` with plain vector
addition. It measures its whole state: ``measure()`` is ``Measurement(q=x)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from arc_pin._checks import as_vector
from arc_pin.errors import ShapeError
from arc_pin.protocols import Measurement
from arc_pin.simulation.integrators import rk4

__all__ = ["StateSpacePlant"]


class StateSpacePlant:
    r"""The plant :math:`\dot x = f(t, x, u)`, :math:`x \in \mathbb{R}^n`, :math:`u \in \mathbb{R}^{m}`.

    Args:
        f: right-hand side ``(t [s], x (n,), u (m,)) -> ẋ (n,)`` (e.g.
            :meth:`~arc_pin.theory.backstepping.SemiStrictFeedbackSystem.plant`).
        n: state dimension.
        nu: input dimension (default 1).
        x0: default initial state (n,) (default zeros), used by ``reset(t0, None)``.
        limit: symmetric input bound(s) (m,) or scalar; ``None`` (default): no saturation.
    """

    def __init__(
        self,
        f: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
        n: int,
        *,
        nu: int = 1,
        x0=None,
        limit=None,
    ):
        if not callable(f):
            raise ShapeError(f"f must be a callable (t, x, u) -> xdot; got {type(f).__name__}")
        if int(n) < 1 or int(nu) < 1:
            raise ShapeError(f"need n >= 1 states and nu >= 1 inputs; got n = {n}, nu = {nu}")
        self.f, self.n, self.nu = f, int(n), int(nu)
        self.x0 = np.zeros(self.n) if x0 is None else as_vector(x0, self.n, "x0").copy()
        self.limit = None if limit is None else np.broadcast_to(np.abs(np.asarray(limit, float)), (self.nu,))
        self._x = self.x0.copy()
        self._t = 0.0

    def reset(self, t0: float, state0: object = None) -> None:
        """Set time ``t0`` [s] and the state ``state0`` (n,) (``None``: the default ``x0``).

        Raises:
            ShapeError: ``state0`` does not have shape (n,).
            NonFiniteError: ``state0`` has a non-finite entry.
        """
        self._x = self.x0.copy() if state0 is None else as_vector(state0, self.n, "x0").copy()
        self._t = float(t0)

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """``clip(u, -limit, limit)`` (``u`` itself without a limit)."""
        return u if self.limit is None else np.clip(u, -self.limit, self.limit)

    def _rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        dx = np.asarray(self.f(t, x, u), dtype=float)
        if dx.shape != (self.n,):
            raise ShapeError(f"the plant f(t, x, u) must return shape ({self.n},); got {dx.shape}")
        return dx

    def step(self, t: float, u: np.ndarray, dt: float) -> None:
        """One RK4 step of length ``dt`` [s] from ``t`` [s] with ``u`` held."""
        rhs = self._rhs
        self._x = rk4(lambda tt, x: rhs(tt, x, u), t, self._x, dt)
        self._t = t + dt

    def measure(self) -> Measurement:
        """The whole state, ``Measurement(q=x)`` (a copy)."""
        return Measurement(self._x.copy())

    @property
    def state(self) -> np.ndarray:
        """The true state :math:`x` (n,) (a copy)."""
        return self._x.copy()

    @property
    def time(self) -> float:
        """Time [s] at the end of the last step (or of the reset)."""
        return self._t

    def describe(self) -> dict:
        """JSON-able settings (for the result's ``meta``)."""
        return {"plant": "StateSpacePlant", "n": self.n, "nu": self.nu}
