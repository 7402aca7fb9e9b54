import os
import subprocess
import sys
from pathlib import Path

import pytest

#: a small sweep: 2 controllers x 2 seeded plants of 0.2 s SCARA runs
TINY = """
t_final = 0.2
samples = {samples}
seed = 3
[grid]
controller = ["DCARC", "NPID(I)"]
[random]
friction_scale = {{ uniform = [0.5, 1.5], per_joint = 2 }}
cutoff_hz = {{ uniform = [50.0, 250.0] }}
"""


@pytest.fixture
def tiny_spec(tmp_path):
    def make(samples: int = 2) -> Path:
        p = tmp_path / f"tiny{samples}.toml"
        p.write_text(TINY.format(samples=samples))
        return p

    return make


def run_python(code: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter without numba (no compilation in the child)."""
    env = dict(os.environ, ARC_PIN_NO_NUMBA="1")
    return subprocess.run(
        [sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, timeout=timeout
    )


#: the fields of a run summary that are timings, not a function of the run's spec
TIMES = ("wall_s", "sim_wall_s", "cpu_s")


def timeless(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMES}
