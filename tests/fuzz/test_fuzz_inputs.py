"""Fuzzing the run-time inputs: ``ARCController.step``, ``simulate`` and ``Result.load``.

Each generated input gives a finite answer or an :class:`~arc_pin.errors.ArcPinError`, never a NaN
torque and never another exception. Bounded (``max_examples``), derandomized, no deadline.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arc_pin import load_robot
from arc_pin.control import make_controller
from arc_pin.errors import ArcPinError, ResultFileError
from arc_pin.simulation import Result, simulate
from arc_pin.trajectories import chapter7_trajectory

SETTINGS = settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
VALUE = st.one_of(
    st.floats(-5.0, 5.0),
    st.sampled_from([0.0, 1e200, -1e200, 1e-300, float("nan"), float("inf"), -float("inf")]),
)


def vectors(n_choices=(2, 2, 2, 1, 3, 0)):
    """A vector of (usually) the right length 2, sometimes another length, a scalar or a string."""
    return st.one_of(
        st.sampled_from(n_choices).flatmap(lambda n: st.lists(VALUE, min_size=n, max_size=n)),
        VALUE,
        st.just("q"),
        st.just(None),
    )


@pytest.fixture(scope="module")
def scara():
    return load_robot("ucb_nsk_scara")


@pytest.fixture(scope="module")
def controller(scara):
    return make_controller("DCARC", scara, chapter7_trajectory(), force=True)


@SETTINGS
@given(t=VALUE, q=vectors(), dq=vectors(), k=st.integers(0, 3))
def test_step_gives_a_finite_torque_or_an_arc_pin_error(controller, t, q, dq, k):
    qd, dqd, _ = chapter7_trajectory()(0.0)
    controller.reset(0.0, qd, dqd)
    for j in range(k):  # a few good steps first: the state is not the initial one
        controller.step((j + 1) * controller.control_dt, qd, dqd)
    try:
        u = controller.step(t, q, dq)
    except ArcPinError:
        return
    assert np.shape(u) == (2,) and np.all(np.isfinite(u))


@SETTINGS
@given(
    t_final=st.one_of(
        st.sampled_from([0.0, 0.003, 0.01, -1.0, 1e-4, float("nan"), 1e9]), st.floats(-1, 0.02)
    ),
    control_dt=st.sampled_from([None, 1e-3, 5e-4, 0.0, -1e-3, float("nan"), 3e-3]),
    physics_dt=st.sampled_from([None, 1e-3, 5e-4, 3e-4, 0.0]),
    q0=vectors(),
    record_every=st.sampled_from([1, 2, 0, 7]),
    disturbance=st.sampled_from([None, (0.0, 1.0), (1.0,), (float("nan"), 0.0), (1e200, 1e200)]),
)
def test_simulate_gives_a_result_or_an_arc_pin_error(
    scara, controller, t_final, control_dt, physics_dt, q0, record_every, disturbance
):
    c = controller  # simulate resets it
    d = None if disturbance is None else np.array(disturbance)
    dist = None if d is None else (lambda t, q, dq: d)
    try:
        r = simulate(
            scara, c, t_final, control_dt=control_dt, physics_dt=physics_dt, q0=q0,
            record_every=record_every, disturbance=dist, progress=False,
        )  # fmt: skip
    except ArcPinError:
        return
    assert np.all(np.isfinite(r.u)) and np.all(np.isfinite(r.q)) and r.n_samples >= 1


def _json_values():
    return st.recursive(
        st.one_of(
            st.none(), st.booleans(), st.integers(-3, 10**20), st.floats(allow_nan=False), st.text(max_size=5)
        ),
        lambda inner: st.one_of(
            st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4), inner, max_size=3)
        ),
        max_leaves=6,
    )


@SETTINGS
@given(
    key=st.sampled_from(["format", "version", "pair", "npz", "arrays", "meta", "internal", "n_samples"]),
    value=_json_values(),
    flips=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255)), max_size=4),
    cut=st.one_of(st.none(), st.floats(0, 1)),
)
def test_result_load_gives_a_result_or_a_result_file_error(key, value, flips, cut):
    n = 30
    x = np.column_stack((np.sin(np.arange(n)), np.cos(np.arange(n))))
    r = Result(t=np.arange(n) * 1e-3, q=x, dq=x, q_meas=x, dq_meas=x, qd=x, dqd=x, u=x, theta_hat=x[:, :1])
    with tempfile.TemporaryDirectory() as folder:
        js = r.save(Path(folder) / "r")
        record = json.loads(js.read_text())
        if flips or cut is not None:  # damage the archive's bytes
            npz = Path(folder) / record["npz"]
            data = bytearray(npz.read_bytes())
            for where, byte in flips:
                data[int(where * (len(data) - 1))] = byte
            npz.write_bytes(bytes(data[: int(cut * len(data))] if cut is not None else data))
        else:  # or the record
            record[key] = value
            js.write_text(json.dumps(record))
        try:
            back = Result.load(js)
        except ResultFileError:
            return
        assert back.n_samples >= 0 and back.q.ndim == 2
