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


@pytest.mark.parametrize(("kp", "ki", "qz", "qe"), [(40.0, 400.0, 1e5, 1e5), (8.0, 16.0, 3.0, 0.5)])
def test_kx_equals_the_analytic_lyapunov_solution_of_the_integrator(kp, ki, qz, qe):
    r"""Per joint x = (z, e), A = [[0, 1], [-ki, -kp]], Q = diag(qz, qe): solving A^T P + P A = -Q by
    hand gives P12 = qz / (2 ki), P22 = (P12 + qe / 2) / kp, P11 = ki P22 + kp P12, K_x = [P12, P22]."""
    c = DynamicCompensator.integrator(2, kp, ki)
    P = c.lyapunov(np.array([qz, qz, qe, qe]))  # x_sigma = [z1, z2, e1, e2]
    p12 = qz / (2 * ki)
    p22 = (p12 + qe / 2) / kp
    p11 = ki * p22 + kp * p12
    for j in range(2):
        np.testing.assert_allclose(P[np.ix_([j, 2 + j], [j, 2 + j])], [[p11, p12], [p12, p22]], rtol=1e-10)
    Kx = c.kx_from_lyapunov(np.array([qz, qz, qe, qe]))
    np.testing.assert_allclose(Kx, [[p12, 0.0, p22, 0.0], [0.0, p12, 0.0, p22]], rtol=1e-10, atol=1e-12)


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
    sigma0 = c.reference(z0, e0, de0, np.zeros(2), np.zeros(2))[0]  # = C_z z0 + de0 + D_z e0
    # least squares: the residual sigma(0) is orthogonal to the range of C_z (normal equations) ...
    np.testing.assert_allclose(c.Cz.T @ sigma0, 0.0, atol=1e-12)
    # ... so no other z(0) gives a smaller |sigma(0)|
    for dz in (-0.1, 0.05, 0.3):
        other = c.reference(z0 + dz, e0, de0, np.zeros(2), np.zeros(2))[0]
        assert np.linalg.norm(other) > np.linalg.norm(sigma0)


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


def test_sampled_sliding_variable_follows_the_ode_solution():
    r"""The controller's sigma_k along e(t) = sin(t) a against the closed-form solution of (7.5)-(7.6).

    With z(0) from (7.12) (e(0) = 0, de(0) = a: z(0) = -a / ki) the integrator gives
    z(t) = -a/ki + (1 - cos t) a and sigma(t) = cos(t) a + ki z(t) + kp sin(t) a; the sampled
    compensator (ZOH of e, a left Riemann sum) is within ki * t * dt * |a| / 2 of it.
    """
    from arc_pin.control.controller import ARCController

    kp, ki, dt = 8.0, 16.0, 1e-3
    c = DynamicCompensator.integrator(2, kp, ki)
    a = np.array([0.3, -0.2])
    zero = np.zeros(2)
    ctrl = ARCController(2, lambda t: (zero, zero, zero), c, 1.0, control_dt=dt)
    ctrl.reset(0.0, zero, a)
    for k in range(1500):
        t = k * dt
        ctrl.step(t, np.sin(t) * a, np.cos(t) * a)
        z = -a / ki + (1.0 - np.cos(t)) * a
        sigma = np.cos(t) * a + ki * z + kp * np.sin(t) * a
        np.testing.assert_allclose(ctrl.state()["sigma"], sigma, atol=ki * (t + dt) * dt * 0.5 * 0.3 + 1e-12)
