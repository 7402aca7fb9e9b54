"""Dynamic sliding mode (7.5)-(7.12): realizations, Lyapunov gain, initialization, discretization."""

import numpy as np
import pytest
import scipy.linalg

from arc_pin.control.sliding import DynamicCompensator, solve_lyapunov
from arc_pin.errors import GainError, ShapeError


def _transfer(comp: DynamicCompensator, s: complex) -> np.ndarray:
    """G_c(s) = C_z (sI - A_z)^-1 B_z + D_z (7.8)."""
    if comp.nc == 0:
        return comp.Dz.astype(complex)
    return comp.Cz @ np.linalg.solve(s * np.eye(comp.nc) - comp.Az, comp.Bz) + comp.Dz


def test_integrator_realizations_have_the_same_sliding_dynamics():
    a = DynamicCompensator.integrator(2, 40.0, 400.0)
    b = DynamicCompensator.integrator(2, 40.0, 400.0, realization="dissertation")
    for s in (0.3j, 1.0 + 2.0j, 20.0, 100.0j):
        np.testing.assert_allclose(_transfer(a, s), _transfer(b, s), rtol=1e-12)
        # Remark 21: G_sigma^-1(s) = s / (s^2 + kp s + ki)
        G = s * np.eye(2) + _transfer(a, s)
        np.testing.assert_allclose(np.linalg.inv(G), s / (s * s + 40 * s + 400) * np.eye(2), rtol=1e-12)


def test_a_sigma_blocks_and_hurwitz():
    c = DynamicCompensator.integrator(3, [10.0, 20.0, 30.0], [25.0, 100.0, 225.0])
    assert c.A_sigma.shape == (6, 6)
    np.testing.assert_array_equal(c.A_sigma[:3, 3:], c.Bz)
    np.testing.assert_array_equal(c.A_sigma[3:, :3], -c.Cz)
    np.testing.assert_array_equal(c.A_sigma[3:, 3:], -c.Dz)
    assert np.all(np.linalg.eigvals(c.A_sigma).real < 0)
    np.testing.assert_array_equal(c.B_sigma, np.vstack([np.zeros((3, 3)), np.eye(3)]))
    np.testing.assert_array_equal(c.C_sigma @ np.arange(6.0), np.arange(3.0, 6.0))


def test_lyapunov_solution_and_kx():
    rng = np.random.default_rng(3)
    c = DynamicCompensator.integrator(2, 40.0, 400.0)
    M = rng.normal(size=(4, 4))
    Q = M @ M.T + 4 * np.eye(4)
    P = c.lyapunov(Q)
    np.testing.assert_allclose(c.A_sigma.T @ P + P @ c.A_sigma, -Q, atol=1e-8 * np.abs(Q).max())
    assert np.linalg.eigvalsh(P).min() > 0
    np.testing.assert_allclose(c.kx_from_lyapunov(Q), c.B_sigma.T @ P)


def test_printed_dcarc_kx_is_the_lyapunov_gain_of_the_int_e_realization():
    # Q_sigma = diag{1e5, 1e4} per joint on (z, e) (section 7.4.2, U10 of docs/readings.md)
    c = DynamicCompensator.integrator(2, 40.0, 400.0)
    Kx = c.kx_from_lyapunov(np.array([1e5, 1e4, 1e5, 1e4]))
    printed = np.array([[120.0, 0.0, 1250.0, 0.0], [0.0, 12.0, 0.0, 125.0]])
    np.testing.assert_allclose(Kx, printed, rtol=0.05, atol=1e-9)


def test_plain_compensator_lyapunov_is_q_over_2dz():
    c = DynamicCompensator.plain(2, 20.0)
    assert c.nc == 0
    Kx = c.kx_from_lyapunov(np.array([1e5, 1e4]))
    np.testing.assert_allclose(Kx, np.diag([2500.0, 250.0]))  # DCAL's printed K_x


@pytest.mark.parametrize("realization", ["z_int_e", "dissertation"])
def test_initial_state_zeroes_sigma(realization):
    rng = np.random.default_rng(0)
    c = DynamicCompensator.integrator(3, 10.0, 25.0, realization=realization)
    for _ in range(5):
        e0, de0 = rng.normal(size=3), rng.normal(size=3)
        z0 = c.initial_state(e0, de0)
        sigma, _, _ = c.reference(z0, e0, de0, np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(sigma, 0.0, atol=1e-12)


def test_initial_state_least_squares_for_a_non_square_cz():
    # n_c = 1 state for 2 joints: C_z (2x1) has full column rank; the residual of (7.12) is minimal
    c = DynamicCompensator(2, np.diag([5.0, 5.0]), Az=[[-1.0]], Bz=[[1.0, 1.0]], Cz=[[1.0], [2.0]])
    e0, de0 = np.array([0.1, -0.2]), np.array([0.3, 0.4])
    z0 = c.initial_state(e0, de0)
    rhs = -de0 - c.Dz @ e0
    np.testing.assert_allclose(z0, np.linalg.lstsq(c.Cz, rhs, rcond=None)[0])


def test_reference_acceleration_is_the_derivative_of_the_reference_velocity():
    # along e(t) = sin(t) a, z(t) = int e (the z_int_e realization), d/dt qr' = qr''
    c = DynamicCompensator.integrator(2, 8.0, 16.0)
    a = np.array([0.3, -0.2])

    def signals(t):
        e, de = np.sin(t) * a, np.cos(t) * a
        z = (1.0 - np.cos(t)) * a  # int_0^t e with B_z = I
        dqd, ddqd = np.array([2 * t, 2 * np.cos(2 * t)]), np.array([2.0, -4 * np.sin(2 * t)])
        return c.reference(z, e, de, dqd, ddqd)

    h = 1e-6
    for t in (0.2, 1.0, 2.5):
        _, dqr_p, _ = signals(t + h)
        _, dqr_m, _ = signals(t - h)
        _, _, ddqr = signals(t)
        np.testing.assert_allclose((dqr_p - dqr_m) / (2 * h), ddqr, rtol=1e-6, atol=1e-7)


def test_zoh_discretization():
    c = DynamicCompensator.integrator(2, 40.0, 400.0)
    Ad, Bd = c.discretize(1e-3)
    np.testing.assert_allclose(Ad, np.eye(2))
    np.testing.assert_allclose(Bd, 1e-3 * c.Bz)
    g = DynamicCompensator(1, [[3.0]], Az=[[-2.0]], Bz=[[1.0]], Cz=[[4.0]])
    Ad, Bd = g.discretize(0.1)
    np.testing.assert_allclose(Ad, scipy.linalg.expm([[-0.2]]))
    np.testing.assert_allclose(Bd, (1 - np.exp(-0.2)) / 2.0)


def test_bad_compensators():
    with pytest.raises(GainError, match="stable"):
        DynamicCompensator.plain(2, -1.0)
    with pytest.raises(GainError):
        DynamicCompensator.integrator(2, 0.0, 1.0)
    with pytest.raises(ShapeError, match=r"\(2, 2\)"):
        DynamicCompensator(2, np.ones((3, 3)))
    with pytest.raises(GainError, match="together"):
        DynamicCompensator(2, 1.0, Az=np.zeros((2, 2)))
    with pytest.raises(GainError, match="positive definite"):
        solve_lyapunov(-np.eye(2), -np.eye(2))
    with pytest.raises(GainError, match="Hurwitz"):
        solve_lyapunov(np.eye(2), np.eye(2))
