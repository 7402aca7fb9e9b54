import math

import numpy as np
import pytest

from arc_pin.errors import SweepSpecError
from arc_pin.experiments import table_7_1 as T
from arc_pin.sweeps.monte_carlo import ENCODER_NOISE_RAD, reproduce, spec, summarize


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval, written from its formula (Wilson 1927)."""
    p = k / n
    mid = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return mid - half, mid + half


def _plant(seed: int, scale: float, payload: float, status: str = "ok") -> list[dict]:
    """Ten summaries of one plant whose indexes are the paper's Table 7.1 times ``scale`` (DCARC's eF)."""
    runs = []
    for name, paper in T.PAPER.items():
        ix = dict(zip(T.KEYS, paper, strict=True))
        if name == "DCARC":
            ix["eF"] *= scale
        runs.append(
            {
                "key": f"{seed}-{name}",
                "status": status if name == "ASMC" else "ok",
                "spec": {"controller": name, "seed": seed, "payload_kg": payload},
                **ix,
                "payload_final": payload + 0.1,
                "K_final": (1.1 * T.FIXED_GAINS[name][1]).tolist() if name in T.FIXED_GAINS else None,
            }
        )
    return runs


def test_claim_fractions_and_wilson_intervals():
    # DCARC's eF vs DCRC(I)'s: paper ratio 0.0227/0.0134 = 1.69 >= 1.5 holds; scaled by 1.3 it fails
    summaries = [s for i in range(7) for s in _plant(i, 1.0 if i < 5 else 1.3, 0.7 + 0.1 * i)]
    summaries += _plant(7, 1.0, 1.0, status="diverged")  # left out of the fractions
    data = summarize(summaries)
    assert (data["plants_ok"], data["plants_failed"]) == (7, 1)
    claims = {c["claim"]: c for c in data["claims"]}
    first = claims[next(c for c in claims if c.startswith("(a) adaptation reduces") and "DCARC vs" in c)]
    assert (first["holds"], first["plants"]) == (5, 7) and first["fraction"] == 5 / 7
    assert (first["ci_low"], first["ci_high"]) == pytest.approx(_wilson(5, 7), rel=1e-9)
    payload = claims[next(c for c in claims if "payload estimates" in c)]
    assert payload["holds"] == 7 and payload["ci_high"] == pytest.approx(1.0) and payload["ci_low"] < 1
    eF = data["indexes"]["DCARC"]["eF"]
    values = [0.0134] * 5 + [0.0134 * 1.3] * 2 + [0.0134]  # the diverged plant's DCARC run counts
    assert eF["median"] == pytest.approx(np.median(values))
    assert (eF["p05"], eF["p95"]) == pytest.approx(tuple(np.percentile(values, [5, 95])))
    assert eF["paper"] == 0.0134 and data["indexes"]["ASMC"]["eM"]["runs"] == 7


def test_the_plants_of_the_sweep():
    runs = spec(3, t_final=10.0, seed=0).runs()
    assert len(runs) == 30 and len({r.key() for r in runs}) == 30
    for r in runs:
        assert all(0.5 <= f <= 1.5 for f in r.friction_scale) and len(r.friction_scale) == 2
        assert 50.0 <= r.cutoff_hz <= 250.0 and 0.5 <= r.payload_kg <= 1.5
        assert r.position_noise_std == ENCODER_NOISE_RAD and r.t_final == 10.0
    plant0 = {(tuple(r.friction_scale), r.cutoff_hz, r.payload_kg, r.seed) for r in runs[:10]}
    assert len(plant0) == 1  # the ten controllers share plant 0
    assert runs[10].payload_kg != runs[0].payload_kg


def test_bad_count(tmp_path):
    with pytest.raises(SweepSpecError, match="monte-carlo"):
        reproduce(0, tmp_path)
