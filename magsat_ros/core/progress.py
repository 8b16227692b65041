"""Progress of a long command (sim, launch, flight, diagnose, validate-diagnosis, campaign, soak, paper), one helper
for all of them.

On a terminal it is a rich live line on stderr (a bar when the total is known, the elapsed time, the command's
own text), removed when the command ends. When stderr is not a terminal (a log file, CI, a pipe) it prints plain
lines instead, at most one every ``plain_every_s`` seconds plus the last one, so logs stay short. Disabled
(``--json``, ``--quiet``) it prints nothing. The command's results never go through it: they go to stdout.
"""
from __future__ import annotations

import sys
import time
from typing import IO, Any

__all__ = ["Progress"]


class Progress:
    """``with Progress("magsat sim", total=1.0) as p: p.update(done=0.5, text="day 3")``; ``p(text)`` or
    ``p(fraction)`` is the same call, for code that takes a progress callback."""

    def __init__(self, label: str, total: float | None = None, enabled: bool = True, stream: IO[str] | None = None,
                 plain_every_s: float = 5.0) -> None:
        self.label = label
        self.total = total
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.plain_every_s = plain_every_s
        self.t0 = time.perf_counter()
        self._last_plain = -float("inf")
        self._pending: str | None = None
        self._live: Any = None
        self._task: Any = None
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        if enabled and self.tty:
            from rich.console import Console
            from rich.progress import BarColumn, Progress as RichProgress, TextColumn, TimeElapsedColumn

            cols: list[Any] = [TextColumn(label)]
            if total is not None:
                cols += [BarColumn(), TextColumn("{task.percentage:>5.1f}%")]
            cols += [TimeElapsedColumn(), TextColumn("{task.fields[text]}")]
            self._live = RichProgress(*cols, console=Console(file=self.stream), transient=True)
            self._live.start()
            self._task = self._live.add_task(label, total=total, text="")

    @property
    def live(self) -> bool:
        """True while the rich live line is shown (a terminal): other output should go through ``note``."""
        return self._live is not None

    # ---------------------------------------------------------------- updates
    def update(self, done: float | None = None, text: str = "", total: float | None = None) -> None:
        """Set the amount done (of ``total``, which may be given or changed here) and/or the text shown."""
        if total is not None:
            self.total = total
        if not self.enabled:
            return
        if self._live is not None:
            kw: dict[str, Any] = {"text": text}
            if done is not None:
                kw["completed"] = done
            if total is not None:
                kw["total"] = total
            self._live.update(self._task, **kw)
            return
        line = self._plain_line(done, text)
        now = time.perf_counter()
        if now - self._last_plain >= self.plain_every_s:
            self._write(line)
            self._last_plain, self._pending = now, None
        else:
            self._pending = line

    def __call__(self, msg: Any) -> None:
        if isinstance(msg, float):
            self.update(done=msg * (self.total if self.total is not None else 1.0))
        else:
            self.update(text=str(msg))

    def note(self, line: str) -> None:
        """A line that stays (an event the user should see), printed above the live line."""
        if not self.enabled:
            return
        if self._live is not None:
            self._live.console.print(line, markup=False, highlight=False)
        else:
            self._write(line)

    def close(self) -> None:
        if self._live is not None:
            self._live.stop()
            self._live = None
        elif self.enabled and self._pending is not None:
            self._write(self._pending)
            self._pending = None

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ---------------------------------------------------------------- plain mode
    def _plain_line(self, done: float | None, text: str) -> str:
        parts = [self.label]
        if done is not None and self.total:
            parts.append(f"{100.0 * done / self.total:5.1f}%")
        parts.append(f"[{time.perf_counter() - self.t0:7.1f} s]")
        if text:
            parts.append(text)
        return " ".join(parts)

    def _write(self, line: str) -> None:
        self.stream.write(line + "\n")
        self.stream.flush()
