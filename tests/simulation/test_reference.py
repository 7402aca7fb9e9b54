"""``arc_pin.simulate`` on a Robot gives the arrays it gave before the one-loop rewrite (issue 9).

The reference (``data/simulate_reference.npz``) was computed once from the code before the
rewrite by ``data/make_reference.py``: three 0.2–0.3 s runs of chapter-7 presets on the SCARA with
friction, a time- and state-dependent disturbance, RK4 sub-steps, a noisy sensor, smoothed Coulomb
friction and torque saturation. Every recorded array must agree to 1e-12 (relative to its scale).
The ``asmc_sensor`` case was rewritten on purpose when the law's friction model changed (the
actual-state friction at q̇_r, issue 8; see ``make_reference.py``).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_DATA = Path(__file__).with_name("data")
_spec = importlib.util.spec_from_file_location("make_reference", _DATA / "make_reference.py")
assert _spec is not None and _spec.loader is not None
make_reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_reference)


@pytest.mark.parametrize("case", make_reference.CASES)
def test_simulate_matches_the_stored_reference(case):
    with np.load(_DATA / "simulate_reference.npz", allow_pickle=False) as ref:
        expected = {k.split("/", 1)[1]: ref[k] for k in ref.files if k.startswith(case + "/")}
    got = make_reference.arrays(case)
    assert sorted(got) == sorted(expected)
    for name, want in expected.items():
        scale = max(1.0, float(np.abs(want).max(initial=0.0)))
        np.testing.assert_allclose(got[name], want, rtol=0, atol=1e-12 * scale, err_msg=f"{case}: {name}")
