import json
import os
import signal
import subprocess
import sys
import time

from arc_pin.sweeps import sweep

from .conftest import run_python

N_RUNS = 12  # 2 controllers x 6 plants of 0.2 s


def _stored(store) -> dict[str, bytes]:
    return {p.stem: p.read_bytes() for p in (store / "runs").glob("*.json")}


def test_sigkill_half_way_then_resume_loses_nothing_and_computes_nothing_twice(tmp_path, tiny_spec):
    spec, store = tiny_spec(6), tmp_path / "store"
    env = dict(os.environ, ARC_PIN_NO_NUMBA="1")
    cmd = [sys.executable, "-m", "arc_pin.cli", "sweep", str(spec), "--store", str(store), "--workers", "2"]
    child = subprocess.Popen(
        cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 240
    while len(_stored(store)) < 3 and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(child.pid, signal.SIGKILL)  # the sweep and its worker processes, mid-run
    child.wait()
    assert child.returncode == -signal.SIGKILL, child.stderr.read().decode()[-2000:] if child.stderr else ""
    before = _stored(store)
    assert 3 <= len(before) < N_RUNS, "the kill came too late to test a resume"
    for k, text in before.items():  # every stored run is whole
        assert json.loads(text)["key"] == k
    code = (
        "import sys, json; from arc_pin.sweeps import sweep; r = sweep(sys.argv[1], sys.argv[2], workers=2, "
        "progress=False); print(json.dumps([r.computed, r.skipped]))"
    )
    proc = run_python(code, str(spec), str(store))
    assert proc.returncode == 0, proc.stderr[-3000:]
    computed, skipped = json.loads(proc.stdout.strip().splitlines()[-1])
    after = _stored(store)
    assert (computed, skipped) == (N_RUNS - len(before), len(before))
    assert len(after) == N_RUNS
    assert all(after[k] == v for k, v in before.items())  # the stored runs were not computed again
    # a third call finds everything stored and computes nothing
    again = sweep(spec, store, workers=1, progress=False, plots=False)
    assert (again.computed, again.skipped) == (0, N_RUNS)
    assert {s["key"] for s in again.summaries} == set(after)
    with open(store / "summary.csv") as f:
        assert len(f.read().strip().splitlines()) == N_RUNS + 1
    assert (store / "distributions.png").exists()


def test_top_level_name():
    import arc_pin

    assert arc_pin.sweep is sweep
