r"""The reference of §8.3: desired motion along a compliant environment and desired normal force."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["CompliantTrajectory"]


@dataclass
class CompliantTrajectory:
    r"""Desired motion along the environment and desired normal force.

    Attributes:
        motion: ``t -> (r_pd, dr_pd, ddr_pd)``, each (n-1,) [m], [m/s], [m/s²].
        force_derivatives: ``t -> (f_nd, df_nd, ddf_nd)`` floats [N], [N/s], [N/s²]
            (:math:`f_{nd} < 0`).
    """

    motion: Callable[[float], tuple]
    force_derivatives: Callable[[float], tuple]

    def force(self, t: float) -> np.ndarray:
        r""":math:`f_{nd}(t)` (1,) [N] (the interface of ``MotionForceTrajectory.force``)."""
        return np.array([float(self.force_derivatives(t)[0])])
