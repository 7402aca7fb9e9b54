"""arc_pin.progress: one bar mechanism; off draws nothing, on draws, None follows whether stderr is a tty."""

import io
import sys

from arc_pin import progress


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_track_yields_every_item_in_order_and_draws_nothing_when_off(capsys):
    assert list(progress.track(iter("abc"), "letters", progress=False)) == ["a", "b", "c"]
    assert list(progress.track(range(3), "n")) == [0, 1, 2]  # None: stderr is captured, not a terminal
    assert capsys.readouterr().err == ""


def test_enabled_follows_the_terminal_only_when_none(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Tty())
    assert progress.enabled(None) and progress.enabled(True) and not progress.enabled(False)
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not progress.enabled(None) and progress.enabled(True)
    assert progress.bar(3, "x", progress=None) is None


def test_a_drawn_bar_counts_every_item():
    out = _Tty()
    assert list(progress.track(range(4), "steps", progress=True, file=out, mininterval=0)) == [0, 1, 2, 3]
    assert "steps" in out.getvalue() and "4/4" in out.getvalue()
