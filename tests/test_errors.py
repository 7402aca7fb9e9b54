import inspect

import arc_pin
from arc_pin import errors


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
