"""The generic sampled-data simulator: zero-order hold, RK4 accuracy, divergence guard, timing errors."""

import numpy as np
import pytest

from arc_pin.errors import DivergenceError, ShapeError, TimingError
from arc_pin.theory.sampled import simulate_sampled


class Ramp:
    """u_k = k: piecewise-constant input; records its own sample count."""

    def __init__(self, dt=0.01):
        self.dt = dt

    def reset(self, t0, x0):
        self.k = 0

    def step(self, t, x):
        self.k += 1
        self._s = {"k": np.array([self.k - 1.0])}
        return np.array([self.k - 1.0])

    def signals(self):
        return self._s


def test_zero_order_hold_is_exact_for_an_integrator():
    r = simulate_sampled(lambda t, x, u: u.copy(), Ramp(0.01), [0.0], 1.0, substeps=1)
    k = np.arange(r.t.size)
    # x(t_k) = dt * sum_{j<k} j exactly (u held on each period)
    assert np.allclose(r.x[:, 0], 0.01 * k * (k - 1) / 2, atol=1e-12)
    assert np.array_equal(r.u[:, 0], k.astype(float)) and r.t.size == 101
    assert np.array_equal(r.signals["k"][:, 0], k.astype(float))


def test_rk4_substeps_accuracy():
    r = simulate_sampled(lambda t, x, u: -x, Ramp(0.01), [1.0], 2.0, substeps=4)
    assert np.allclose(r.x[:, 0], np.exp(-r.t), rtol=1e-9)


def test_until_equals_a_shorter_run():
    f = lambda t, x, u: -x + 0.001 * u  # noqa: E731
    a = simulate_sampled(f, Ramp(0.01), [1.0], 2.0)
    b = simulate_sampled(f, Ramp(0.01), [1.0], 1.0)
    c = a.until(1.0)
    assert np.array_equal(c.t, b.t) and np.allclose(c.x, b.x) and np.array_equal(c.u, b.u)


def test_guard_and_errors():
    with pytest.raises(DivergenceError) as ei:
        simulate_sampled(lambda t, x, u: x * x, Ramp(0.01), [1.0], 2.0, guard=1e3)
    assert ei.value.signal == "x" and 0.9 < ei.value.t < 1.05  # finite escape at t = 1
    r = simulate_sampled(lambda t, x, u: x * x, Ramp(0.01), [1.0], 2.0, guard=1e3, stop_on_divergence=False)
    assert r.diverged_at == pytest.approx(ei.value.t) and np.all(np.abs(r.x) <= 1e3)
    with pytest.raises(DivergenceError) as ei:
        simulate_sampled(lambda t, x, u: -x, Ramp(0.01), [np.nan], 1.0)
    assert ei.value.signal == "x" and ei.value.t == 0.0
    with pytest.raises(TimingError):
        simulate_sampled(lambda t, x, u: -x, Ramp(0.0), [1.0], 1.0)
    with pytest.raises(TimingError):
        simulate_sampled(lambda t, x, u: -x, Ramp(0.01), [1.0], 1.0, substeps=0)
    with pytest.raises(TimingError):
        simulate_sampled(lambda t, x, u: -x, Ramp(0.01), [1.0], 0.0)
    with pytest.raises(ShapeError):
        simulate_sampled(lambda t, x, u: np.zeros(2), Ramp(0.01), [1.0], 1.0)
