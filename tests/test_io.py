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


def test_a_rewritten_pair_leaves_only_the_new_archive_and_its_lock(tmp_path):
    """publish_pair twice, with a dead writer's temporary between: the old archive and the temporary go."""
    from arc_pin.io import publish_pair, read_pair

    publish_pair(tmp_path / "abc", {"x": np.zeros(3)}, {"a": 1})
    publish_pair(tmp_path / "abd", {"x": np.zeros(2)}, {"a": 0})  # a neighbour with a common prefix
    publish_pair(tmp_path / "abc", {"x": np.ones(3)}, {"a": 2})
    (tmp_path / ".abc.0123456789abcdef.npz.tmp").write_text("dead writer")
    publish_pair(tmp_path / "abc", {"x": np.ones(4)}, {"a": 3})
    names = sorted(p.name for p in tmp_path.iterdir())
    abc = [n for n in names if n.lstrip(".").startswith("abc")]
    assert len(abc) == 3 and ".abc.json.lock" in abc and "abc.json" in abc, names
    assert sum(n.startswith("abd.") and n.endswith(".npz") for n in names) == 1  # untouched
    arrays, record = read_pair(tmp_path / "abc")
    assert record["a"] == 3 and np.array_equal(arrays["x"], np.ones(4))
