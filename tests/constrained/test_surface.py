"""Rigid surfaces Φ(x) = 0 of (8.2): signed distance, derivatives against central differences,
tangent coordinates (8.5) and their inverse."""

from __future__ import annotations

import numpy as np
import pytest

from arc_pin.constrained.surface import Circle, Plane
from arc_pin.errors import NonFiniteError, ParameterError, ShapeError

SURFACES = [Circle([0.5, 0.0], 0.2), Plane([0.45, 0.0], [-1.0, 0.0]), Plane([0.0, 0.1], [1.0, 1.0])]


@pytest.mark.parametrize("surface", SURFACES, ids=repr)
def test_derivatives_match_central_differences(surface):
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(5):
        x = np.array([0.5, 0.0]) + rng.uniform(-0.15, 0.15, 2)
        phi, D, H = surface.phi_terms(x)
        psi, dpsi, ddpsi = surface.psi_terms(x)
        for i in range(2):
            e = np.eye(2)[i] * h
            fp, fm = surface.phi_terms(x + e), surface.phi_terms(x - e)
            assert D[i] == pytest.approx((fp[0] - fm[0]) / (2 * h), rel=1e-6, abs=1e-8)
            np.testing.assert_allclose(H[:, i], (fp[1] - fm[1]) / (2 * h), rtol=1e-5, atol=1e-6)
            pp, pm = surface.psi_terms(x + e), surface.psi_terms(x - e)
            np.testing.assert_allclose(dpsi[:, i], (pp[0] - pm[0]) / (2 * h), rtol=1e-6, atol=1e-8)
            np.testing.assert_allclose(ddpsi[:, :, i], (pp[1] - pm[1]) / (2 * h), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("surface", SURFACES, ids=repr)
def test_signed_distance_and_point_inverse(surface):
    for r in (-0.1, 0.0, 0.3):
        x = surface.point([r])
        assert surface.phi(x) == pytest.approx(0.0, abs=1e-14)
        assert np.linalg.norm(surface.gradient(x)) == pytest.approx(1.0, rel=1e-14)  # |∇Φ| = 1
        np.testing.assert_allclose(surface.coordinates(x), [0.0, r], atol=1e-14)  # r = [Φ; ψ] (8.5)
        # moving along the normal by d changes Φ by d (a signed distance)
        assert surface.phi(x + 0.01 * surface.gradient(x)) == pytest.approx(0.01, rel=1e-9)
        # J_x = [D; dψ/dx] is invertible: r = [Φ; ψ] is a local diffeomorphism (8.6)
        J = np.vstack((surface.gradient(x), surface.psi_terms(x)[1]))
        assert abs(np.linalg.det(J)) > 1e-6


def test_circle_geometry_and_errors():
    c = Circle([0.5, 0.0], 0.2)
    assert c.phi([0.8, 0.0]) == pytest.approx(0.1)  # outside: positive, the distance to the circle
    assert c.phi([0.5, 0.1]) == pytest.approx(-0.1)
    with pytest.raises(ParameterError):
        Circle([0.0, 0.0], 0.0)
    with pytest.raises(ShapeError):
        c.phi([0.1, 0.2, 0.3])
    with pytest.raises(NonFiniteError):
        c.phi([np.nan, 0.0])
    with pytest.raises(ParameterError):
        Plane([0.0, 0.0], [0.0, 0.0])
