"""A progress line on stderr for the long commands, with an estimate of the time left.

:class:`ProgressLine` rewrites one line of a terminal (carriage return, no
new line) with what is being done, the time elapsed and, once some of the
work is done, the time left: ``elapsed x (1 - f) / f`` for the fraction
``f`` done.  It writes nothing when disabled: by default it is enabled only
when the stream is a terminal, so a command piped into a file or another
program stays quiet, and ``--quiet`` silences it at a terminal too.
"""
from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

__all__ = ["ProgressLine", "stages"]


class ProgressLine:
    """One self-rewriting status line.

    Parameters
    ----------
    enabled : bool or None
        None: when ``stream`` is a terminal.
    stream : file, optional
        Default ``sys.stderr``.
    clock : callable
        Seconds (``time.monotonic``); tests give their own.
    interval : float
        Least seconds between two rewrites (the last state is always shown
        by :meth:`note` and :meth:`close`).

    Examples
    --------
    >>> import io
    >>> out, t = io.StringIO(), iter([0.0, 10.0, 10.0])
    >>> line = ProgressLine(True, out, clock=lambda: next(t), interval=0)
    >>> line.update("box analyses 1/4", 0.25)
    >>> out.getvalue().strip()
    'box analyses 1/4 | 10 s, about 30 s left'
    >>> ProgressLine(None, io.StringIO()).enabled      # not a terminal: quiet
    False
    """

    def __init__(self, enabled: bool | None = None, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic, interval: float = 0.2):
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = bool(enabled)
        self.clock, self.interval = clock, interval
        self.t0 = clock()
        self._last = -float("inf")
        self._width = 0

    @classmethod
    def for_command(cls, progress: bool | None, quiet: bool = False) -> "ProgressLine":
        """The line of a command's ``--progress/--no-progress`` and ``--quiet`` options."""
        return cls(False if quiet else progress)

    def restart(self) -> None:
        """Count the elapsed time (and so the estimate) from now: a new stage."""
        self.t0 = self.clock()

    def update(self, text: str, fraction: float | None = None) -> None:
        """Show ``text``, the time elapsed and, given the ``fraction`` done, the time left."""
        if not self.enabled:
            return
        now = self.clock()
        if now - self._last < self.interval and not (fraction is not None and fraction >= 1):
            return
        self._last = now
        elapsed = now - self.t0
        tail = f"{elapsed:.0f} s"
        if fraction is not None and 0.02 <= fraction < 1:
            tail += f", about {_seconds(elapsed * (1 - fraction) / fraction)} left"
        self._write(f"{text} | {tail}")

    def note(self, text: str) -> None:
        """A line that stays (the progress line is cleared first, then shown again later)."""
        if not self.enabled:
            return
        self._clear()
        self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Clear the line."""
        if self.enabled:
            self._clear()
            self.stream.flush()

    def _write(self, line: str) -> None:
        pad = max(0, self._width - len(line))
        self.stream.write("\r" + line + " " * pad)
        self.stream.flush()
        self._width = len(line)

    def _clear(self) -> None:
        if self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self._width = 0


def _seconds(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min"


def stages(line: ProgressLine, weights: dict[str, float]) -> Callable[[str, float], None]:
    """A ``progress(stage, fraction_of_stage)`` callback over weighted stages.

    The overall fraction done is the weights of the finished stages (in the
    order given) plus the current one's share; an unknown stage shows its
    name without an estimate.

    Examples
    --------
    >>> import io
    >>> out, t = io.StringIO(), iter([0.0, 4.0])
    >>> tick = stages(ProgressLine(True, out, clock=lambda: next(t), interval=0),
    ...               {"screen": 1.0, "search": 3.0})
    >>> tick("search", 0.0)
    >>> out.getvalue().strip()
    'search | 4 s, about 12 s left'
    """
    names = list(weights)
    total = float(sum(weights.values()))

    def progress(stage: str, fraction: float = 0.0) -> None:
        if stage not in weights:
            line.update(stage)
            return
        before = sum(weights[n] for n in names[:names.index(stage)])
        line.update(stage, (before + weights[stage] * min(max(fraction, 0.0), 1.0)) / total)

    return progress
