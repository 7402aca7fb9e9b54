import numpy as np
import pytest

from arc_pin.errors import ArcPinError, SweepSpecError
from arc_pin.sweeps.spec import RunSpec, SweepSpec, load_spec


def test_key_is_the_hash_of_the_canonical_json():
    a = RunSpec(controller="DCARC", gains={"Gamma": 10.0, "K_sigma": [1.0, 2.0]})
    b = RunSpec(controller="DCARC", gains={"K_sigma": [1.0, 2.0], "Gamma": 10.0})
    assert a.key() == b.key()  # table order does not matter
    assert len(a.key()) == 16 and int(a.key(), 16) >= 0
    assert RunSpec.from_dict(a.to_dict()).key() == a.key()
    assert RunSpec(controller="ASMC").key() != RunSpec(controller="DCARC").key()
    assert RunSpec(payload_kg=1.0).key() != RunSpec(payload_kg=1.0000001).key()
    # numpy values are stored as plain numbers: the same run has the same key
    assert RunSpec(friction_scale=np.array([0.5, 1.5])).key() == RunSpec(friction_scale=[0.5, 1.5]).key()


def test_grid_times_samples_and_seeded_draws():
    spec = SweepSpec(
        grid={"controller": ["DCARC", "ASMC", "SLAC"]},
        random={
            "friction_scale": {"uniform": [0.5, 1.5], "per_joint": 2},
            "cutoff_hz": {"uniform": [50, 250]},
        },
        samples=4,
        seed=7,
    )
    runs = spec.runs()
    assert len(runs) == 12 and len({r.key() for r in runs}) == 12
    assert [r.controller for r in runs[:3]] == ["DCARC", "ASMC", "SLAC"]
    for r in runs:
        assert len(r.friction_scale) == 2 and all(0.5 <= v <= 1.5 for v in r.friction_scale)
        assert 50 <= r.cutoff_hz <= 250
    # one draw per sample, shared by the grid points of that sample; samples get their own run seed
    assert runs[0].cutoff_hz == runs[2].cutoff_hz != runs[3].cutoff_hz
    assert [r.seed for r in runs[::3]] == [0, 1, 2, 3]
    # reproducible, and growing the sweep keeps the first runs
    assert [r.key() for r in spec.runs()] == [r.key() for r in runs]
    more = SweepSpec(grid=spec.grid, random=spec.random, samples=6, seed=7).runs()
    assert [r.key() for r in more[:12]] == [r.key() for r in runs]
    other = SweepSpec(grid=spec.grid, random=spec.random, samples=4, seed=8).runs()
    assert other[0].cutoff_hz != runs[0].cutoff_hz


def test_choice_and_loguniform():
    runs = SweepSpec(
        random={"controller": ["ASMC", "DCARC"], "payload_kg": {"loguniform": [0.1, 10.0]}}, samples=50
    ).runs()
    assert {r.controller for r in runs} == {"ASMC", "DCARC"}
    assert all(0.1 <= r.payload_kg <= 10.0 for r in runs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"grid": {"contoller": ["DCARC"]}},
        {"grid": {"controller": []}},
        {"grid": {"payload_kg": [1.0]}, "random": {"payload_kg": {"uniform": [0, 1]}}},
        {"samples": 0},
    ],
)
def test_bad_sweeps_are_named_errors(kwargs):
    with pytest.raises(SweepSpecError):
        SweepSpec(**kwargs)


@pytest.mark.parametrize(
    "fields",
    [
        {"setup": "nope"},
        {"t_final": -1.0},
        {"friction_scale": -0.5},
        {"seed": 1.5},
        {"payload_kg": float("nan")},
    ],
)
def test_bad_runs_are_named_errors(fields):
    with pytest.raises(SweepSpecError):
        RunSpec(**fields)


def test_bad_law_is_an_error_at_expansion():
    spec = SweepSpec(random={"cutoff_hz": {"normal": [1, 2]}})
    with pytest.raises(SweepSpecError, match="uniform"):
        spec.runs()
    with pytest.raises(SweepSpecError, match=r"a <= b"):
        SweepSpec(random={"cutoff_hz": {"uniform": [2, 1]}}).runs()


def test_toml(tmp_path, tiny_spec):
    spec = load_spec(tiny_spec(3))
    assert spec.base == {"t_final": 0.2} and spec.samples == 3 and spec.seed == 3
    assert len(spec.runs()) == 6
    bad = tmp_path / "bad.toml"
    bad.write_text("t_final = [")
    with pytest.raises(SweepSpecError, match="not valid TOML"):
        load_spec(bad)
    with pytest.raises(SweepSpecError, match="does not exist"):
        load_spec(tmp_path / "missing.toml")
    bad.write_text("speed = 3\n")
    with pytest.raises(SweepSpecError, match="unknown sweep keys"):
        load_spec(bad)
    assert issubclass(SweepSpecError, ArcPinError)
