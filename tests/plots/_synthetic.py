"""Small synthetic Results with known signals for the figure tests (no simulation)."""

from __future__ import annotations

import numpy as np

from arc_pin.simulation import Result

PNG = b"\x89PNG\r\n\x1a\n"


def arm_result(scale: float = 1.0, n: int = 50, *, p: int = 1, internal=None, meta=None) -> Result:
    """A 2-joint run: q = scale·[sin t, cos t], qd = 0, u = 10 q, θ̂ a ramp per column."""
    t = np.arange(n) * 1e-2
    q = scale * np.column_stack([np.sin(t), np.cos(t)])
    z = np.zeros((n, 2))
    theta = np.outer(t, np.arange(1, p + 1)) + 9.0
    return Result(
        t=t,
        q=q,
        dq=z,
        q_meas=q,
        dq_meas=z,
        qd=z,
        dqd=z,
        u=10 * q,
        theta_hat=theta,
        internal=internal or {},
        meta=meta or {},
    )


def state_result(scale: float = 1.0, n: int = 50, *, meta=None) -> Result:
    """A Part I state-space run: x (N, 2) in q, dq empty, z in internal, θ̂ (N, 2)."""
    t = np.arange(n) * 1e-2
    x = scale * np.column_stack([t, t**2])
    empty = np.zeros((n, 0))
    return Result(
        t=t,
        q=x,
        dq=empty,
        q_meas=x,
        dq_meas=empty,
        qd=np.full((n, 2), np.nan),
        dqd=empty,
        u=scale * np.cos(t)[:, None],
        theta_hat=np.column_stack([t, -t]) * scale,
        internal={"z": x - 1.0},
        meta=meta or {},
    )


def is_png(path) -> bool:
    data = path.read_bytes()
    return data[:8] == PNG and len(data) > 1000
