r"""The estimates and internal signals of :class:`~arc_pin.control.controller.ARCController`.

Read from the controller's :class:`~arc_pin.control.law.LawState` (one flat array ``x`` and its
views, written in place by the step): :math:`\hat\theta`, the compensator state :math:`z`, the
sliding mode :math:`\sigma`, :math:`h_s` and the adapted gains of (7.55)/(7.66). ``signals()`` is
what :func:`arc_pin.simulate` records every sample; ``signal_vector()`` is the same values packed
into one vector, one gather from ``x`` when each of them is a plain copy of the state.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from arc_pin.control import law

__all__ = ["LawSignals"]


class LawSignals:
    """The estimates and recorded signals of :class:`~arc_pin.control.controller.ARCController` (a mixin).

    It reads the controller's ``nv``, ``p``, ``theta0``, ``law_state``, ``compensator``,
    ``gain_adaptation``, ``_smooth`` and ``_t0`` (set at reset); :meth:`_plain_signals` is called
    once, when the controller sets up its step.
    """

    nv: int
    p: int
    theta0: np.ndarray
    law_state: law.LawState
    compensator: Any
    gain_adaptation: Any
    _smooth: Any
    _t0: float | None
    _signal_views: tuple | None
    _signal_index: np.ndarray | None

    @property
    def z(self) -> np.ndarray:
        """Compensator state :math:`z` (n_c,) (a copy)."""
        n = self.nv
        return self.law_state.w[n : n + self.compensator.nc].copy()

    @property
    def theta_hat(self) -> np.ndarray:
        r"""The estimate used by the law, :math:`\hat\theta_\pi` [units of θ], shape (p,) (a copy)."""
        if self._t0 is None:
            return self.theta0.copy()
        th = self.law_state.theta
        return self._smooth(th) if self._smooth is not None else th.copy()

    @property
    def gain_hat(self) -> dict[str, np.ndarray]:
        r"""Current gain estimates of (7.55)/(7.66).

        ``K_hat`` (diagonal of :math:`\hat K_\sigma`), ``gamma5_hat`` and ``fc_hat``; with a gain
        shape also ``theta_K``; empty without gain adaptation.
        """
        ga = self.gain_adaptation
        if ga is None:
            return {}
        n, x = self.nv, self.law_state.gains
        if self._t0 is None:
            x = ga.initial_state()
        K = x[:n]
        T = ga.T
        out = {"K_hat": K.copy() if T is None else np.diag(T @ np.diag(K) @ T).copy()}
        out["gamma5_hat"] = np.array([x[n]])
        if T is not None:
            out["theta_K"] = K.copy()
        if ga.adapt_fc:
            out["fc_hat"] = x[n + 1 :].copy()
        return out

    def state(self) -> dict[str, np.ndarray]:
        r"""Internal states after the last step: ``z``, ``sigma``, ``h_s`` and the gain estimates."""
        if self._t0 is None:
            return {}
        st = self.law_state
        out = {"z": self.z, "sigma": st.y[: self.nv].copy(), "h_s": st.scalars[law.H_S : law.H_S + 1].copy()}
        if self.gain_adaptation is not None:
            out.update(self.gain_hat)
        if self._smooth is not None:
            out["theta_raw"] = st.theta.copy()
        return out

    def signals(self) -> dict[str, np.ndarray]:
        r"""``theta_hat`` (:attr:`theta_hat`) and the internal states of :meth:`state` (copies)."""
        if self._signal_views is not None and self._t0 is not None:
            return {k: v.copy() for k, v in self._signal_views}
        out = {"theta_hat": self.theta_hat} if self.p else {}
        out.update(self.state())
        return out

    def signal_vector(self) -> np.ndarray:
        """:meth:`signals` packed into one float vector, in its key order (what the loop records).

        One gather from the state when every signal is a plain copy of it (no smooth projection,
        no gain shape), else the concatenation of :meth:`signals`.
        """
        if self._signal_index is not None and self._t0 is not None:
            return self.law_state.x[self._signal_index]
        parts = [np.ravel(v) for v in self.signals().values()]
        return np.concatenate(parts, dtype=float) if parts else np.zeros(0)

    def _plain_signals(self) -> tuple[tuple | None, np.ndarray | None]:
        """The entries of :meth:`signals` as views of the state ``x`` and their indices in it.

        ``(None, None)`` when an entry is computed (the smooth projection of θ̂, a gain shape T).
        """
        ga, st, n = self.gain_adaptation, self.law_state, self.nv
        if self._smooth is not None or (ga is not None and ga.T is not None):
            return None, None
        views = [("theta_hat", st.theta)] if self.p else []
        views += [("z", st.w[n : n + self.compensator.nc]), ("sigma", st.y[:n])]
        views.append(("h_s", st.scalars[law.H_S : law.H_S + 1]))
        if ga is not None:
            views += [("K_hat", st.gains[:n]), ("gamma5_hat", st.gains[n : n + 1])]
            if ga.adapt_fc:
                views.append(("fc_hat", st.gains[n + 1 :]))
        base, size = st.x.ctypes.data, st.x.itemsize
        index = [(v.ctypes.data - base) // size + np.arange(v.size) for _, v in views]
        return tuple(views), np.concatenate(index).astype(np.intp)
