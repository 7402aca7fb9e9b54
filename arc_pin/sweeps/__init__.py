"""Sweeps at scale: many runs of the chapter-7 set-up over robots, controllers, gains and perturbed plants.

:func:`sweep` expands a :class:`~arc_pin.sweeps.spec.SweepSpec` (from TOML or Python) into runs,
skips those already in the store, computes the rest on local processes or Dask
(:mod:`arc_pin.sweeps.backends`), and rebuilds the summary table and plots
(:mod:`arc_pin.sweeps.store`). Killed half-way and run again, it loses nothing and computes nothing
twice. See docs/sweeps.md.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from arc_pin.sweeps.spec import RunSpec, SweepSpec, load_spec

__all__ = ["sweep", "SweepResult", "RunSpec", "SweepSpec", "load_spec"]


@dataclass
class SweepResult:
    """What :func:`sweep` did: every run's summary (in the spec's order) and the files written.

    Attributes:
        summaries: one summary per run of the spec (stored before or computed now).
        computed: number of runs computed by this call.
        skipped: number of runs found in the store.
        wall_s: wall time of the call [s].
        table: the summary CSV.
        plots: the figures written.
        backend: the backend's label.
    """

    summaries: list[dict]
    computed: int
    skipped: int
    wall_s: float
    table: Path | None = None
    plots: list[Path] = field(default_factory=list)
    backend: str = ""

    @property
    def runs_per_min(self) -> float:
        """Runs computed per minute of wall time (0 when nothing was computed)."""
        return 60.0 * self.computed / self.wall_s if self.computed and self.wall_s > 0 else 0.0


def sweep(
    spec: SweepSpec | dict | str | os.PathLike,
    store: str | os.PathLike,
    *,
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    plots: bool = True,
) -> SweepResult:
    """Run every run of ``spec`` not yet in ``store``; rebuild the summary table and plots.

    Args:
        spec: a :class:`SweepSpec`, its table (dict) or a TOML path.
        store: the store's folder (created if missing); rerunning with the same folder resumes.
        workers: local processes (default every core).
        dask_local: run on a LocalCluster of this many workers bound to 127.0.0.1 instead.
        scheduler: run on the Dask cluster at this address instead.
        progress: the :mod:`arc_pin.progress` bar (runs done, runs/min, ETA): True, False or None
            (only on a terminal).
        plots: write the figures of :meth:`~arc_pin.sweeps.store.Store.plot`.
    """
    from arc_pin.progress import bar
    from arc_pin.sweeps.backends import backend_name, execute
    from arc_pin.sweeps.store import Store

    wall = time.perf_counter()
    if isinstance(spec, (str, os.PathLike)):
        spec = load_spec(spec)
    elif isinstance(spec, dict):
        spec = SweepSpec.from_dict(spec)
    label = backend_name(workers, dask_local, scheduler)
    st = Store(store)
    st.clean()  # temporaries of saves killed in an earlier sweep
    runs = spec.runs()
    keys = [r.key() for r in runs]
    unique = dict(zip(keys, runs, strict=True))
    have = st.done()
    todo = [r for k, r in unique.items() if k not in have]
    st.write_spec(spec.to_dict())
    b = bar(len(todo), f"sweep ({len(unique) - len(todo)} stored)", progress=progress, unit="run")

    def tick(_summary: dict) -> None:
        if b is not None:
            b.update(1)
            b.set_postfix_str(
                f"{60.0 * b.n / max(time.perf_counter() - wall, 1e-9):.1f} runs/min", refresh=False
            )

    try:
        execute(todo, str(st.root), workers=workers, dask_local=dask_local, scheduler=scheduler, on_done=tick)
    finally:
        if b is not None:
            b.close()
    summaries = st.summaries(keys)
    table = st.write_table(st.summaries())
    figures = st.plot(summaries, spec.varied) if plots else []
    return SweepResult(
        summaries=summaries,
        computed=len(todo),
        skipped=len(unique) - len(todo),
        wall_s=time.perf_counter() - wall,
        table=table,
        plots=figures,
        backend=label,
    )
