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
