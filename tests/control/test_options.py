"""ControllerOptions: typed, validated, and the keyword form is the same controller."""

import dataclasses

import numpy as np
import pytest

import arc_pin
from arc_pin.control.options import FIELD_NAMES, ControllerOptions, from_keywords
from arc_pin.control.presets import make_controller
from arc_pin.errors import GainError
from arc_pin.trajectories import chapter7_trajectory


@pytest.fixture(scope="module")
def scara():
    return arc_pin.load_robot("ucb_nsk_scara", viscous=0, coulomb=0)


def test_options_are_frozen_and_unknown_names_list_the_valid_ones():
    o = ControllerOptions(omega_sigma=15.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.omega_sigma = 3.0  # type: ignore[misc]
    with pytest.raises(GainError) as ei:
        from_keywords(o, omega=1.0)
    assert "omega" in str(ei.value) and all(f in str(ei.value) for f in FIELD_NAMES)
    assert from_keywords(o, Gamma=2.0).omega_sigma == 15.0  # keywords go on top of the base


@pytest.mark.parametrize(
    "kw,match",
    [
        (dict(omega_sigma=0.0), "omega_sigma"),
        (dict(delta=-1.0), "delta"),
        (dict(gamma5=float("nan")), "gamma5"),
        (dict(adaptation="fast"), "adaptation"),
        (dict(shape="round"), "shape"),
        (dict(K_sigma=[1.0, np.inf]), "K_sigma"),
    ],
)
def test_values_are_validated_at_construction(kw, match):
    with pytest.raises(GainError, match=match):
        ControllerOptions(**kw)


def test_options_and_keywords_build_the_same_controller(scara):
    traj = chapter7_trajectory()
    kw = dict(K_sigma=[100.0, 8.0], Ks=[60.0, 4.0], delta=200.0, h_f=9.0, Gamma=10.0, theta0=[9.0])
    a = make_controller("DCARC", scara, traj, "payload", **kw)
    b = make_controller("DCARC", scara, traj, "payload", options=ControllerOptions(**kw))
    for attr in ("K_sigma", "K_x", "theta_hat"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))
    np.testing.assert_array_equal(a.robust.Ks, b.robust.Ks)
    q, dq = np.array([0.1, -0.2]), np.array([0.3, 0.1])
    a.reset(0.0, q, dq)
    b.reset(0.0, q, dq)
    np.testing.assert_array_equal(a.step(0.001, q, dq), b.step(0.001, q, dq))


def test_shape_diagonal_is_the_keyword_none(scara):
    assert from_keywords(None, shape=None).given()["shape"] is None
    assert "shape" not in ControllerOptions().given()  # default: the gain inertia
    with pytest.raises(GainError, match="options must be a ControllerOptions"):
        make_controller("DCARC", scara, chapter7_trajectory(), options={"Gamma": 1.0})
