"""The sweep store: one folder, one result pair per run, a summary table, plots; never pickle.

.. code-block:: text

    STORE/
      sweep.json            the last sweep specification run into this store
      runs/KEY.json         the run's summary (spec, status, indexes): the commit record of the pair
      runs/KEY.TOKEN.npz    the run's arrays (t, e, u, theta_hat), named by the record
      summary.csv           one row per run, rebuilt from runs/*.json (summary.parquet with pyarrow)
      distributions.png     eM, eF, L2e, cu per controller; against_<field>.png per swept number

A run is published by :func:`arc_pin.io.publish_pair` (temporaries, fsync, the archive renamed to its
versioned name, the record renamed last, under the run's advisory lock), so a killed sweep leaves
whole runs and, at worst, temporaries or an archive without its record, which counts as not done
and is rewritten (the rewrite removes them); :meth:`Store.clean` removes what runs never rerun left
behind. A run is done when ``runs/KEY.json`` exists. The table is readable by ``pandas.read_csv``
(and ``pandas.read_parquet``); :meth:`Store.arrays` reads the arrays (:func:`arc_pin.io.read_pair`).
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from arc_pin.errors import SweepError
from arc_pin.io import atomic_path, locked, publish_pair, read_pair, write_json
from arc_pin.sweeps.run import INDEX_KEYS

__all__ = ["Store", "PLOT_KEYS"]

#: the indexes whose distributions :meth:`Store.plot` draws per controller
PLOT_KEYS = ("eM", "eF", "L2e", "cu")
#: keys of a run's record written by :func:`arc_pin.io.publish_pair` (not part of its summary)
_PAIR_KEYS = ("npz", "pair", "arrays")
#: a temporary of a killed save of run KEY: ``.KEY.<token>.npz.tmp`` / ``.KEY.<token>.json.tmp``
_TMP = re.compile(r"^\.(?P<key>[^.]+)\..*\.tmp$")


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
        """Store one run as one pair (:func:`arc_pin.io.publish_pair`); its record marks it done."""
        publish_pair(self.runs_dir / key, arrays, summary)

    def summary(self, key: str) -> dict:
        """The stored summary of run ``key`` (its record without the pair's bookkeeping)."""
        path = self.runs_dir / f"{key}.json"
        try:
            record = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise SweepError(
                f"run {key} of {self.root} cannot be read ({exc}); delete {path} to recompute it"
            ) from None
        if not isinstance(record, dict):
            raise SweepError(f"run {key} of {self.root}: {path} is not a JSON object; delete it to recompute")
        return {k: v for k, v in record.items() if k not in _PAIR_KEYS}

    def arrays(self, key: str) -> dict[str, np.ndarray]:
        """The stored arrays of run ``key`` (``t``, ``e``, ``u``, ``theta_hat``; empty for a failed run).

        Raises:
            ResultFileError: the pair is missing or damaged (delete ``runs/KEY.json`` to recompute).
        """
        return read_pair(self.runs_dir / key)[0]

    def clean(self) -> int:
        """Remove the temporaries of killed saves (each under its run's lock); returns how many.

        A writer holds the run's lock while its temporaries exist, so only those of writers that
        died are removed; archives no record names go when their run is written again.
        """
        removed = 0
        for p in self.runs_dir.glob(".*.tmp"):
            m = _TMP.match(p.name)
            if m is None:
                continue
            with locked(self.runs_dir / f"{m['key']}.json"), contextlib.suppress(FileNotFoundError):
                p.unlink()
                removed += 1
        return removed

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
