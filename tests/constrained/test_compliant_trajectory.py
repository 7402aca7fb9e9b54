"""The §8.3 reference: motion along the environment and the desired normal force."""

from __future__ import annotations

import numpy as np

from arc_pin.constrained.compliant_trajectory import CompliantTrajectory


def test_force_is_the_first_force_derivative_as_an_array():
    traj = CompliantTrajectory(
        motion=lambda t: (np.array([0.1 * t]), np.array([0.1]), np.zeros(1)),
        force_derivatives=lambda t: (-10.0 - t, -1.0, 0.0),
    )
    f = traj.force(2.0)
    assert f.shape == (1,) and f[0] == -12.0
    r, dr, ddr = traj.motion(2.0)
    assert r[0] == 0.2 and dr[0] == 0.1 and ddr[0] == 0.0
