"""Result: save/load round trip (.npz + JSON, no pickle) and refusal of bad files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arc_pin.errors import ResultFileError, ShapeError
from arc_pin.simulation import Result, simulate
from arc_pin.trajectories import chapter7_trajectory


@pytest.fixture
def result(two_link, pd_controller):
    model = two_link()
    return simulate(model, pd_controller(model, chapter7_trajectory()), 0.05)


def test_round_trip(result, tmp_path):
    path = result.save(tmp_path / "run")
    assert path.name == "run.npz" and (tmp_path / "run.json").is_file()
    back = Result.load(tmp_path / "run.npz")
    for name in ("t", "q", "dq", "q_meas", "dq_meas", "qd", "dqd", "u", "theta_hat", "u_cmd"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert set(back.internal) == set(result.internal)
    for k, v in result.internal.items():
        np.testing.assert_array_equal(back.internal[k], v)
    assert back.meta["control_dt"] == result.meta["control_dt"]
    assert back.meta["sensor"] == result.meta["sensor"]
    # the archive needs no pickle
    with np.load(path, allow_pickle=False) as z:
        assert "q" in z.files
    assert not list(tmp_path.glob("*.tmp"))  # atomic writes leave no temporary files
    np.testing.assert_array_equal(back.e, result.q - result.qd)


def test_refuses_missing_and_corrupt_files(result, tmp_path):
    with pytest.raises(ResultFileError, match="does not exist"):
        Result.load(tmp_path / "nothing")
    result.save(tmp_path / "a")
    (tmp_path / "a.npz").write_bytes(b"this is not a zip archive")
    with pytest.raises(ResultFileError, match="could not read"):
        Result.load(tmp_path / "a")

    result.save(tmp_path / "b")
    (tmp_path / "b.json").write_text("{not json")
    with pytest.raises(ResultFileError, match="JSON"):
        Result.load(tmp_path / "b")

    result.save(tmp_path / "c")
    side = json.loads((tmp_path / "c.json").read_text())
    side["format"] = "something else"
    (tmp_path / "c.json").write_text(json.dumps(side))
    with pytest.raises(ResultFileError, match="format"):
        Result.load(tmp_path / "c")

    result.save(tmp_path / "d")
    side = json.loads((tmp_path / "d.json").read_text())
    side["arrays"]["q"] = [7, 2]
    (tmp_path / "d.json").write_text(json.dumps(side))
    with pytest.raises(ResultFileError, match="shape"):
        Result.load(tmp_path / "d")

    # an archive holding a pickled object array is refused (allow_pickle=False)
    result.save(tmp_path / "e")
    np.savez(tmp_path / "e.npz", **{"t": np.array([{"x": 1}], dtype=object)})
    with pytest.raises(ResultFileError):
        Result.load(tmp_path / "e")


def test_shapes_checked():
    n = 3
    z = np.zeros((n, 2))
    with pytest.raises(ShapeError, match=r"Result.u must have shape \(3, k\)"):
        Result(
            t=np.zeros(n),
            q=z,
            dq=z,
            q_meas=z,
            dq_meas=z,
            qd=z,
            dqd=z,
            u=np.zeros((4, 2)),
            theta_hat=np.zeros((n, 0)),
        )
    with pytest.raises(ShapeError, match="internal"):
        Result(
            t=np.zeros(n),
            q=z,
            dq=z,
            q_meas=z,
            dq_meas=z,
            qd=z,
            dqd=z,
            u=z,
            theta_hat=np.zeros((n, 0)),
            internal={"z": np.zeros(2)},
        )


def test_a_mixed_up_pair_is_refused(tmp_path):
    t = np.arange(3) * 1e-3
    z = np.zeros((3, 2))
    a = Result(t=t, q=z, dq=z, q_meas=z, dq_meas=z, qd=z, dqd=z, u=z, theta_hat=np.zeros((3, 0)))
    a.save(tmp_path / "a")
    a.save(tmp_path / "b")
    (tmp_path / "b.json").replace(tmp_path / "a.json")  # a.npz with the side-car of another save
    with pytest.raises(ResultFileError, match="not one pair"):
        Result.load(tmp_path / "a")


def _state_space_result(n=11, *, force=False, diverged=None):
    t = np.arange(n) * 0.1
    x = np.column_stack((np.cos(t), np.sin(t)))
    meta = {} if diverged is None else {"diverged_at": diverged, "diverged_signal": "x"}
    return Result(
        t=t,
        q=x,
        dq=np.zeros((n, 0)),
        q_meas=x,
        dq_meas=np.zeros((n, 0)),
        qd=np.full_like(x, np.nan),
        dqd=np.zeros((n, 0)),
        u=t[:, None],
        theta_hat=np.column_stack((t, 2 * t)),
        internal={"z": x - 1.0, "h": t[:, None] ** 2},
        meta=meta,
        force=np.column_stack((-t,)) if force else None,
    )


def test_state_space_views():
    r = _state_space_result()
    np.testing.assert_array_equal(r.x, r.q)  # no velocities: x is the state itself
    np.testing.assert_array_equal(r.z, r.internal["z"])
    assert sorted(r.signals) == ["h", "theta_hat", "z"]
    np.testing.assert_array_equal(r.signals["theta_hat"], r.theta_hat)
    assert r.diverged_at is None and r.diverged_signal is None
    arm = _state_space_result()
    arm.dq = arm.q.copy()
    np.testing.assert_array_equal(arm.x, np.hstack((arm.q, arm.q)))
    empty = _state_space_result()
    empty.internal = {}
    assert empty.z.shape == (11, 0)


def test_until_keeps_the_samples_up_to_a_time_and_the_divergence_only_before_it():
    r = _state_space_result(force=True, diverged=0.75)
    a = r.until(0.5)
    assert a.n_samples == 6 and a.t[-1] == pytest.approx(0.5)
    np.testing.assert_array_equal(a.force, r.force[:6])
    np.testing.assert_array_equal(a.internal["h"], r.internal["h"][:6])
    assert a.diverged_at is None  # the divergence at 0.75 s is after the window
    assert r.until(1.0).diverged_at == 0.75 and r.until(1.0).diverged_signal == "x"


def test_forces_round_trip_and_files_without_forces_still_load(tmp_path):
    r = _state_space_result(force=True, diverged=0.75)
    back = Result.load(r.save(tmp_path / "f"))
    np.testing.assert_array_equal(back.force, r.force)
    assert back.diverged_at == 0.75 and back.u_cmd is None
    plain = Result.load(_state_space_result().save(tmp_path / "g"))
    assert plain.force is None
    with pytest.raises(ShapeError):
        _state_space_result().__class__(**{**_state_space_result().__dict__, "force": np.zeros((3, 1))})
