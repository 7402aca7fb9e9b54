"""The sweep store: one folder, one ``.npz`` + one ``.json`` per run, a summary table, plots; never pickle.

.. code-block:: text

    STORE/
      sweep.json            the last sweep specification run into this store
      runs/KEY.npz          the run's arrays (t, e, u, theta_hat), written first
      runs/KEY.json         the run's summary (spec, status, indexes), written last: the commit mark
      summary.csv           one row per run, rebuilt from runs/*.json (summary.parquet with pyarrow)
      distributions.png     eM, eF, L2e, cu per controller; against_<field>.png per swept number

Every file is written to a temporary name in its folder and renamed (:func:`arc_pin.io.atomic_path`),
so a killed sweep leaves whole runs and, at worst, an orphan ``.npz`` without its ``.json``, which
counts as not done and is rewritten. A run is done when ``runs/KEY.json`` exists. The table is
readable by ``pandas.read_csv`` (and ``pandas.read_parquet``); :func:`read_npz` reads the arrays.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from arc_pin.errors import SweepError
from arc_pin.io import atomic_path, read_npz, write_json, write_npz
from arc_pin.sweeps.run import INDEX_KEYS

__all__ = ["Store", "PLOT_KEYS"]

#: the indexes whose distributions :meth:`Store.plot` draws per controller
PLOT_KEYS = ("eM", "eF", "L2e", "cu")


class Store:
    """A sweep's folder (created if missing).

    Args:
        root: the folder.
    """

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        self.runs_dir = self.root / "runs"
        try:
            self.runs_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SweepError(f"cannot create the sweep store {self.root}: {exc}") from None

    def done(self) -> set[str]:
        """Keys of the runs stored whole (their JSON exists)."""
        return {p.stem for p in self.runs_dir.glob("*.json")}

    def write(self, key: str, summary: dict, arrays: dict) -> None:
        """Store one run: the arrays, then the summary (atomic each; the summary marks it done)."""
        write_npz(self.runs_dir / f"{key}.npz", arrays)
        write_json(self.runs_dir / f"{key}.json", summary)

    def summary(self, key: str) -> dict:
        """The stored summary of run ``key``."""
        path = self.runs_dir / f"{key}.json"
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise SweepError(
                f"run {key} of {self.root} cannot be read ({exc}); delete {path} to recompute it"
            ) from None

    def arrays(self, key: str) -> dict[str, np.ndarray]:
        """The stored arrays of run ``key`` (``t``, ``e``, ``u``, ``theta_hat``; empty for a failed run)."""
        return read_npz(self.runs_dir / f"{key}.npz")

    def summaries(self, keys: Iterable[str] | None = None) -> list[dict]:
        """Summaries of ``keys`` (default every stored run, sorted by key)."""
        return [self.summary(k) for k in (sorted(self.done()) if keys is None else keys)]

    def write_table(self, summaries: Sequence[dict]) -> Path:
        """Write ``summary.csv`` (and ``summary.parquet`` when pyarrow is installed); returns the CSV path.

        Columns: ``key``, ``status``, every RunSpec field (lists as JSON text), the indexes, the
        final payload estimate, ``wall_s``, ``cpu_s`` and ``message``.
        """
        rows = [flat_row(s) for s in summaries]
        cols: list[str] = []
        for r in rows:
            cols.extend(c for c in r if c not in cols)
        path = self.root / "summary.csv"
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=cols)
            w.writeheader()
            w.writerows(rows)
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return path
        table = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows])
        with atomic_path(self.root / "summary.parquet") as tmp:
            pq.write_table(table, tmp)
        return path

    def write_spec(self, spec_dict: dict) -> Path:
        """Record the sweep specification (JSON)."""
        return write_json(self.root / "sweep.json", spec_dict)

    def plot(self, summaries: Sequence[dict], varied: Sequence[str] = ()) -> list[Path]:
        """Box plots of :data:`PLOT_KEYS` per controller, and each index against every swept number."""
        from arc_pin.sweeps.plots import against, distributions

        ok = [s for s in summaries if s.get("status") == "ok"]
        if not ok:
            return []
        paths = [distributions(ok, self.root / "distributions.png")]
        for name in varied:
            values = [s["spec"].get(name) for s in ok]
            if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                if len(set(values)) > 1:
                    paths.append(against(ok, name, self.root / f"against_{name}.png"))
        return paths


def flat_row(summary: dict) -> dict:
    """One table row of a run summary: scalars as they are, lists and tables as JSON text."""
    row: dict = {"key": summary["key"], "status": summary["status"]}
    for k, v in summary["spec"].items():
        row[k] = json.dumps(v) if isinstance(v, (list, dict)) else v
    for k in INDEX_KEYS:
        row[k] = summary.get(k)
    for k in ("payload_final", "wall_s", "cpu_s", "message"):
        row[k] = summary.get(k)
    return row
