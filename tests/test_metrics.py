"""§7.4.1 indexes on signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arc_pin.errors import NonFiniteError, ShapeError
from arc_pin.metrics import TABLE_7_1_KEYS, tracking_indexes
from arc_pin.simulation import Result

DT = 1e-3
T = np.arange(10001) * DT  # 10 s at 1 ms, K = 10000 increments as in the text


def test_sinusoidal_errors_give_known_norms():
    A, B, w = 0.02, 0.01, 2 * math.pi  # 1 Hz: whole periods in [0, 10] and in the last 3 s
    e = np.column_stack([A * np.sin(w * T), B * np.cos(w * T)])
    m = tracking_indexes((T, e, np.ones_like(e)))
    assert m["L2e"] == pytest.approx(math.sqrt((A * A + B * B) / 2), rel=1e-6)
    np.testing.assert_allclose(m["L2e_joint"], [A / math.sqrt(2), B / math.sqrt(2)], rtol=1e-6)
    assert m["eM"] == pytest.approx(A + B, rel=1e-12)  # peaks at t = 0.25 s, 0 s are on the grid
    assert m["eF"] == pytest.approx(A + B, rel=1e-12)
    # (1/3) ∫ over 3 whole periods of |A sin| = 2A/π
    assert m["Lef"] == pytest.approx(2 * (A + B) / math.pi, rel=1e-5)
    assert m["window"] == 3.0 and m["T_f"] == pytest.approx(10.0)


def test_final_window_excludes_the_transient():
    e = np.zeros((T.size, 2))
    e[T < 6.99, 0] = 0.5  # a transient that ends before the last 3 s
    e[T > 9.0, 1] = 0.01  # final error on joint 2
    m = tracking_indexes((T, e, np.ones((T.size, 2))))
    assert m["eM"] == pytest.approx(0.51)
    assert m["eF"] == pytest.approx(0.01)
    np.testing.assert_allclose(m["eF_joint"], [0.0, 0.01])
    assert m["Lef"] == pytest.approx(0.01 * 1.0 / 3.0, rel=2e-3)  # 1 s of 0.01 in a 3 s window


def test_constant_torque_has_no_chattering():
    u = np.column_stack([np.full(T.size, -30.0), np.full(T.size, 6.0)])
    m = tracking_indexes((T, np.zeros_like(u), u))
    assert m["Lu"] == pytest.approx([30.0, 6.0]) and m["Lu1"] == pytest.approx(30.0)
    assert m["Lu2"] == pytest.approx(6.0)
    assert m["Ldu"] == [0.0, 0.0] and m["cu"] == 0.0


def test_square_waves_give_computable_increments():
    a = 3.0
    fast = a * (-1.0) ** np.arange(T.size)  # switches at every sample
    slow = np.where((np.arange(T.size) // 100) % 2 == 0, 2.0, -2.0)  # switches every 100 samples
    u = np.column_stack([fast, slow])
    m = tracking_indexes((T, np.zeros_like(u), u))
    assert m["n_increments"] == 10000
    assert m["Ldu"][0] == pytest.approx(2 * a)  # 10000 jumps of 2a over 10000 increments
    # samples 0..10000 fall in 101 blocks of 100: 100 jumps of 4 N·m
    assert m["Ldu"][1] == pytest.approx(100 * 4.0 / 10000)
    assert m["Lu"] == pytest.approx([a, 2.0])
    assert m["cu"] == pytest.approx(2.0 + 100 * 4.0 / 10000 / 2.0)


def test_torque_integral_is_exact_for_zoh():
    # u_k held on [t_k, t_k+1): a ramp of steps; the last sample is not applied
    u = np.arange(T.size, dtype=float)[:, None]
    m = tracking_indexes((T, np.zeros_like(u), u))
    assert m["Lu1"] == pytest.approx(np.arange(10000).sum() * DT / 10.0)


def test_result_and_mapping_inputs_agree_and_measured_option():
    rng = np.random.default_rng(0)
    n = 2001
    t = np.arange(n) * DT
    q, qd, u = rng.normal(size=(n, 2)), rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    qm = q + 1e-3
    z = np.zeros((n, 2))
    res = Result(t=t, q=q, dq=z, q_meas=qm, dq_meas=z, qd=qd, dqd=z, u=u, theta_hat=np.zeros((n, 0)))
    a = tracking_indexes(res)
    b = tracking_indexes({"t": t, "q": q, "qd": qd, "u": u})
    c = tracking_indexes({"t": t, "e": q - qd, "u": u})
    for k in TABLE_7_1_KEYS:
        assert a[k] == pytest.approx(b[k]) and a[k] == pytest.approx(c[k])
    d = tracking_indexes(res, measured=True)
    assert d["eM"] == pytest.approx(tracking_indexes((t, qm - qd, u))["eM"])
    # a short run: the window shrinks to the run length
    assert tracking_indexes(res, t_final_window=3.0)["window"] == pytest.approx(2.0)


@pytest.mark.parametrize(
    "bad, err",
    [
        ((T[:5], np.zeros((4, 2)), np.zeros((5, 2))), ShapeError),
        ((T[:3], np.zeros((3, 2)), np.full((3, 2), np.nan)), NonFiniteError),
        ((T[:1], np.zeros((1, 2)), np.zeros((1, 2))), ShapeError),
        ((T[:3][::-1], np.zeros((3, 2)), np.zeros((3, 2))), ShapeError),
        ({"t": T[:3], "u": np.zeros((3, 2))}, ShapeError),
        ("a string", ShapeError),
    ],
)
def test_bad_inputs(bad, err):
    with pytest.raises(err):
        tracking_indexes(bad)
