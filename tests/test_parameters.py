"""Parameter spaces: f0 + Y θ reproduces the plant's dynamics (armature, friction) for every preset."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin.dynamics import coriolis_matrix, dynamic_parameters, full_regressor, mass_matrix
from arc_pin.errors import ParameterError, ShapeError
from arc_pin.parameters import PRESETS, ParameterSpace, make_parameter_space

ROBOTS = ("scara", "ur5", "panda")
PA = np.array([3.1623, 0.1062, 0.17285])  # (7.80) robot parameters [kg·m²]
CP = np.array([0.194, 0.0644, 0.0864])  # (7.80) payload coefficients [m²]


def _plant(robot):
    """Robot with payload, armature and friction: every column of the full regressor matters."""
    r = robot.with_payload_mass(1.3)
    m = r.model
    if robot.name != "ucb_nsk_scara":
        m.armature[:] = np.linspace(0.05, 0.2, m.nv)
    m.damping[:] = np.linspace(0.2, 0.9, m.nv)
    m.friction[:] = np.linspace(0.3, 1.5, m.nv)
    return r


def _dynamics(m, d, q, dq, dqr, ddqr):
    """M q̈r + C(q, q̇) q̇r + G + friction at q̇r (armature inside crba's M)."""
    return (
        mass_matrix(m, d, q) @ ddqr
        + coriolis_matrix(m, d, q, dq) @ dqr
        + pin.computeGeneralizedGravity(m, d, q)
        + m.damping * dqr
        + m.friction * np.sign(dqr)
    )


def _states(model, rng, n=4):
    for _ in range(n):
        q = pin.randomConfiguration(model)
        yield (q, *rng.standard_normal((3, model.nv)))


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("kind", PRESETS)
def test_nominal_regressor_reproduces_the_plant(request, name, kind, rng):
    robot = _plant(request.getfixturevalue(name))
    if kind == "scara_p" and robot.nv != 2:
        with pytest.raises(ParameterError):
            make_parameter_space(robot, kind)
        return
    space = make_parameter_space(robot, kind)
    m = robot.model
    d = m.createData()
    assert space.P.shape == (space.n_phi, space.p) and space.n_phi == dynamic_parameters(m).size
    for q, dq, dqr, ddqr in _states(m, rng):
        f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
        assert f0.shape == (m.nv,) and Y.shape == (m.nv, space.p)
        np.testing.assert_allclose(f0 + Y @ space.nominal, _dynamics(m, d, q, dq, dqr, ddqr), atol=1e-9)
        # at the actual velocity: rnea (armature included) + friction
        f0, Y = space.regressor(m, d, q, dq, dq, ddqr)
        np.testing.assert_allclose(
            f0 + Y @ space.nominal,
            pin.rnea(m, d, q, dq, ddqr) + m.damping * dq + m.friction * np.sign(dq),
            atol=1e-9,
        )


@pytest.mark.parametrize("kind", ["payload", "links", "friction", "payload_inertial"])
def test_regressor_is_affine_in_theta(panda, kind, rng):
    robot = _plant(panda)
    space = make_parameter_space(robot, kind)
    m = robot.model
    d = m.createData()
    theta = space.lower + rng.uniform(size=space.p) * (space.upper - space.lower)
    for q, dq, dqr, ddqr in _states(m, rng, 2):
        f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
        W = full_regressor(m, d, q, dq, dqr, ddqr)
        np.testing.assert_allclose(f0 + Y @ theta, W @ space.phi(theta), atol=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_payload_mass_column_is_the_torque_derivative(request, name, rng):
    """d(torque)/d(m_p): the plant with m_p = 2.5 kg minus the one with 0.5 kg, over 2 kg."""
    robot = request.getfixturevalue(name)
    space = make_parameter_space(robot, "payload")
    lo, hi = robot.with_payload_mass(0.5).model, robot.with_payload_mass(2.5).model
    dlo, dhi = lo.createData(), hi.createData()
    for q, dq, dqr, ddqr in _states(lo, rng):
        _, Y = space.regressor(lo, dlo, q, dq, dqr, ddqr)
        dtau = (_dynamics(hi, dhi, q, dq, dqr, ddqr) - _dynamics(lo, dlo, q, dq, dqr, ddqr)) / 2.0
        np.testing.assert_allclose(Y[:, 0], dtau, atol=1e-10)


def test_scara_payload_space_is_chapter_7(scara, rng):
    """θ = m_p, Ωθ = (−1e-5, 10 + 1e-5); f0 = pa·W, Y = c·W with W1, W2, W3 of (7.80)."""
    space = make_parameter_space(scara, "payload", include_friction=False)
    assert space.names == ("m_p",)
    np.testing.assert_allclose([space.lower[0], space.upper[0]], [-1e-5, 10 + 1e-5], rtol=0, atol=1e-15)
    assert space.nominal[0] == 0.0
    m = scara.model
    d = m.createData()
    for q, dq, dqr, ddqr in _states(m, rng, 6):
        c, s = np.cos(q[1]), np.sin(q[1])
        W1 = np.array([ddqr[0], 0.0])
        W2 = np.array([ddqr[1], ddqr[0] + ddqr[1]])
        W3 = np.array(
            [
                c * (2 * ddqr[0] + ddqr[1]) - s * (dq[1] * dqr[0] + (dq[0] + dq[1]) * dqr[1]),
                c * ddqr[0] + s * dq[0] * dqr[0],
            ]
        )
        Wm = np.column_stack([W1, W2, W3])
        f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
        np.testing.assert_allclose(f0, Wm @ PA, atol=1e-12)
        np.testing.assert_allclose(Y[:, 0], Wm @ CP, atol=1e-12)


def test_scara_p_space_is_the_lumped_parameters(scara, rng):
    for mp in (0.0, 1.0, 9.0):
        robot = scara.with_payload_mass(mp)
        space = make_parameter_space(robot, "scara_p", include_friction=False)
        assert space.names == ("p1", "p2", "p3")
        np.testing.assert_allclose(space.nominal, PA + CP * mp, atol=1e-12)
    m = robot.model
    d = m.createData()
    theta = np.array([3.694, 0.353, 0.363])  # chapter 8's true values
    for q, dq, dqr, ddqr in _states(m, rng):
        c, s = np.cos(q[1]), np.sin(q[1])
        M = np.array(
            [[theta[0] + 2 * theta[2] * c, theta[1] + theta[2] * c], [theta[1] + theta[2] * c, theta[1]]]
        )
        C = np.array([[-theta[2] * dq[1] * s, -theta[2] * (dq[0] + dq[1]) * s], [theta[2] * dq[0] * s, 0]])
        f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
        np.testing.assert_allclose(f0 + Y @ theta, M @ ddqr + C @ dqr, atol=1e-12)


def test_links_bounds_use_relative_margin_and_absolute_floor(ur5):
    space = make_parameter_space(ur5, "links", margin=0.2, floor=1e-3)
    nom = space.nominal
    np.testing.assert_allclose(nom, dynamic_parameters(ur5.model)[: space.p])
    half = np.maximum(0.2 * np.abs(nom), 1e-3)
    np.testing.assert_allclose(space.upper - nom, half)
    np.testing.assert_allclose(nom - space.lower, half)
    assert np.any(nom == 0.0) and np.all(space.lower < space.upper)


@pytest.mark.parametrize("name", ROBOTS)
def test_base_parameters_reproduce_torques_at_fresh_states(request, name):
    robot = _plant(request.getfixturevalue(name))
    space = make_parameter_space(robot, "base", seed=1)
    m = robot.model
    d = m.createData()
    assert space.p == space.info["rank"] < space.info["n_columns"]
    rng = np.random.default_rng(99)  # states never seen by the decomposition
    for q, dq, dqr, ddqr in _states(m, rng, 6):
        f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
        np.testing.assert_allclose(f0 + Y @ space.nominal, _dynamics(m, d, q, dq, dqr, ddqr), atol=1e-8)
    # the base columns are independent: the stacked Y has full column rank
    Ys = np.vstack([space.regressor(m, d, *s)[1] for s in _states(m, rng, 40)])
    Ys /= np.linalg.norm(Ys, axis=0)  # columns of very different scales
    assert np.linalg.matrix_rank(Ys) == space.p


def test_scara_base_parameters_are_five(scara):
    """Vertical axes: p1, p2, p3, link 2's first moment across the link, and joint 2's armature."""
    assert make_parameter_space(scara, "base").p == 5


def test_friction_space_columns_and_nonnegative_bounds(scara, rng):
    space = make_parameter_space(scara, "friction")
    assert space.names == ("joint_1.viscous", "joint_2.viscous", "joint_1.coulomb", "joint_2.coulomb")
    np.testing.assert_allclose(space.nominal, [1.0, 0.3, 3.0, 1.0])
    assert np.all(space.lower >= 0)
    m = scara.model
    d = m.createData()
    q, dq, dqr, ddqr = next(_states(m, rng, 1))
    _, Y = space.regressor(m, d, q, dq, dqr, ddqr)
    np.testing.assert_array_equal(Y, np.hstack([np.diag(dqr), np.diag(np.sign(dqr))]))


@pytest.mark.parametrize("name", ROBOTS)
def test_the_models_friction_error_is_dissipative_along_sigma(request, name, rng):
    """The plant's friction at the true q̇ minus the model's at q̇r opposes σ = q̇ − q̇r, per joint.

    The term the law leaves to its Lyapunov derivative (7.25), −σᵀ(F(q̇) − F(q̇r)), is then ≤ 0
    (parameters.map_columns). The plant's friction is PinocchioPlant.friction_torque, the law's model
    f0 + Y θ at the true θ minus the rigid-body part M q̈r + C q̇r + G.
    """
    from arc_pin.simulation.plants.pinocchio import PinocchioPlant

    robot = _plant(request.getfixturevalue(name))
    m = robot.model
    d = m.createData()
    plant = PinocchioPlant(robot)
    space = make_parameter_space(robot, "friction")
    for q, dq, dqr, ddqr in _states(m, rng, 8):
        f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
        rigid = mass_matrix(m, d, q) @ ddqr + coriolis_matrix(m, d, q, dq) @ dqr
        model_friction = f0 + Y @ space.nominal - rigid - pin.computeGeneralizedGravity(m, d, q)
        residual = plant.friction_torque(dq) - model_friction
        assert np.all((dq - dqr) * residual >= -1e-9), (dq - dqr) * residual
        assert np.max(np.abs(residual)) > 0.1  # the two velocities differ: a real residual


def test_value_object_is_read_only_and_with_bounds_copies(scara):
    space = make_parameter_space(scara, "payload")
    for arr in (space.nominal, space.lower, space.upper, space.phi0, space.P):
        with pytest.raises(ValueError):
            arr[...] = 0
    new = space.with_bounds(lower=[0.0], upper=[12.0], nominal=[9.0])
    assert (new.lower[0], new.upper[0], new.nominal[0]) == (0.0, 12.0, 9.0)
    assert space.upper[0] == pytest.approx(10.00001)
    assert new.contains([5.0]) and not new.contains([13.0])
    assert make_parameter_space(scara, new) is new


def test_space_rejects_a_mismatched_model(scara, ur5, rng):
    space = make_parameter_space(scara, "payload")
    m = ur5.model
    q, dq, dqr, ddqr = next(_states(m, rng, 1))
    with pytest.raises(ShapeError, match="expects nv=2"):
        space.regressor(m, m.createData(), q, dq, dqr, ddqr)
    with pytest.raises(ShapeError):
        make_parameter_space(ur5, space)


def test_custom_space_from_arrays(panda, rng):
    """A user-built space: only the payload-link mass uncertain, on the raw phi layout."""
    phi = dynamic_parameters(panda.model)
    P = np.zeros((phi.size, 1))
    P[60, 0] = 1.0  # mass of body 7
    phi0 = phi.copy()
    phi0[60] = 0.0
    space = ParameterSpace(["m7"], [phi[60]], [0.0], [5.0], phi0, P, nv=7)
    m = panda.model
    d = m.createData()
    q, dq, dqr, ddqr = next(_states(m, rng, 1))
    f0, Y = space.regressor(m, d, q, dq, dqr, ddqr)
    np.testing.assert_allclose(f0 + Y @ space.nominal, _dynamics(m, d, q, dq, dqr, ddqr), atol=1e-10)


@pytest.mark.parametrize("kind", ["payload", "links", "base", "friction", "payload_inertial"])
def test_unchecked_hot_path_equals_checked(panda, kind, rng):
    robot = _plant(panda)
    space = make_parameter_space(robot, kind)
    m = robot.model
    d = m.createData()
    for q, dq, dqr, ddqr in _states(m, rng, 2):
        a = space.regressor(m, d, q, dq, dqr, ddqr)
        b = space.regressor(m, d, q, dq, dqr, ddqr, check=False)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
