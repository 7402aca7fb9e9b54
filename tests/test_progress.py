"""arc_pin.progress: one bar mechanism; disabled bars draw nothing, a terminal gets a bar."""

import io

from arc_pin import progress


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_track_yields_every_item_in_order_and_draws_nothing_when_off(capsys):
    assert list(progress.track(iter("abc"), "letters", progress=False)) == ["a", "b", "c"]
    assert list(progress.track(range(3), "n", progress=True)) == [0, 1, 2]  # stderr is not a terminal here
    assert capsys.readouterr().err == ""


def test_bar_draws_on_a_terminal_only():
    tty, pipe = _Tty(), io.StringIO()
    for f in (tty, pipe):
        with progress.bar(4, "steps", file=f, mininterval=0) as b:
            b.update(4)
    assert "steps" in tty.getvalue() and "4/4" in tty.getvalue()
    assert pipe.getvalue() == ""
    off = _Tty()
    with progress.bar(4, "steps", progress=False, file=off) as b:
        b.update(4)
    assert off.getvalue() == ""
