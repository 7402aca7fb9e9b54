r"""The result of a simulation: a plain object of arrays, saved as ``.npz`` + JSON (never pickle).

Samples are recorded at every control instant :math:`t_k = t_0 + k\,\Delta T`, k = 0..N-1; ``u[k]``
is the input held on :math:`[t_k, t_{k+1})` (zero-order hold). One type for every run of
:func:`arc_pin.simulate`: a free arm (chapter 7), an arm in contact or several arms (chapter 8,
with the measured forces in ``force``) and a Part I state-space plant (the state :math:`x` in
``q``, ``dq`` empty; :attr:`Result.x`, :attr:`Result.signals`, :attr:`Result.z`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import ResultFileError, ShapeError
from arc_pin.io import MAX_BYTES, pair_paths, publish_pair, read_pair

__all__ = ["Result", "FORMAT", "FORMAT_VERSION"]

FORMAT = "arc_pin.Result"
FORMAT_VERSION = 2  # 2: the .json names a versioned .npz (1: <path>.npz beside it, still read)
_ARRAYS = ("t", "q", "dq", "q_meas", "dq_meas", "qd", "dqd", "u", "theta_hat")
_OPTIONAL = ("u_cmd", "force")
_INTERNAL_PREFIX = "internal__"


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
    def save(self, path) -> Path:
        """Write the arrays and the metadata as one pair, atomically (:func:`arc_pin.io.publish_pair`).

        ``<path>.json`` (the metadata side-car and commit record) names ``<path>.<token>.npz`` (the
        arrays); everything is validated before the disk is touched, the ``.json`` is renamed last, and
        at every instant (a SIGKILL included) either the previous pair or the new one loads. Writers of
        one name take an advisory lock; stale temporaries of killed saves are removed.

        Args:
            path: the pair's name, with or without a ``.npz``/``.json`` suffix.

        Returns:
            The path of the ``.json`` record (what :meth:`load` takes).

        Raises:
            ResultFileError: metadata that is not JSON-serializable, a non-numeric array (nothing written).
        """
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        for name in _OPTIONAL:
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        for k, v in self.internal.items():
            arrays[_INTERNAL_PREFIX + k] = v
        side = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "n_samples": self.n_samples,
            "internal": list(self.internal),
            "meta": self.meta,
        }
        return publish_pair(path, arrays, side)

    @classmethod
    def load(cls, path, *, max_bytes: int = MAX_BYTES) -> Result:
        """Read a result written by :meth:`save` (or by the previous ``<path>.npz`` + ``.json`` format).

        Every header is checked against the side-car before any array is decompressed, and the arrays
        may not declare more than ``max_bytes`` in total (:data:`arc_pin.io.MAX_BYTES`, 1 GiB).

        Raises:
            ResultFileError: a file is missing, corrupt, of another format/version, inconsistent, or too big.
        """
        arrays, side = read_pair(path, max_bytes=max_bytes)
        js = pair_paths(path)[0]
        if side.get("format") != FORMAT:
            raise ResultFileError(f"{js}: expected format {FORMAT!r}, got {side.get('format')!r}")
        if side.get("version") not in (1, FORMAT_VERSION):
            raise ResultFileError(
                f"{js}: expected version 1 or {FORMAT_VERSION}, got {side.get('version')!r}"
            )
        meta = side.get("meta", {})
        if not isinstance(meta, dict):
            raise ResultFileError(f"{js}: 'meta' must be a JSON object, got {type(meta).__name__}")
        missing = [k for k in _ARRAYS if k not in arrays]
        if missing:
            raise ResultFileError(f"{js}: missing arrays {missing}; expected {list(_ARRAYS)}")

        internal = {
            k[len(_INTERNAL_PREFIX) :]: v for k, v in arrays.items() if k.startswith(_INTERNAL_PREFIX)
        }
        try:
            return cls(
                **{k: arrays[k] for k in _ARRAYS},
                internal=internal,
                meta=meta,
                u_cmd=arrays.get("u_cmd"),
                force=arrays.get("force"),
            )
        except ShapeError as exc:
            raise ResultFileError(f"{js}: inconsistent arrays: {exc}") from None
        except (TypeError, ValueError) as exc:  # e.g. a string array where numbers are expected
            raise ResultFileError(f"{js}: arrays of the wrong kind: {exc}") from None
