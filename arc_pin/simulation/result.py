r"""The result of a simulation: a plain object of arrays, saved as ``.npz`` + JSON (never pickle).

Samples are recorded at every control instant :math:`t_k = t_0 + k\,\Delta T`, k = 0..N-1; ``u[k]``
is the input held on :math:`[t_k, t_{k+1})` (zero-order hold). One type for every run of
:func:`arc_pin.simulate`: a free arm (chapter 7), an arm in contact or several arms (chapter 8,
with the measured forces in ``force``) and a Part I state-space plant (the state :math:`x` in
``q``, ``dq`` empty; :attr:`Result.x`, :attr:`Result.signals`, :attr:`Result.z`).
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import ResultFileError, ShapeError
from arc_pin.io import read_npz, write_json, write_npz

__all__ = ["Result", "FORMAT", "FORMAT_VERSION"]

FORMAT = "arc_pin.Result"
FORMAT_VERSION = 1
_ARRAYS = ("t", "q", "dq", "q_meas", "dq_meas", "qd", "dqd", "u", "theta_hat")
_OPTIONAL = ("u_cmd", "force")
_INTERNAL_PREFIX = "internal__"
_PAIR = "__pair__"


@dataclass
class Result:
    """Recorded signals of one closed-loop run.

    Attributes:
        t: control instants (N,) [s].
        q: true joint positions (N, nq) [rad] (a state-space plant: its state x (N, n)).
        dq: true joint velocities (N, nv) [rad/s] (a state-space plant: (N, 0)).
        q_meas: measured positions seen by the controller (N, nq) [rad].
        dq_meas: measured velocities seen by the controller (N, nv) [rad/s].
        qd: desired positions (N, nq) [rad] (NaN where the run has no joint-space reference).
        dqd: desired velocities (N, nv) [rad/s] (NaN likewise).
        u: input applied to the plant (after saturation) (N, nu) [N·m].
        theta_hat: the controller's parameter estimates (N, p) (p = 0 for non-adaptive laws).
        internal: the recorded signals other than θ̂, ``name -> (N, ...)``: the plant's records (e.g.
            the contact force λ of §8.1) followed by the controller's ``signals()``.
        meta: JSON-able metadata (robot, controller, timing, sensor, ...; ``diverged_at`` [s] and
            ``diverged_signal`` when a run stopped at a divergence).
        u_cmd: input commanded by the controller before saturation (N, nu) [N·m], or None.
        force: the measured forces given to the controller (N, nf) [N] (chapter 8), or None.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_meas: np.ndarray
    dq_meas: np.ndarray
    qd: np.ndarray
    dqd: np.ndarray
    u: np.ndarray
    theta_hat: np.ndarray
    internal: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    u_cmd: np.ndarray | None = None
    force: np.ndarray | None = None

    def __post_init__(self):
        for name in _ARRAYS + _OPTIONAL:
            v = getattr(self, name)
            if v is None and name in _OPTIONAL:
                continue
            setattr(self, name, np.asarray(v, dtype=float))
        n = self.t.shape[0] if self.t.ndim == 1 else -1
        if n < 0:
            raise ShapeError(f"Result.t must have shape (N,), got {self.t.shape}")
        for name in _ARRAYS[1:] + _OPTIONAL:
            v = getattr(self, name)
            if v is None:
                continue
            if v.ndim != 2 or v.shape[0] != n:
                raise ShapeError(f"Result.{name} must have shape ({n}, k), got {v.shape}")
        self.internal = {str(k): np.asarray(v) for k, v in dict(self.internal).items()}
        for k, v in self.internal.items():
            if v.ndim < 1 or v.shape[0] != n:
                raise ShapeError(f"Result.internal[{k!r}] must have shape ({n}, ...), got {v.shape}")
        self.meta = dict(self.meta)

    # -- conveniences ------------------------------------------------------------------------------
    @property
    def e(self) -> np.ndarray:
        """Tracking error of the true positions ``q − qd`` (N, nq) [rad]."""
        return self.q - self.qd

    @property
    def e_meas(self) -> np.ndarray:
        """Tracking error of the measured positions ``q_meas − qd`` (N, nq) [rad]."""
        return self.q_meas - self.qd

    @property
    def n_samples(self) -> int:
        """Number N of recorded control instants."""
        return int(self.t.shape[0])

    @property
    def x(self) -> np.ndarray:
        r"""The recorded true state :math:`[q, \dot q]` (N, nq + nv); a state-space plant's :math:`x`."""
        return self.q if self.dq.shape[1] == 0 else np.hstack((self.q, self.dq))

    @property
    def signals(self) -> dict[str, np.ndarray]:
        r"""The recorded signals: ``internal`` and, when estimated, ``"theta_hat"`` (N, p)."""
        out = dict(self.internal)
        if self.theta_hat.shape[1]:
            out["theta_hat"] = self.theta_hat
        return out

    @property
    def z(self) -> np.ndarray:
        """The recorded error variables ``internal["z"]`` (N, n_z) (empty when not recorded)."""
        return self.internal.get("z", np.zeros((self.n_samples, 0)))

    @property
    def diverged_at(self) -> float | None:
        """Time [s] at which the divergence guard stopped the run (``stop_on_divergence=False``), or None."""
        v = self.meta.get("diverged_at")
        return None if v is None else float(v)

    @property
    def diverged_signal(self) -> str | None:
        """The signal that tripped the divergence guard, or None."""
        return self.meta.get("diverged_signal")

    def until(self, t_end: float) -> Result:
        r"""The samples with :math:`t_k \le t_{end}` (a run is causal: this equals a shorter run)."""
        m = self.t <= t_end + 1e-12
        meta = dict(self.meta)
        if self.diverged_at is not None and self.diverged_at > t_end:
            meta["diverged_at"] = meta["diverged_signal"] = None
        return Result(
            **{k: getattr(self, k)[m] for k in _ARRAYS},
            internal={k: v[m] for k, v in self.internal.items()},
            meta=meta,
            u_cmd=None if self.u_cmd is None else self.u_cmd[m],
            force=None if self.force is None else self.force[m],
        )

    @property
    def control_dt(self) -> float:
        """Control period [s] (from ``meta`` or the time grid)."""
        if "control_dt" in self.meta:
            return float(self.meta["control_dt"])
        return float(self.t[1] - self.t[0]) if self.n_samples > 1 else float("nan")

    # -- files ---------------------------------------------------------------------------------------
    @staticmethod
    def _paths(path) -> tuple[Path, Path]:
        p = Path(path)
        base = p.with_suffix("") if p.suffix in (".npz", ".json") else p
        return base.with_name(base.name + ".npz"), base.with_name(base.name + ".json")

    def save(self, path) -> Path:
        """Write ``<path>.npz`` (arrays) and ``<path>.json`` (metadata side-car), both atomically.

        Each file is replaced atomically, and the pair shares a fresh random token (array ``__pair__``
        in the ``.npz``, key ``pair`` in the JSON) that :meth:`load` checks, so a pair mixed up by an
        interrupted re-save is refused instead of read inconsistently.

        Args:
            path: file name with or without the ``.npz`` suffix.

        Returns:
            The path of the ``.npz`` file.
        """
        npz, js = self._paths(path)
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        for name in _OPTIONAL:
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        for k, v in self.internal.items():
            arrays[_INTERNAL_PREFIX + k] = v
        token = int.from_bytes(os.urandom(7), "little")
        write_npz(npz, {**arrays, _PAIR: np.array(token, dtype=np.int64)})
        side = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "pair": token,
            "n_samples": self.n_samples,
            "arrays": {k: list(np.shape(v)) for k, v in arrays.items()},
            "internal": list(self.internal),
            "meta": self.meta,
        }
        write_json(js, side)
        return npz

    @classmethod
    def load(cls, path) -> Result:
        """Read a result written by :meth:`save`.

        Raises:
            ResultFileError: a file is missing, corrupt, of another format/version or inconsistent.
        """
        npz, js = cls._paths(path)
        for p in (npz, js):
            if not p.is_file():
                raise ResultFileError(f"result file {p} does not exist (expected {npz.name} and {js.name})")
        try:
            side = json.loads(js.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ResultFileError(f"{js}: expected a JSON side-car, could not parse it: {exc}") from None
        if not isinstance(side, dict) or side.get("format") != FORMAT:
            got = side.get("format") if isinstance(side, dict) else type(side).__name__
            raise ResultFileError(f"{js}: expected format {FORMAT!r}, got {got!r}")
        if side.get("version") != FORMAT_VERSION:
            raise ResultFileError(f"{js}: expected version {FORMAT_VERSION}, got {side.get('version')!r}")
        try:
            arrays = read_npz(npz)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
            raise ResultFileError(
                f"{npz}: expected a .npz archive without pickled objects, could not read it: {exc}"
            ) from None
        token = arrays.pop(_PAIR, None)
        if token is None or int(token) != side.get("pair"):
            raise ResultFileError(
                f"{npz} and {js} are not one pair (expected the same 'pair' token in both; "
                "one of them was replaced by a later save)"
            )
        missing = [k for k in _ARRAYS if k not in arrays]
        if missing:
            raise ResultFileError(f"{npz}: missing arrays {missing}; expected {list(_ARRAYS)}")
        expected = side.get("arrays", {})
        for k, shape in expected.items():
            if k not in arrays or list(arrays[k].shape) != list(shape):
                got = None if k not in arrays else list(arrays[k].shape)
                raise ResultFileError(f"{npz}: array {k!r} has shape {got}, the side-car expects {shape}")
        internal = {
            k[len(_INTERNAL_PREFIX) :]: v for k, v in arrays.items() if k.startswith(_INTERNAL_PREFIX)
        }
        try:
            return cls(
                **{k: arrays[k] for k in _ARRAYS},
                internal=internal,
                meta=side.get("meta", {}),
                u_cmd=arrays.get("u_cmd"),
                force=arrays.get("force"),
            )
        except ShapeError as exc:
            raise ResultFileError(f"{npz}: inconsistent arrays: {exc}") from None
