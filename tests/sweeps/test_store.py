import csv
import json

import numpy as np
import pytest

from arc_pin.errors import ResultFileError
from arc_pin.sweeps.spec import RunSpec
from arc_pin.sweeps.store import Store, flat_row


def _summary(spec: RunSpec, e_m: float) -> dict:
    return {
        "key": spec.key(),
        "spec": spec.to_dict(),
        "status": "ok",
        "message": "",
        "eM": e_m,
        "eF": e_m / 2,
        "L2e": e_m / 3,
        "cu": 0.4,
    }


def test_round_trip_and_done(tmp_path):
    st = Store(tmp_path / "s")
    a, b = RunSpec(controller="DCARC", friction_scale=[0.5, 1.0]), RunSpec(controller="ASMC")
    arrays = {
        "t": np.linspace(0, 1, 5),
        "e": np.ones((5, 2)),
        "u": np.zeros((5, 2)),
        "theta_hat": np.ones((5, 1)),
    }
    st.write(a.key(), _summary(a, 0.1), arrays)
    assert st.done() == {a.key()}
    # a run whose arrays were published but not its record (killed in between) is not done;
    # rewriting it removes the orphan archive
    orphan = st.runs_dir / f"{b.key()}.0123456789abcdef.npz"
    np.savez(orphan, t=np.zeros(2))
    assert st.done() == {a.key()}
    st.write(b.key(), _summary(b, 0.2), {})
    assert st.done() == {a.key(), b.key()}
    assert not orphan.exists()
    back = st.arrays(a.key())
    assert set(back) == set(arrays) and np.array_equal(back["e"], arrays["e"])
    assert st.summary(a.key()) == _summary(a, 0.1)  # the record's pair bookkeeping is not in it
    (npz,) = st.runs_dir.glob(f"{a.key()}.*.npz")
    with np.load(npz, allow_pickle=False) as z:  # no object arrays
        assert z["u"].dtype == float
    assert not list(st.runs_dir.glob(".*.tmp"))  # no temporary file left


def test_clean_removes_dead_writers_temporaries_only(tmp_path):
    st = Store(tmp_path)
    a = RunSpec(controller="DCARC")
    st.write(a.key(), _summary(a, 0.1), {"t": np.zeros(3)})
    dead = [
        st.runs_dir / f".{a.key()}.00112233aabbccdd.npz.tmp",
        st.runs_dir / f".{a.key()}.00112233aabbccdd.json.tmp",
    ]
    for p in dead:
        p.write_bytes(b"partial")
    assert st.clean() == 2
    assert not any(p.exists() for p in dead)
    assert np.array_equal(st.arrays(a.key())["t"], np.zeros(3))  # the stored pair is untouched
    assert st.clean() == 0


def test_damaged_pair_is_a_result_file_error(tmp_path):
    st = Store(tmp_path)
    a = RunSpec(controller="DCARC")
    st.write(a.key(), _summary(a, 0.1), {"t": np.zeros(3)})
    (npz,) = st.runs_dir.glob(f"{a.key()}.*.npz")
    npz.write_bytes(b"not a zip")
    with pytest.raises(ResultFileError):
        st.arrays(a.key())


def test_table_has_one_row_per_run(tmp_path):
    st = Store(tmp_path)
    specs = [RunSpec(controller=c, payload_kg=m) for c in ("DCARC", "ASMC") for m in (0.5, 1.5)]
    for i, s in enumerate(specs):
        st.write(s.key(), _summary(s, 0.01 * (i + 1)), {})
    path = st.write_table(st.summaries())
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    assert {(r["controller"], float(r["payload_kg"])) for r in rows} == {
        (s.controller, s.payload_kg) for s in specs
    }
    by_key = {r["key"]: r for r in rows}
    assert float(by_key[specs[2].key()]["eM"]) == 0.03
    assert json.loads(by_key[specs[0].key()]["gains"]) == {}
    assert flat_row(_summary(specs[0], 1.0))["friction_scale"] == 1.0


def test_plots_written(tmp_path):
    st = Store(tmp_path)
    ok = [
        _summary(RunSpec(controller=c, payload_kg=m), m / 10)
        for c in ("DCARC", "ASMC")
        for m in (0.5, 1.0, 1.5)
    ]
    paths = st.plot(ok, ["payload_kg", "controller"])
    assert [p.name for p in paths] == ["distributions.png", "against_payload_kg.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    assert st.plot([{**ok[0], "status": "error"}]) == []
