import json

import pytest

from arc_pin.errors import SweepError
from arc_pin.sweeps.backends import backend_name, execute

from .conftest import run_python, timeless

# both backends on the same small sweep, in one fresh interpreter (numba off in it and its workers)
BOTH = """
import json, sys
from arc_pin.sweeps import sweep
spec, out = sys.argv[1], sys.argv[2]
p = sweep(spec, out + "/processes", workers=2, progress=False)
d = sweep(spec, out + "/dask", dask_local=2, progress=False)
print(json.dumps({"p": p.summaries, "d": d.summaries, "computed": [p.computed, d.computed],
                  "backends": [p.backend, d.backend]}))
"""


def test_dask_local_gives_the_process_backend_summaries(tmp_path, tiny_spec):
    pytest.importorskip("distributed")
    proc = run_python(BOTH, str(tiny_spec(2)), str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["computed"] == [4, 4]
    assert "127.0.0.1" in out["backends"][1]
    assert [timeless(s) for s in out["p"]] == [timeless(s) for s in out["d"]]
    assert all(s["status"] == "ok" for s in out["p"])
    # the workers wrote the runs: both stores hold the same four keys
    keys = {s["key"] for s in out["p"]}
    for sub in ("processes", "dask"):
        assert {p.stem for p in (tmp_path / sub / "runs").glob("*.json")} == keys


def test_the_local_cluster_listens_on_loopback_only():
    pytest.importorskip("distributed")
    psutil = pytest.importorskip("psutil")
    from arc_pin.sweeps.backends import local_cluster

    cluster = local_cluster(2)
    try:
        me = psutil.Process()
        pids = {me.pid} | {c.pid for c in me.children(recursive=True)}
        listening = [
            c.laddr
            for c in psutil.net_connections(kind="inet")
            if c.pid in pids and c.status == psutil.CONN_LISTEN
        ]
        # the scheduler in this process and, in the children, each nanny and worker
        assert len(listening) >= 1 + 2 * 2, listening
        assert {a.ip for a in listening} == {"127.0.0.1"}, listening
    finally:
        cluster.close()


@pytest.mark.parametrize(
    "options", [{"workers": 2, "dask_local": 2}, {"workers": 0}, {"dask_local": -1}, {"workers": True}]
)
def test_bad_backend_options(options, tmp_path):
    with pytest.raises(SweepError):
        backend_name(options.get("workers"), options.get("dask_local"), options.get("scheduler"))
    with pytest.raises(SweepError):
        execute([], str(tmp_path), **options)


def test_labels():
    assert backend_name(3, None, None) == "3 local processes"
    assert "tcp://10.0.0.1:8786" in backend_name(None, None, "tcp://10.0.0.1:8786")


def test_a_worker_holds_no_more_memory_after_more_runs(tmp_path, tiny_spec):
    """A worker's memory does not grow with the sweep: after 12 runs it holds about what it held after 5.

    ``compute`` (what a process or Dask worker runs for each run) in this process, under tracemalloc:
    the memory still held once a run is stored may grow by bounded caches (the kept feasibility
    reports, NumPy's small-buffer cache), not by the runs. Before the store's stale-file check stopped
    compiling one regular expression per run, ``re``'s cache grew by 1.1 kB a run (up to 512).
    """
    import gc
    import tracemalloc

    from arc_pin.sweeps.backends import compute
    from arc_pin.sweeps.spec import load_spec

    runs = list(load_spec(tiny_spec(6)).runs())  # 2 controllers x 6 plants = 12 runs
    assert len(runs) == 12
    root = str(tmp_path / "store")
    compute(runs[0].to_dict(), root)  # compile or load the compiled code first
    tracemalloc.start()
    try:
        held = []
        for i, run in enumerate(runs[1:], start=1):
            compute(run.to_dict(), root)
            if i in (4, 11):
                gc.collect()
                held.append(tracemalloc.get_traced_memory()[0])
    finally:
        tracemalloc.stop()
    after_4, after_11 = held
    # 7 more runs: 12.5 kB more measured (numpy's and the interpreter's small caches filling; they
    # level off: 91 kB after 350 runs); keeping each run's stored arrays, 13 kB a run, gives 80 kB
    assert after_11 <= after_4 + 48 * 1024, (after_4, after_11)
