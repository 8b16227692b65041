"""The one progress helper: plain lines when stderr is not a terminal (at most one per interval, plus the last),
nothing when disabled, and stdout never touched."""
from __future__ import annotations

import io

from magsat_ros.core import progress as P


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_plain_mode_prints_at_most_one_line_per_interval_and_the_last(monkeypatch) -> None:
    clock = _Clock()
    monkeypatch.setattr(P.time, "perf_counter", clock)
    out = io.StringIO()
    with P.Progress("magsat sim", total=1.0, stream=out, plain_every_s=5.0) as p:
        for k in range(101):                 # 100 updates over 10 s: lines at 0, 5, 10 s
            clock.t = 0.1 * k
            p.update(done=k / 100)
        clock.t = 10.05
        p.update(done=1.0, text="done")      # within 5 s of the last line: held, then printed by close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 4, lines
    assert lines[0].startswith("magsat sim   0.0% [    0.0 s]")
    assert lines[-1] == "magsat sim 100.0% [   10.1 s] done"


def test_disabled_prints_nothing_and_notes_stay_in_plain_mode(capsys) -> None:
    out = io.StringIO()
    with P.Progress("x", stream=out, enabled=False) as p:
        p("a message")
        p(0.5)
        p.note("an event")
    assert out.getvalue() == ""
    out = io.StringIO()
    with P.Progress("x", stream=out) as p:
        p.note("case 1/2 done")
    assert out.getvalue() == "case 1/2 done\n"
    assert capsys.readouterr().out == ""
