import inspect

import numpy as np
import pytest

import arc_pin
from arc_pin import errors
from arc_pin.control import make_controller
from arc_pin.parameters import make_parameter_space
from arc_pin.trajectories import chapter7_trajectory


def test_every_error_derives_from_root():
    classes = [c for _, c in inspect.getmembers(errors, inspect.isclass) if issubclass(c, Exception)]
    assert len(classes) > 10
    for c in classes:
        assert issubclass(c, errors.ArcPinError), c


def test_errors_exported_at_top_level():
    assert arc_pin.ArcPinError is errors.ArcPinError
    assert arc_pin.DivergenceError is errors.DivergenceError


def test_divergence_error_carries_time_and_signal():
    e = errors.DivergenceError("q diverged", t=1.25, signal="q")
    assert (e.t, e.signal) == (1.25, "q")
    assert isinstance(e, RuntimeError)


def test_keyerror_subclasses_print_plain_message():
    e = errors.UnknownControllerError("unknown controller 'X'; expected one of: A, B")
    assert str(e) == "unknown controller 'X'; expected one of: A, B"


# --- issue 10, item 5: every user mistake is a named error ----------------------------------------


def test_step_at_a_nan_time_is_a_non_finite_error(scara):
    traj = chapter7_trajectory()
    c = make_controller("DCARC", scara, traj, force=True)
    qd, dqd, _ = traj(0.0)
    c.reset(0.0, qd, dqd)
    with pytest.raises(errors.NonFiniteError, match="t must be finite"):
        c.step(float("nan"), qd, dqd)


def test_the_regressor_refuses_an_overflow_and_another_models_data(scara, panda):
    space = make_parameter_space(scara, "payload")
    qd, dqd, ddqd = chapter7_trajectory()(0.3)
    data = scara.model.createData()
    with pytest.raises(errors.NonFiniteError, match="overflowed"):
        space.regressor(scara.model, data, qd, np.full(2, 1e200), dqd, ddqd)
    with pytest.raises(errors.ShapeError, match="another model's Data"):
        space.regressor(scara.model, panda.model.createData(), qd, dqd, dqd, ddqd)
    f0, Y = space.regressor(scara.model, data, qd, dqd, dqd, ddqd)  # the good call still works
    assert np.isfinite(Y).all() and Y.shape == (2, space.p)


class _BadAfter:
    """The chapter-7 reference, spoilt after ``t_bad`` [s] (NaN, or a 3-vector position)."""

    nv = 2

    def __init__(self, kind: str, t_bad: float = 5.0):
        self.traj, self.kind, self.t_bad = chapter7_trajectory(), kind, t_bad

    def __call__(self, t):
        qd, dqd, ddqd = self.traj(t)
        if t > self.t_bad:
            qd = qd * np.nan if self.kind == "nan" else np.zeros(3)
        return qd, dqd, ddqd


@pytest.mark.parametrize(("kind", "match"), [("nan", "expected finite"), ("shape", r"expected shape \(2,\)")])
def test_make_controller_checks_every_trajectory_sample_it_takes(scara, kind, match):
    with pytest.raises(errors.TrajectoryError, match=rf"at t=5\.\d+ s: {match}"):
        make_controller("DCARC", scara, _BadAfter(kind), force=True)


def test_the_cli_reports_an_unwritable_output_in_one_line(capsys):
    from arc_pin.cli import main

    assert main(["run", "--robot", "ur5", "--t-final", "0.01", "--json", "/proc/nope/x.json"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "cannot create the folder /proc/nope" in err and "Traceback" not in err
