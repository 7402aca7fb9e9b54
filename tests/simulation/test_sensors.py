"""Sensors: encoder quantization, differenced + first-order filtered velocity, seeded noise."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from arc_pin.errors import ShapeError, SimulationError, TimingError
from arc_pin.simulation import Sensor
from arc_pin.simulation.sensors import DEFAULT_CUTOFF_HZ, NSK_COUNTS_PER_REV

DT = 1e-3


def test_quantization_on_count_grid_within_half_a_count():
    rng = np.random.default_rng(0)
    s = Sensor(NSK_COUNTS_PER_REV)
    quantum = 2 * math.pi / NSK_COUNTS_PER_REV
    assert quantum == pytest.approx(4.09e-5, rel=1e-3)  # the text's 4.09e-5 rad
    s.reset(np.zeros(2), np.zeros(2), DT)
    for _ in range(200):
        q = rng.uniform(-4.0, 4.0, 2)
        qm, _ = s.measure(q, np.zeros(2))
        counts = qm / quantum
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-7)
        assert np.all(np.abs(qm - q) <= quantum / 2 * (1 + 1e-9))
    per_joint = Sensor([1000, 4000])
    qm, _ = per_joint.reset(np.array([0.0123, 0.0123]), np.zeros(2), DT)
    np.testing.assert_allclose(qm, [2 * math.pi / 1000 * 2, 2 * math.pi / 4000 * 8])


def test_ideal_sensor_passes_state_through():
    s = Sensor.ideal()
    assert s.is_ideal
    q, dq = np.array([0.123456789, -1.0]), np.array([0.5, 0.25])
    qm, dqm = s.reset(q, dq, DT)
    np.testing.assert_array_equal(qm, q)
    np.testing.assert_array_equal(dqm, dq)
    qm, dqm = s.measure(2 * q, 3 * dq)
    np.testing.assert_array_equal(qm, 2 * q)
    np.testing.assert_array_equal(dqm, 3 * dq)


@pytest.mark.parametrize("fc", [DEFAULT_CUTOFF_HZ, 20.0])
def test_filter_dc_gain_and_step_time_constant(fc):
    """A position ramp (velocity step v0 at t = 0) through differencing + the first-order filter."""
    v0 = 0.7
    s = Sensor(None, cutoff_hz=fc)
    s.reset(np.zeros(1), np.zeros(1), DT)
    tau = 1.0 / (2 * math.pi * fc)
    out = []
    for k in range(1, 2001):
        _, dqm = s.measure(np.array([v0 * k * DT]), np.array([v0]))
        out.append(dqm[0])
    out = np.array(out)
    k = np.arange(1, 2001)
    # exact ZOH discretization of 1/(tau s + 1): y_k = v0 (1 - exp(-k dt / tau))
    np.testing.assert_allclose(out, v0 * (1 - np.exp(-k * DT / tau)), rtol=1e-9, atol=1e-12)
    assert out[-1] == pytest.approx(v0, rel=1e-9)  # DC gain 1
    # one time constant after the step: 1 - 1/e of the final value
    assert np.interp(tau, k * DT, out) == pytest.approx(v0 * (1 - math.exp(-1)), rel=0.05)


def test_raw_difference_without_filter_and_velocity_quantum():
    s = Sensor(NSK_COUNTS_PER_REV, cutoff_hz=None)
    s.reset(np.zeros(1), np.zeros(1), DT)
    quantum = 2 * math.pi / NSK_COUNTS_PER_REV
    _, dqm = s.measure(np.array([quantum * 1.2]), np.zeros(1))
    assert dqm[0] == pytest.approx(quantum / DT)  # one count in one sample: 0.041 rad/s


def test_seeded_noise_is_reproducible():
    def run(seed):
        s = Sensor(None, position_noise_std=1e-3, velocity_noise_std=0.01, seed=seed, differentiate=False)
        s.reset(np.zeros(2), np.zeros(2), DT)
        return np.array([np.concatenate(s.measure(np.zeros(2), np.zeros(2))) for _ in range(4000)])

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_allclose(a[:, :2].std(axis=0), 1e-3, rtol=0.05)
    np.testing.assert_allclose(a[:, 2:].std(axis=0), 0.01, rtol=0.05)
    # reset re-seeds: a second run on the same object repeats the first
    s = Sensor(None, position_noise_std=1e-3, seed=5)
    s.reset(np.zeros(1), np.zeros(1), DT)
    first = [s.measure(np.zeros(1), np.zeros(1))[0][0] for _ in range(5)]
    s.reset(np.zeros(1), np.zeros(1), DT)
    second = [s.measure(np.zeros(1), np.zeros(1))[0][0] for _ in range(5)]
    assert first == second


@pytest.mark.parametrize(("sq", "sv"), [(None, None), (2e-4, None), (None, 0.02), (2e-4, 0.02)])
def test_encoder_sample_is_the_documented_model_with_one_noise_draw_per_sample(sq, sv):
    """Quantized noisy position, filtered difference, velocity noise (the module's equations), with the
    noise of ``default_rng(seed)`` drawn sample by sample: n_q then n_v (the sensor draws blocks of
    rows, which must be the same stream), over more samples than one block."""
    counts, fc, n = 4096, 80.0, 3
    s = Sensor(counts, cutoff_hz=fc, position_noise_std=sq, velocity_noise_std=sv, seed=11)
    rng = np.random.default_rng(11)
    res, alpha = 2 * math.pi / counts, 1 - math.exp(-2 * math.pi * fc * DT)

    def draw():
        nq = rng.standard_normal(n) if sq is not None else np.zeros(n)
        nv = rng.standard_normal(n) if sv is not None else np.zeros(n)
        return (0.0 if sq is None else sq) * nq, (0.0 if sv is None else sv) * nv

    t = np.arange(700) * DT
    q = np.stack([np.sin(3 * t + j) for j in range(n)], axis=1)
    dq = np.stack([3 * np.cos(3 * t + j) for j in range(n)], axis=1)
    wq, wv = draw()
    qm_prev = np.rint((q[0] + wq) / res) * res
    v = dq[0].copy()
    got = s.reset(q[0], dq[0], DT)
    np.testing.assert_allclose(got[0], qm_prev, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[1], v + wv, rtol=0, atol=1e-12)
    for k in range(1, t.size):
        wq, wv = draw()
        qm = np.rint((q[k] + wq) / res) * res
        v = v + alpha * ((qm - qm_prev) / DT - v)
        qm_prev = qm
        got = s.measure(q[k], dq[k])
        np.testing.assert_allclose(got[0], qm, rtol=0, atol=1e-15)
        np.testing.assert_allclose(got[1], v + wv, rtol=1e-9, atol=1e-9)


def test_from_robot_metadata():
    robot = SimpleNamespace(metadata={"encoder_counts_per_rev": [153600, 153600]})
    s = Sensor.from_robot(robot, cutoff_hz=50.0)
    assert s.describe()["counts_per_rev"] == [153600.0, 153600.0] and s.cutoff_hz == 50.0
    assert Sensor.from_robot(SimpleNamespace()).counts_per_rev is None


def test_bad_sensor_settings():
    with pytest.raises(SimulationError):
        Sensor(100, cutoff_hz=-1.0)
    with pytest.raises(SimulationError):
        Sensor(-5).reset(np.zeros(2), np.zeros(2), DT)
    with pytest.raises(ShapeError, match=r"\(2,\)"):
        Sensor([100, 200, 300]).reset(np.zeros(2), np.zeros(2), DT)
    with pytest.raises(TimingError):
        Sensor(100).reset(np.zeros(2), np.zeros(2), 0.0)
    with pytest.raises(SimulationError, match="before"):
        Sensor(100).measure(np.zeros(2), np.zeros(2))
    with pytest.raises(ShapeError, match="nq == nv"):
        Sensor(100).reset(np.zeros(7), np.zeros(6), DT)


@pytest.mark.parametrize("bad", [0, -153600, float("nan"), [[1.0]], []])
def test_bad_encoder_resolution_is_refused_at_construction(bad):
    with pytest.raises(SimulationError, match="counts_per_rev"):
        Sensor(bad)
