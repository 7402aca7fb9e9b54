"""Where the runs of a sweep execute: local processes (default) or Dask distributed.

Each worker calls :func:`compute` on one run: it simulates (:func:`arc_pin.sweeps.run.run`), writes
the run into the store itself and returns only the summary, so the client never holds a run's
arrays. At most ``2 × workers`` runs are in flight, so the client's memory does not grow with the
size of the sweep (a worker holds one run at a time).

* ``workers=N`` (default: every core, ``os.cpu_count()``): a :class:`concurrent.futures.ProcessPoolExecutor`
  (forked where the platform allows, so the workers start with arc_pin already imported);
* ``dask_local=N``: a :class:`distributed.LocalCluster` of N single-thread worker processes bound to
  127.0.0.1 with no dashboard, closed at the end;
* ``scheduler=ADDRESS``: a running Dask cluster (``tcp://host:8786``); its workers must see the
  store's folder at the same path (a shared file system) and have arc_pin installed.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
from collections.abc import Callable, Iterator, Sequence

from arc_pin.errors import SweepError
from arc_pin.sweeps.run import run
from arc_pin.sweeps.spec import RunSpec
from arc_pin.sweeps.store import Store

__all__ = ["compute", "execute", "backend_name"]


def compute(spec_dict: dict, root: str) -> dict:
    """Run ``spec_dict`` (a :meth:`RunSpec.to_dict`), store it under ``root``; returns its summary."""
    spec = RunSpec.from_dict(spec_dict)
    summary, arrays = run(spec)
    Store(root).write(spec.key(), summary, arrays)
    return summary


def backend_name(workers: int | None, dask_local: int | None, scheduler: str | None) -> str:
    """A label of the chosen backend; SweepError if more than one is chosen or a count is < 1."""
    given = [n for n, v in (("workers", workers), ("dask_local", dask_local), ("scheduler", scheduler)) if v]
    if len(given) > 1:
        raise SweepError(f"choose one backend: workers, dask_local or scheduler (got {given})")
    for name, v in (("workers", workers), ("dask_local", dask_local)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise SweepError(f"{name} must be an integer >= 1, got {v!r}")
    if scheduler:
        return f"dask scheduler {scheduler}"
    if dask_local:
        return f"dask LocalCluster of {dask_local} workers on 127.0.0.1"
    return f"{workers or os.cpu_count() or 1} local processes"


def _processes(todo: Sequence[RunSpec], root: str, n: int) -> Iterator[dict]:
    if n == 1:
        for spec in todo:
            yield compute(spec.to_dict(), root)
        return
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    with cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx) as ex:
        pending: set[cf.Future] = set()
        queue = iter(todo)
        for spec in queue:
            pending.add(ex.submit(compute, spec.to_dict(), root))
            if len(pending) >= 2 * n:
                break
        while pending:
            done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for f in done:
                nxt = next(queue, None)
                if nxt is not None:
                    pending.add(ex.submit(compute, nxt.to_dict(), root))
                yield f.result()


def local_cluster(n: int, cls=None):
    """A ``distributed.LocalCluster`` of ``n`` single-thread worker processes on 127.0.0.1, no dashboard.

    Every socket it listens on (scheduler, nannies, workers) is bound to the loopback interface
    (checked in ``tests/sweeps/test_backends.py``). The caller closes it.
    """
    if cls is None:
        from distributed import LocalCluster as cls
    return cls(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)


def _dask(todo: Sequence[RunSpec], root: str, n_local: int | None, scheduler: str | None) -> Iterator[dict]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("the Dask backends need dask and distributed: pip install 'arc_pin[dask]'") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = local_cluster(int(n_local or 1), LocalCluster)
        client = Client(cluster)
    try:
        n = max(1, len(client.nthreads()))
        queue = iter(todo)
        first = [
            client.submit(compute, s.to_dict(), root, key=f"arc-pin-run-{s.key()}")
            for s in _take(queue, 2 * n)
        ]
        pending = as_completed(first)
        for f in pending:
            nxt = next(queue, None)
            if nxt is not None:
                pending.add(client.submit(compute, nxt.to_dict(), root, key=f"arc-pin-run-{nxt.key()}"))
            yield f.result()
            f.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _take(it: Iterator[RunSpec], n: int) -> list[RunSpec]:
    out = []
    for x in it:
        out.append(x)
        if len(out) >= n:
            break
    return out


def execute(
    todo: Sequence[RunSpec],
    root: str,
    *,
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    on_done: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Compute and store every run of ``todo`` on the chosen backend; returns their summaries.

    Args:
        todo: the runs to compute.
        root: the store's folder (as seen by the workers).
        workers: local processes (default every core); exclusive with the Dask options.
        dask_local: workers of a 127.0.0.1 LocalCluster.
        scheduler: address of a Dask scheduler.
        on_done: called with each summary as it arrives (the progress bar).
    """
    backend_name(workers, dask_local, scheduler)
    if not todo:
        return []
    if dask_local or scheduler:
        stream = _dask(todo, root, dask_local, scheduler)
    else:
        stream = _processes(todo, root, min(workers or os.cpu_count() or 1, len(todo)))
    out = []
    for summary in stream:
        out.append(summary)
        if on_done is not None:
            on_done(summary)
    return out
