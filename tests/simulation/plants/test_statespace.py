"""The state-space plant ẋ = f(t, x, u): protocol, reset, saturation, one RK4 step, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.errors import NonFiniteError, ShapeError
from arc_pin.protocols import Plant
from arc_pin.simulation.plants.statespace import StateSpacePlant


def _oscillator(t, x, u):
    return np.array([x[1], -x[0] + u[0]])


def test_protocol_reset_measure_state():
    p = StateSpacePlant(_oscillator, 2, x0=[1.0, 0.0])
    assert isinstance(p, Plant) and p.nu == 1
    p.reset(0.5, None)
    np.testing.assert_array_equal(p.state, [1.0, 0.0])
    y = p.measure()
    assert y.dq is None and y.force is None
    y.q[0] = 99.0  # a copy: the plant is not changed through its measurement
    np.testing.assert_array_equal(p.state, [1.0, 0.0])
    p.reset(0.0, [0.0, 2.0])
    np.testing.assert_array_equal(p.measure().q, [0.0, 2.0])


def test_step_holds_the_input_and_matches_the_exact_solution():
    """x'' = -x + u with u held: x(t) = u + (x0 - u) cos t; RK4 with h = 1e-2 to 1e-9."""
    p = StateSpacePlant(_oscillator, 2)
    p.reset(0.0, [1.0, 0.0])
    u = np.array([0.3])
    for k in range(100):
        p.step(k * 1e-2, u, 1e-2)
    assert p.time == pytest.approx(1.0)
    np.testing.assert_allclose(p.state, [0.3 + 0.7 * np.cos(1.0), -0.7 * np.sin(1.0)], atol=1e-9)


def test_saturation():
    p = StateSpacePlant(_oscillator, 2, limit=0.5)
    np.testing.assert_array_equal(p.saturate(np.array([2.0])), [0.5])
    u = np.array([0.2])
    assert StateSpacePlant(_oscillator, 2).saturate(u) is u


def test_bad_input_is_named():
    with pytest.raises(ShapeError):
        StateSpacePlant(_oscillator, 0)
    with pytest.raises(ShapeError):
        StateSpacePlant("f", 2)
    p = StateSpacePlant(_oscillator, 2)
    with pytest.raises(ShapeError):
        p.reset(0.0, [1.0, 2.0, 3.0])
    with pytest.raises(NonFiniteError):
        p.reset(0.0, [np.nan, 0.0])
    bad = StateSpacePlant(lambda t, x, u: np.zeros(3), 2)
    with pytest.raises(ShapeError, match=r"\(2,\)"):
        bad.step(0.0, np.zeros(1), 1e-3)
