import numpy as np
import pinocchio as pin
import pytest

from arc_pin._checks import as_gain_matrix, as_vector, effort_limits, finite, symmetric
from arc_pin.errors import GainError, NonFiniteError, ShapeError


def test_as_vector_accepts_lists_and_scalars_for_length_one():
    np.testing.assert_array_equal(as_vector([1, 2, 3], 3, "q"), [1.0, 2.0, 3.0])
    assert as_vector(2.5, 1, "x").shape == (1,)
    a = np.arange(3.0)
    assert as_vector(a, 3, "q") is a  # a float64 array is not copied


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((3, 1)), 1.0])
def test_as_vector_wrong_shape_names_the_expected_shape(bad):
    with pytest.raises(ShapeError, match=r"q must have shape \(3,\)"):
        as_vector(bad, 3, "q")


def test_as_vector_error_class_is_the_callers_for_shape_but_nonfinite_for_nan():
    with pytest.raises(GainError):
        as_vector(np.zeros(2), 3, "K", error=GainError)
    for x in (np.nan, np.inf, -np.inf):
        with pytest.raises(NonFiniteError, match="dq must be finite"):
            as_vector([0.0, x], 2, "dq", error=GainError)


def test_finite_any_shape():
    assert finite("M", np.eye(2)).shape == (2, 2)
    with pytest.raises(NonFiniteError, match="M must be finite"):
        finite("M", [[1.0, np.nan]])


def test_as_gain_matrix_forms_and_errors():
    np.testing.assert_array_equal(as_gain_matrix("K", 2.0, 2), 2 * np.eye(2))
    np.testing.assert_array_equal(as_gain_matrix("K", [1.0, 3.0], 2), np.diag([1.0, 3.0]))
    np.testing.assert_array_equal(as_gain_matrix("K", 0.0, 2, allow_zero=True), np.zeros((2, 2)))
    with pytest.raises(GainError, match="positive definite"):
        as_gain_matrix("K", 0.0, 2)
    with pytest.raises(GainError, match="symmetric"):
        as_gain_matrix("K", [[1.0, 0.5], [0.0, 1.0]], 2)
    with pytest.raises(GainError, match="length 2"):
        as_gain_matrix("K", [1.0, 2.0, 3.0], 2)
    with pytest.raises(GainError, match="finite"):
        as_gain_matrix("K", [1.0, np.nan], 2)
    with pytest.raises(GainError, match="smallest eigenvalue is -1"):
        as_gain_matrix("K", [[0.0, 1.0], [1.0, 0.0]], 2, allow_zero=True)


def test_symmetric_matches_pinocchio_full_mass_matrix():
    model = pin.buildSampleModelManipulator()
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    upper = pin.crba(model, data, q).copy()
    upper[np.tril_indices(model.nv, -1)] = 123.0  # stale lower triangle is ignored
    # oracle: the inertia matrix from the kinetic energy, M = d²T/dv² = Σ_i M e_i via RNEA differences
    M_rnea = np.column_stack(
        [
            pin.rnea(model, data, q, np.zeros(model.nv), e)
            - pin.rnea(model, data, q, np.zeros(model.nv), 0 * e)
            for e in np.eye(model.nv)
        ]
    )
    np.testing.assert_allclose(symmetric(upper), M_rnea, atol=1e-10)


def test_effort_limits_nonpositive_or_nonfinite_mean_unlimited():
    out = effort_limits([10.0, 0.0, -1.0, np.nan, np.inf, 2.5])
    np.testing.assert_array_equal(out, [10.0, np.inf, np.inf, np.inf, np.inf, 2.5])
    raw = np.array([1.0, 0.0])
    effort_limits(raw)
    np.testing.assert_array_equal(raw, [1.0, 0.0])  # the input is not modified
