"""Result: save/load round trip (.npz + JSON, no pickle) and refusal of bad files."""

from __future__ import annotations

import json
import os
import signal
import time
import tracemalloc
import zipfile

import numpy as np
import pytest

from arc_pin.errors import ResultFileError, ShapeError
from arc_pin.simulation import Result, simulate
from arc_pin.trajectories import chapter7_trajectory


@pytest.fixture
def result(two_link, pd_controller):
    model = two_link()
    return simulate(model, pd_controller(model, chapter7_trajectory()), 0.05)


def _npz(tmp_path, name):
    """The archive the record ``name.json`` names."""
    return tmp_path / json.loads((tmp_path / f"{name}.json").read_text())["npz"]


def test_round_trip(result, tmp_path):
    path = result.save(tmp_path / "run")
    assert path.name == "run.json"
    back = Result.load(tmp_path / "run.npz")  # either suffix, or none, names the pair
    for name in ("t", "q", "dq", "q_meas", "dq_meas", "qd", "dqd", "u", "theta_hat", "u_cmd"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert set(back.internal) == set(result.internal)
    for k, v in result.internal.items():
        np.testing.assert_array_equal(back.internal[k], v)
    assert back.meta["control_dt"] == result.meta["control_dt"]
    assert back.meta["sensor"] == result.meta["sensor"]
    # the archive needs no pickle
    with np.load(_npz(tmp_path, "run"), allow_pickle=False) as z:
        assert "q" in z.files
    assert not list(tmp_path.glob("*.tmp"))  # atomic writes leave no temporary files
    np.testing.assert_array_equal(back.e, result.q - result.qd)
    result.save(tmp_path / "run")  # a re-save retires the previous archive
    assert [p.name for p in tmp_path.glob("run*.npz")] == [_npz(tmp_path, "run").name]


def test_refuses_missing_and_corrupt_files(result, tmp_path):
    with pytest.raises(ResultFileError, match="does not exist"):
        Result.load(tmp_path / "nothing")
    result.save(tmp_path / "a")
    _npz(tmp_path, "a").write_bytes(b"this is not a zip archive")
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
    np.savez(_npz(tmp_path, "e"), **{"t": np.array([{"x": 1}], dtype=object)})
    with pytest.raises(ResultFileError, match="object"):
        Result.load(tmp_path / "e")


def _edit_record(tmp_path, name, **changes):
    side = json.loads((tmp_path / f"{name}.json").read_text())
    side.update(changes)
    (tmp_path / f"{name}.json").write_text(json.dumps(side))


def _small(n=50, p=3):
    rng = np.random.default_rng(0)
    z = rng.standard_normal((n, 2))
    t = np.arange(n) * 1e-3
    return Result(t=t, q=z, dq=z, q_meas=z, dq_meas=z, qd=z, dqd=z, u=z, theta_hat=np.ones((n, p)))


@pytest.mark.parametrize(
    ("case", "match"),
    [
        ("meta_string", "'meta' must be a JSON object"),
        ("arrays_list", "'arrays' must map names to shapes"),
        ("pair_two_elements", "not one pair"),
        ("npy_renamed", "could not read"),
        ("deflate", "could not read"),
        ("pair_mismatch", "not one pair"),
        ("npz_outside", "same folder"),
        ("string_array", "wrong kind"),
    ],
)
def test_every_corrupt_file_is_a_result_file_error(tmp_path, case, match):
    r = _small()
    r.save(tmp_path / "r")
    npz = _npz(tmp_path, "r")
    if case == "meta_string":
        _edit_record(tmp_path, "r", meta="x")
    elif case == "arrays_list":
        _edit_record(tmp_path, "r", arrays=[1, 2])
    elif case == "pair_two_elements":
        arrays = dict(np.load(npz))
        arrays["__pair__"] = np.array([1, 2])
        np.savez(npz, **arrays)
        _edit_record(tmp_path, "r", arrays={})
    elif case == "npy_renamed":
        np.save(tmp_path / "x.npy", r.q)
        (tmp_path / "x.npy").replace(npz)
    elif case == "deflate":  # flip bytes inside the compressed stream of the largest member
        data = bytearray(npz.read_bytes())
        with zipfile.ZipFile(npz) as zf:
            info = max(zf.infolist(), key=lambda i: i.compress_size)
        start = info.header_offset + 30 + len(info.filename.encode()) + 8
        data[start : start + 40] = bytes(40)
        npz.write_bytes(bytes(data))
    elif case == "pair_mismatch":
        _small(p=3).save(tmp_path / "other")
        _edit_record(tmp_path, "r", npz=_npz(tmp_path, "other").name)
    elif case == "npz_outside":
        _edit_record(tmp_path, "r", npz="../elsewhere.npz")
    elif case == "string_array":
        arrays = dict(np.load(npz))
        arrays["t"] = np.array(["a"] * 50)
        np.savez(npz, **arrays)
    with pytest.raises(ResultFileError, match=match):
        Result.load(tmp_path / "r")


def _add_member(npz, name, shape, n_bytes):
    """Rewrite ``npz`` with one more member: a header declaring ``shape`` (f8), then ``n_bytes`` zeros."""
    arrays = dict(np.load(npz))
    with zipfile.ZipFile(npz, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, v in arrays.items():
            with zf.open(k + ".npy", "w") as f:
                np.lib.format.write_array(f, v)
        with zf.open(name + ".npy", "w", force_zip64=True) as f:  # written in chunks: never in memory
            np.lib.format.write_array_header_1_0(f, {"descr": "<f8", "fortran_order": False, "shape": shape})
            chunk = bytes(1 << 24)
            for _ in range(n_bytes // len(chunk)):
                f.write(chunk)
            f.write(bytes(n_bytes % len(chunk)))


def test_a_huge_declared_array_is_refused_before_it_is_decompressed(tmp_path):
    """A 160 kB archive holding a 160 MB array, against a 100 MB bound (the default is 1 GiB): refused
    from its header with a peak of a few MB; a header declaring more than the member stores is refused too."""
    _small().save(tmp_path / "r")
    npz = _npz(tmp_path, "r")
    _add_member(npz, "internal__big", (50, 400_000), 160_000_000)
    assert npz.stat().st_size < 400_000
    tracemalloc.start()
    with pytest.raises(ResultFileError, match="above the bound of 95.4 MiB"):
        Result.load(tmp_path / "r", max_bytes=100_000_000)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 5_000_000
    _small().save(tmp_path / "s")
    _add_member(_npz(tmp_path, "s"), "internal__big", (50, 200_000_000), 1000)  # claims 80 GB
    with pytest.raises(ResultFileError, match="but the archive stores 1000 bytes"):
        Result.load(tmp_path / "s")


def test_a_failed_save_keeps_the_previous_pair(tmp_path):
    good = _small()
    good.save(tmp_path / "r")
    bad = _small()
    bad.meta = {"robot": object()}
    with pytest.raises(ResultFileError, match="JSON-serializable"):
        bad.save(tmp_path / "r")
    np.testing.assert_array_equal(Result.load(tmp_path / "r").q, good.q)
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")) == sorted(
        ["r.json", _npz(tmp_path, "r").name]
    )


def test_files_of_the_previous_format_still_load(tmp_path):
    """Version 1: ``<path>.npz`` beside ``<path>.json`` (written here as that format did)."""
    r = _small()
    arrays = {k: getattr(r, k) for k in ("t", "q", "dq", "q_meas", "dq_meas", "qd", "dqd", "u", "theta_hat")}
    np.savez_compressed(tmp_path / "old.npz", **arrays, __pair__=np.array(12345, dtype=np.int64))
    side = {
        "format": "arc_pin.Result",
        "version": 1,
        "pair": 12345,
        "meta": {"a": 1},
        "arrays": {k: list(v.shape) for k, v in arrays.items()},
    }
    (tmp_path / "old.json").write_text(json.dumps(side))
    back = Result.load(tmp_path / "old")
    np.testing.assert_array_equal(back.theta_hat, r.theta_hat)
    r.save(tmp_path / "old")  # re-saved in the new format: the old archive is retired
    assert not (tmp_path / "old.npz").exists() and Result.load(tmp_path / "old").meta == {}


def _save_forever(base, results):
    """Child process: save the results in turn until killed."""
    i = 0
    while True:
        results[i % len(results)].save(base)
        i += 1


def test_sigkill_at_random_instants_never_loses_the_pair(tmp_path):
    """Kill a saving process at 40 seeded random instants: the old or the new pair always loads.

    The child saves three different results in turn (~2 MB each, a few ms per save) until SIGKILLed;
    after each kill the pair must load and equal one of them; the next save cleans the debris.
    """
    rng = np.random.default_rng(7)
    results = [_small(n=20_000, p=3 + k) for k in range(3)]
    for k, r in enumerate(results):
        r.meta = {"which": k}
    base = tmp_path / "r"
    results[0].save(base)
    debris = 0
    for _ in range(40):
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child never returns
            try:
                _save_forever(base, results)
            finally:
                os._exit(1)
        time.sleep(float(rng.uniform(0.0, 0.05)))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        debris += any(p.name.endswith(".tmp") for p in tmp_path.iterdir())
        back = Result.load(base)
        k = back.meta["which"]
        np.testing.assert_array_equal(back.theta_hat, results[k].theta_hat)
    results[0].save(base)
    left = sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock"))
    assert left == sorted(["r.json", _npz(tmp_path, "r").name])  # stale temporaries cleaned
    assert debris > 0  # some kills did land in the middle of a save


def test_concurrent_writers_leave_one_consistent_pair(tmp_path):
    results = [_small(n=5000, p=2 + k) for k in range(2)]
    pids = []
    for k in range(2):
        pid = os.fork()
        if pid == 0:  # pragma: no cover
            try:
                for _ in range(15):
                    results[k].save(tmp_path / "r")
            finally:
                os._exit(0)
        pids.append(pid)
    for pid in pids:
        assert os.waitpid(pid, 0)[1] == 0
    back = Result.load(tmp_path / "r")
    assert back.theta_hat.shape[1] in (2, 3)
    assert len(list(tmp_path.glob("r.*.npz"))) == 1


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
    (tmp_path / "a.json").write_text((tmp_path / "a.json").read_text().replace('"pair": ', '"pair": 1'))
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
