"""The progress line of the long commands: at a terminal only, with the time left.

The estimate is checked against the arithmetic it promises (elapsed x (1 -
f) / f on a given clock); the commands are checked to write it only when
asked or at a terminal, and to print the same result and exit status
either way.
"""
from __future__ import annotations

import io

import pytest

from robustdesign.cli import main
from robustdesign.progress import ProgressLine, stages


class _Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_the_time_left_is_elapsed_times_the_share_still_to_do():
    clock, out = _Clock(), io.StringIO()
    line = ProgressLine(True, out, clock=clock, interval=0)
    clock.t += 30.0
    line.update("step", 0.25)                # 30 s for a quarter: 90 s to go
    assert out.getvalue().endswith("step | 30 s, about 90 s left")
    clock.t += 170.0
    line.update("step", 0.8)                 # 200 s for 80 %: 50 s to go
    assert out.getvalue().endswith("step | 200 s, about 50 s left")
    line.restart()
    clock.t += 600.0
    line.update("next", 0.5)                 # from the restart: 600 s more, 10 min
    assert out.getvalue().endswith("next | 600 s, about 10 min left")


def test_weighted_stages_give_the_overall_share():
    clock, out = _Clock(), io.StringIO()
    tick = stages(ProgressLine(True, out, clock=clock, interval=0), {"a": 1.0, "b": 3.0})
    clock.t += 10.0
    tick("b", 0.5)                           # (1 + 1.5) / 4 = 0.625 done after 10 s
    assert out.getvalue().endswith(f"b | 10 s, about {10 * 0.375 / 0.625:.0f} s left")
    tick("unknown stage")
    assert out.getvalue().rstrip(" ").endswith("unknown stage | 10 s")   # padded over the last


def test_quiet_in_a_pipe_and_when_asked():
    pipe = io.StringIO()
    line = ProgressLine(None, pipe, interval=0)
    line.update("x", 0.5)
    line.note("kept")
    line.close()
    assert pipe.getvalue() == ""
    tty = _Tty()
    assert ProgressLine(None, tty).enabled and not ProgressLine(False, tty).enabled
    line = ProgressLine(True, tty, clock=_Clock(), interval=0)
    line.update("working", 0.5)
    line.note("a warning")                   # the line is cleared before, not mixed in
    assert tty.getvalue().endswith("\r" + " " * len("working | 0 s, about 0 s left") +
                                   "\ra warning\n")


ROBUST = ["robust", "pid", "--set", "M1", "--box", "k1=0.02", "--samples", "4", "--runs", "1",
          "--no-certify"]


@pytest.mark.parametrize("flags", [[], ["--progress", "--quiet"], ["--no-progress"]])
def test_robust_writes_no_progress_when_not_asked(capsys, flags):
    rc = main(ROBUST + ["--json"] + flags)
    err = capsys.readouterr().err
    assert rc in (0, 1) and "\r" not in err and "left" not in err


def test_robust_progress_changes_neither_output_nor_exit_status(capsys, monkeypatch):
    # every stage drawn, however fast the machine: the line's 0.2 s throttle off
    monkeypatch.setattr(ProgressLine, "for_command", classmethod(
        lambda cls, progress, quiet=False: cls(False if quiet else progress, interval=0)))
    rc_quiet = main(ROBUST + ["--json", "--no-progress"])
    quiet = capsys.readouterr()
    rc_shown = main(ROBUST + ["--json", "--progress"])
    shown = capsys.readouterr()
    assert rc_quiet == rc_shown == 1          # the PID violates the M1 rule on this box
    import json

    a, b = json.loads(quiet.out), json.loads(shown.out)
    for doc in (a, b):
        doc["linear"].pop("seconds"), doc["nonlinear"].pop("seconds")
    assert a == b
    assert "\r" in shown.err and "screen" in shown.err and "nonlinear runs" in shown.err
    assert shown.err.endswith("\r")           # cleared at the end
