"""What every command shares: the one-line errors, the controller argument, number types."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from ..controller import ControllerError, load_controller, reference_pid

__all__ = ["BUILTIN", "Failure", "OptionError", "usage_problem", "check_controller_file",
           "controller_from", "emit", "whole_number", "workers_count", "positive_number",
           "add_definition", "add_progress"]


#: Names accepted in place of a controller file.
BUILTIN = {"pid": reference_pid, "reference": reference_pid}


def add_definition(parser) -> None:
    """``--definition``: the benchmark.toml a command reads (every command has it)."""
    parser.add_argument("--definition", help="a benchmark.toml (default: the shipped one)")


def add_progress(parser, shown: str = "a progress line with the time left",
                 quiet: str | None = None, elsewhere: str = "") -> None:
    """``--progress/--no-progress``: ``shown`` on stderr, by default at a terminal
    (``elsewhere`` adds what happens in a pipe); with a ``quiet`` help, ``--quiet`` too."""
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help=f"show {shown} on stderr (default: when it is a terminal"
                             f"{elsewhere})")
    if quiet is not None:
        parser.add_argument("--quiet", action="store_true", help=quiet)


class Failure(Exception):
    """An error already phrased for the user (``robustdesign: error: <text>``)."""


class OptionError(Exception):
    """Bad input phrased as ``<option>: <problem>`` (printed as is, exit 2)."""


def usage_problem(message: str) -> str:
    """argparse's message as ``<option>: <problem>``.

    Examples
    --------
    >>> usage_problem("argument --seed: must be >= 0, got -1")
    '--seed: must be >= 0, got -1'
    >>> usage_problem("the following arguments are required: controller")
    'controller: missing (required)'
    """
    import re

    m = re.match(r"argument ([^:]+): (.*)", message, flags=re.S)
    if m:
        return f"{m[1].split('/')[-1]}: {m[2]}"
    m = re.match(r"the following arguments are required: (.*)", message)
    if m:
        return f"{m[1]}: missing (required)"
    m = re.match(r"unrecognized arguments: (.*)", message)
    if m:
        return f"{m[1]}: unrecognized argument"
    return message


def check_controller_file(spec: str | None) -> None:
    """A controller argument checked before any work: a builtin name or an existing file."""
    if spec is None:
        return
    path = Path(spec)
    if spec.lower() in BUILTIN and not path.exists():
        return
    if path.is_dir():
        raise Failure(f"{spec}: is a folder, not a controller file (.json or .mat, or 'pid')")
    if not path.is_file():
        raise Failure(f"{spec}: no such controller file (looked for {path.resolve()}; "
                       "or give 'pid')")


def controller_from(spec: str, bench):
    if spec.lower() in BUILTIN and not Path(spec).exists():
        return BUILTIN[spec.lower()](bench)
    from ..evaluation.evaluator import check_order

    c = load_controller(spec)
    try:
        c.check_sample_time(bench.control.h)
        check_order(c)
    except ControllerError as exc:
        raise ControllerError(f"{spec}: {exc}") from None
    return c


def emit(text: str) -> None:
    """Print to stdout; a reader that went away (``| head``) is not an error."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        # keep the verdict's exit status; silence the interpreter's final flush
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def whole_number(text: str) -> int:
    """A whole number >= 0 (argparse type; also ``report --box-samples``)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {n}")
    return n


def workers_count(text: str) -> int:
    n = whole_number(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {n}")
    return n


def positive_number(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return x
