import json
import os

import numpy as np
import pytest

from arc_pin.io import read_npz, write_json, write_npz


def test_json_roundtrip_converts_numpy_and_nonfinite(tmp_path):
    p = write_json(tmp_path / "sub" / "a.json", {"x": np.arange(3), "y": np.float64(2.5), "n": float("nan")})
    data = json.loads(p.read_text())
    assert data == {"x": [0, 1, 2], "y": 2.5, "n": None}


def test_npz_roundtrip_and_no_temp_left(tmp_path):
    arrays = {"t": np.linspace(0, 1, 11), "q": np.ones((11, 2))}
    p = write_npz(tmp_path / "r.npz", arrays)
    back = read_npz(p)
    assert set(back) == {"t", "q"}
    np.testing.assert_array_equal(back["q"], arrays["q"])
    assert os.listdir(tmp_path) == ["r.npz"]


def test_npz_refuses_object_arrays(tmp_path):
    with pytest.raises(TypeError, match="no pickle"):
        write_npz(tmp_path / "bad.npz", {"o": np.array([{"a": 1}], dtype=object)})
    assert not (tmp_path / "bad.npz").exists()


def test_failed_write_keeps_previous_file(tmp_path):
    p = write_json(tmp_path / "keep.json", {"v": 1})

    class Boom:
        pass

    with pytest.raises(TypeError):
        write_json(p, {"v": Boom()})
    assert json.loads(p.read_text()) == {"v": 1}
    assert os.listdir(tmp_path) == ["keep.json"]
