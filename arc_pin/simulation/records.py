r"""The records of one :func:`~arc_pin.simulate` run, allocated at its first sample and bounded.

:class:`Recorder` holds named (N, ...) rows for the loop's own signals (q, q_meas, u, u_cmd, dq,
dq_meas, force) and the reference, and one (N, width) block per recorded mapping
(``plant.record()``, ``controller.signals()``), each packed by a :class:`Packed` into one row per
sample (one concatenation and one row write; the loop's divergence guard tests the packed signals
with one dot product). The blocks are unpacked into named rows once, at the end of the run. All of
it is refused before allocation above :data:`RECORD_LIMIT_BYTES`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from arc_pin.errors import SimulationError

__all__ = ["Recorder", "Packed", "RECORD_LIMIT_BYTES", "PLANT", "CONTROLLER"]

#: bound [bytes] on the records of one run (refused at the first sample, before they are allocated)
RECORD_LIMIT_BYTES = 2 << 30
#: the recorded mappings of one run (the sources of :meth:`Recorder.add`)
PLANT, CONTROLLER = "plant.record()", "controller.signals()"

_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)


class Packed:
    """One recorded mapping ``name -> array`` (``controller.signals()`` or ``plant.record()``).

    Its layout (names and shapes) is fixed at the first sample; :meth:`vector` then packs a sample
    into one float vector (one concatenation), which the guard tests with one dot product and the
    records store as one row. The values are unpacked into named rows once, at the end of the run.
    """

    def __init__(self, source: str, values: Mapping):
        self.source = source
        self.keys = tuple(values)
        self.shapes = [np.shape(v) for v in values.values()]
        self.width = sum(int(np.prod(sh, dtype=np.int64)) for sh in self.shapes)
        self.shape = (self.width,)  # of a packed sample
        self.flat = all(type(v) is np.ndarray and v.ndim == 1 for v in values.values())

    def vector(self, values: Mapping, t: float) -> np.ndarray:
        """The sample packed (float, ``width``); SimulationError if its keys or sizes changed."""
        if len(values) != len(self.keys):
            self._changed(values, t)
        if not self.width:
            return _EMPTY
        try:
            parts = list(values.values()) if self.flat else [np.ravel(a) for a in values.values()]
            v = np.concatenate(parts, dtype=float)
        except ValueError:  # a value that is no longer a 1-D array: ravel each
            v = np.concatenate([np.ravel(a) for a in values.values()], dtype=float)
        if v.shape[0] != self.width:
            self._changed(values, t)
        return v

    def check_keys(self, values: Mapping, t: float) -> None:
        """At a recorded instant: the names must be those of the first sample, in order."""
        if tuple(values) != self.keys:
            self._changed(values, t)

    def _changed(self, values: Mapping, t: float):
        raise SimulationError(
            f"{self.source} changed its keys or sizes at t = {t} s: {sorted(values)} "
            f"({len(self.keys)} keys, {self.width} values at the first sample: {list(self.keys)})"
        )

    def unpack(self, block: np.ndarray) -> dict[str, np.ndarray]:
        """``name -> (n, *shape)`` rows (contiguous copies) of a block of packed rows ``(n, width)``."""
        out, o = {}, 0
        for key, sh in zip(self.keys, self.shapes, strict=True):
            size = int(np.prod(sh, dtype=np.int64))
            out[key] = np.ascontiguousarray(block[:, o : o + size]).reshape(block.shape[0], *sh)
            o += size
        return out


class Recorder:
    """Rows of one run, allocated at k = 0.

    Named (N, ...) rows for the loop's own signals and the reference; one (N, width) block per
    recorded mapping (:class:`Packed`).
    """

    def __init__(self, n: int, every: int = 1):
        self.n, self.k, self.every = n, 0, every
        self.rows: dict[str, np.ndarray] = {}
        self.sources: dict[str, tuple[Packed, np.ndarray]] = {}
        self.nbytes = 0

    def _count(self, floats_per_sample: int) -> None:
        self.nbytes += 8 * self.n * floats_per_sample
        if self.nbytes > RECORD_LIMIT_BYTES:
            raise SimulationError(
                f"the records of {self.n} samples would take more than {self.nbytes / 2**30:.2f} GiB, "
                f"above the bound of {RECORD_LIMIT_BYTES / 2**30:.0f} GiB (RECORD_LIMIT_BYTES); pass "
                f"record_every=k to keep every k-th sample (the controller still runs every period)"
            )

    def add_rows(self, values: Mapping) -> list[np.ndarray]:
        """One ``(N, *shape)`` row array per name of ``values`` (at the first sample), in their order."""
        out = []
        for name, v in values.items():
            shape = np.shape(v)
            self._count(int(np.prod(shape, dtype=np.int64)))
            out.append(self.rows.setdefault(name, np.empty((self.n, *shape))))
        return out

    def add(self, source: str, values: Mapping) -> tuple[Packed, np.ndarray]:
        """The packer and the block of a mapping ``source`` (at the first sample)."""
        packer = Packed(source, values)
        self._count(packer.width)
        entry = self.sources[source] = (packer, np.empty((self.n, packer.width)))
        return entry

    def stacked(self, n_done: int) -> dict[str, np.ndarray]:
        """The recorded rows by name (a later source's name wins); called once, it empties the recorder.

        The loop's own rows and the reference first, then ``plant.record()``'s, then the controller's,
        whose names other than ``theta_hat``, ``qd``, ``dqd`` (result fields) become internal
        (``"_" + name``).
        """
        out = {k: v[:n_done] for k, v in self.rows.items()}
        for source in (PLANT, CONTROLLER):
            if source in self.sources:
                # each block is released once its rows are copied out: the peak memory is the
                # records plus one block, not twice the records (tests/simulation/test_soak.py)
                packer, block = self.sources.pop(source)
                rows = packer.unpack(block[:n_done])
                del block
                out.update({k if k in ("theta_hat", "qd", "dqd") else "_" + k: v for k, v in rows.items()})
        return out
