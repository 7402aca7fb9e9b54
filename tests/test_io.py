import json
import os

import numpy as np
import pytest

from arc_pin.errors import ResultFileError
from arc_pin.io import atomic_path, read_npz, write_json, write_npz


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
    with pytest.raises(ResultFileError, match="never pickles"):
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


def test_written_files_get_umask_permissions(tmp_path):
    mask = os.umask(0o022)
    try:
        p = write_json(tmp_path / "perm.json", {"a": 1})
    finally:
        os.umask(mask)
    assert (p.stat().st_mode & 0o777) == 0o644


def test_atomic_path_removes_temp_on_error(tmp_path):
    with pytest.raises(RuntimeError):
        with atomic_path(tmp_path / "fig.png") as tmp:
            tmp.write_bytes(b"partial")
            raise RuntimeError("writer failed")
    assert os.listdir(tmp_path) == []
