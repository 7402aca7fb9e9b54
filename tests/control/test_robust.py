"""Robust terms: conditions (2.15) i/ii (scalar) and (7.18) i/ii (vector) on sampled inputs."""

import numpy as np
import pytest

from arc_pin.control.robust import (
    KAPPA,
    BoundaryLayer,
    ModifiedBoundaryLayer,
    TanhRobust,
    continuous_modification,
    sat,
    smooth_modification,
)

RNG = np.random.default_rng(1996)
Z = np.concatenate([RNG.normal(0, 1, 4000) * 10.0 ** RNG.uniform(-6, 2, 4000), [0.0, 1e-12, -1e-12]])
H = np.concatenate([np.abs(RNG.normal(0, 1, 4000)) * 10.0 ** RNG.uniform(-3, 3, 4000), [0.0, 1.0, 5.0]])


def test_kappa_is_the_max_of_u_minus_u_tanh_u():
    u = np.linspace(0, 10, 200001)
    assert np.max(u - u * np.tanh(u)) == pytest.approx(KAPPA, abs=1e-4)


@pytest.mark.parametrize("term", [continuous_modification, smooth_modification])
@pytest.mark.parametrize("eps", [1e-3, 0.1, 2.5])
def test_scalar_conditions_2_15(term, eps):
    phi = term(Z, H, eps)
    assert np.all(Z * phi >= 0.0)  # (i)
    assert np.all(H * np.abs(Z) - Z * phi <= eps * (1 + 1e-12))  # (ii)


def test_sat():
    assert np.array_equal(sat(np.array([-3.0, -0.5, 0.0, 0.5, 3.0])), [-1.0, -0.5, 0.0, 0.5, 1.0])


def _vectors(n):
    s = RNG.normal(0, 1, (3000, n)) * 10.0 ** RNG.uniform(-6, 2, (3000, 1))
    return np.vstack([s, np.zeros((1, n))])


@pytest.mark.parametrize("n", [1, 2, 6])
def test_vector_conditions_7_18(n):
    K = RNG.normal(0, 1, (n, n))
    Ks = K @ K.T + 0.1 * np.eye(n)
    terms = [
        BoundaryLayer(0.05, 2.0),
        BoundaryLayer(3.0, 0.1),
        TanhRobust(0.02),
        TanhRobust(np.linspace(0.01, 1, n)),
        ModifiedBoundaryLayer(Ks, 0.3),
        ModifiedBoundaryLayer(np.diag(Ks), 1.0, eps1=0.1, eps2=2.0),
    ]
    S = _vectors(n)
    hs = np.abs(RNG.normal(0, 1, S.shape[0])) * 10.0 ** RNG.uniform(-2, 3, S.shape[0])
    for term in terms:
        eps = term.epsilon(n=n) if isinstance(term, TanhRobust) else term.epsilon()
        for sigma, h in zip(S, hs, strict=True):
            hb = term(sigma, h)
            assert sigma @ hb <= 1e-12 * max(1.0, h * np.linalg.norm(sigma))  # (i)
            assert h * np.linalg.norm(sigma) + sigma @ hb <= eps * (1 + 1e-9) + 1e-12  # (ii)


def test_modified_boundary_layer_is_continuous_at_both_boundaries():
    Ks = np.diag([3.0, 1.0])
    m = ModifiedBoundaryLayer(Ks, 0.5, eps1=1.0, eps2=0.5)
    h = 2.0
    dh = 0.5 / (h + 1.0)
    d = np.array([0.6, 0.8])
    for r in (dh, 1.5 * dh):
        a, b = m(d * r * (1 - 1e-9), h), m(d * r * (1 + 1e-9), h)
        assert np.allclose(a, b, atol=1e-7)


def test_bad_parameters():
    with pytest.raises(ValueError):
        BoundaryLayer(0.0)
    with pytest.raises(ValueError):
        TanhRobust(-1.0)
    with pytest.raises(ValueError):
        ModifiedBoundaryLayer(np.eye(2), 0.0)
