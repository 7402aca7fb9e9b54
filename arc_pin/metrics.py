r"""The performance indexes of §7.4.1 (Table 7.1), exactly as defined there.

With the tracking error :math:`e = q - q_d`, the run length :math:`T_f`, the final window
:math:`T_w` = 3 s and the samples :math:`u(k\Delta T)`, k = 0..K (K = T_f/ΔT = 10000 in the text):

.. math::

    L_2[e] &= \left(\frac{1}{T_f}\int_0^{T_f} \|e(t)\|^2 dt\right)^{1/2} \\
    e_M &= \sum_i e_{iM}, \quad e_{iM} = \max_{t\in[0,T_f]} |e_i(t)| \\
    e_F &= \sum_i e_{iF}, \quad e_{iF} = \max_{t\in[T_f-T_w,T_f]} |e_i(t)| \\
    L[e_f] &= \sum_i L[e_{if}], \quad L[e_{if}] = \frac{1}{T_w}\int_{T_f-T_w}^{T_f} |e_i| dt \\
    L[u_i] &= \frac{1}{T_f}\int_0^{T_f} |u_i| dt \\
    L[\Delta u_i] &= \frac{1}{K}\sum_{k=1}^{K} |u_i(k\Delta T) - u_i((k-1)\Delta T)| \\
    c_u &= \sum_i L[\Delta u_i] / L[u_i]

Numerics: the error integrals use the trapezoidal rule on the samples (``scipy.integrate``);
the torque integral is the exact integral of the zero-order-hold torque, :math:`\frac{1}{T_f}
\sum_{k=0}^{K-1} |u_i(k\Delta T)|\,\Delta T`; :math:`L[\Delta u_i]` is normalized by the number
K of increments (the text's 1/10000 for 10 s at 1 ms).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.integrate import trapezoid

from arc_pin.errors import NonFiniteError, ShapeError

__all__ = ["tracking_indexes", "TABLE_7_1_KEYS"]

#: Columns of Table 7.1 in the dissertation's order.
TABLE_7_1_KEYS = ("eM", "eF", "Lef", "L2e", "Lu1", "Lu2", "cu")


def _arrays(obj: Any, measured: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if hasattr(obj, "t") and hasattr(obj, "u") and hasattr(obj, "qd"):
        q = obj.q_meas if measured else obj.q
        e = np.asarray(q, float) - np.asarray(obj.qd, float)
        return np.asarray(obj.t, float), e, np.asarray(obj.u, float)
    if isinstance(obj, Mapping):
        if "e" in obj:
            e = obj["e"]
        elif "q" in obj and "qd" in obj:
            key = "q_meas" if measured and "q_meas" in obj else "q"
            e = np.asarray(obj[key], float) - np.asarray(obj["qd"], float)
        else:
            raise ShapeError("tracking_indexes: a mapping needs 't', 'u' and either 'e' or 'q' and 'qd'")
        try:
            return np.asarray(obj["t"], float), np.asarray(e, float), np.asarray(obj["u"], float)
        except KeyError as exc:
            raise ShapeError(
                f"tracking_indexes: the mapping lacks {exc}; expected keys 't', 'u' and 'e' (or 'q', 'qd')"
            ) from None
    if isinstance(obj, (tuple, list)) and len(obj) == 3:
        t, e, u = obj
        return np.asarray(t, float), np.asarray(e, float), np.asarray(u, float)
    raise ShapeError(
        f"tracking_indexes expects a Result, a mapping or a tuple (t, e, u); got {type(obj).__name__}"
    )


def tracking_indexes(result_or_arrays, t_final_window: float = 3.0, *, measured: bool = False) -> dict:
    """The §7.4.1 indexes of one run, per joint and summed.

    Args:
        result_or_arrays: a :class:`~arc_pin.simulation.result.Result`, a mapping with ``t`` (N,)
            [s], ``u`` (N, n) [N·m] and ``e`` (N, n) [rad] (or ``q`` and ``qd``), or a tuple
            ``(t, e, u)``. Samples must be uniformly spaced (the control instants).
        t_final_window: length T_w [s] of the final window of e_F and L[e_f] (3 s in §7.4.1);
            shortened to the run length for shorter runs (reported as ``"window"``).
        measured: use the measured positions ``q_meas`` (what the experiment could compute)
            instead of the true positions ``q`` (default) for e.

    Returns:
        dict with the scalars ``eM, eF, Lef, L2e, cu`` [rad or -], the lists ``Lu`` [N·m] and
        ``Ldu`` [N·m] (per joint), ``Lu1, Lu2, ...`` (one key per joint), the per-joint arrays
        ``eM_joint, eF_joint, Lef_joint, L2e_joint`` and ``T_f``, ``window``, ``n_increments``.
    """
    t, e, u = _arrays(result_or_arrays, measured)
    if e.ndim == 1:
        e = e[:, None]
    if u.ndim == 1:
        u = u[:, None]
    if t.ndim != 1 or t.size < 2:
        raise ShapeError(f"t must have shape (N,) with N >= 2, got {t.shape}")
    n = t.size
    if e.ndim != 2 or e.shape[0] != n or u.ndim != 2 or u.shape[0] != n:
        raise ShapeError(f"e and u must have shape ({n}, joints), got {e.shape} and {u.shape}")
    for name, a in (("t", t), ("e", e), ("u", u)):
        if not np.all(np.isfinite(a)):
            raise NonFiniteError(f"tracking_indexes: {name} contains non-finite values")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ShapeError("t must be strictly increasing")
    T = float(t[-1] - t[0])
    window = min(float(t_final_window), T)
    if window <= 0:
        raise ShapeError(f"t_final_window must be > 0 [s], got {t_final_window!r}")
    tol = 1e-9 * max(T, 1.0)
    mask = t >= t[-1] - window - tol
    ae, au = np.abs(e), np.abs(u)

    eM_j = ae.max(axis=0)
    eF_j = ae[mask].max(axis=0)
    Lef_j = trapezoid(ae[mask], t[mask], axis=0) / window if mask.sum() > 1 else ae[mask][0]
    L2e_j = np.sqrt(trapezoid(e * e, t, axis=0) / T)
    L2e = float(np.sqrt(trapezoid((e * e).sum(axis=1), t) / T))
    Lu_j = (au[:-1] * dt[:, None]).sum(axis=0) / T  # exact integral of the ZOH torque
    Ldu_j = np.abs(np.diff(u, axis=0)).sum(axis=0) / (n - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(Lu_j > 0, Ldu_j / np.where(Lu_j > 0, Lu_j, 1.0), np.where(Ldu_j > 0, np.inf, 0.0))
    out = {
        "eM": float(eM_j.sum()),
        "eF": float(eF_j.sum()),
        "Lef": float(np.sum(Lef_j)),
        "L2e": L2e,
        "Lu": [float(x) for x in Lu_j],
        "Ldu": [float(x) for x in Ldu_j],
        "cu": float(ratio.sum()),
        "eM_joint": eM_j,
        "eF_joint": eF_j,
        "Lef_joint": np.asarray(Lef_j, float),
        "L2e_joint": L2e_j,
        "cu_joint": ratio,
        "T_f": T,
        "window": window,
        "n_increments": n - 1,
    }
    for i, x in enumerate(Lu_j):
        out[f"Lu{i + 1}"] = float(x)
    return out
