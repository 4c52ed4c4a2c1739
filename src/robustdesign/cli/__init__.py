"""Command line of robustdesign: evaluate controllers, build the report, run a design.

``robustdesign --help`` lists the commands, ``robustdesign COMMAND --help``
their options.  Exit status: 0 when every requirement is met, 1 when some is
not, 2 for bad input or any failure of the tool, printed as one line
``robustdesign: error: <file or option>: <problem>`` (never a traceback: a
crash must not read as a verdict).  Options are checked before any work
starts.

One module per command (``evaluate``, ``robust``, ``report``, ``design``:
``add_parser`` and ``run``), what they share in ``common``.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..controller import ControllerError, printable
from . import design, evaluate, report, robust
from .common import Failure, OptionError, usage_problem

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line, ``robustdesign: error: <option>: <problem>``."""

    def error(self, message):
        self.exit(2, f"robustdesign: error: {printable(usage_problem(message), 500)} "
                     f"(see {self.prog} --help)\n")


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``robustdesign`` command.

    The design registry (which imports every design method) is read only when
    ``argv`` asks for ``design`` (or is None), so that ``evaluate`` starts fast
    (:func:`.design.add_parser`).
    """
    parser = _Parser(prog="robustdesign", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True)
    evaluate.add_parser(sub)
    robust.add_parser(sub)
    report.add_parser(sub)
    design.add_parser(sub, argv)
    return parser


class _VersionAction(argparse.Action):
    """``--version``, the version looked up only when asked (importlib.metadata costs a start)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="show program's version number and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"robustdesign {_version()}")
        parser.exit()


def _version() -> str:
    """The installed package's version."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("robustdesign")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        from .. import __version__

        return __version__


def _where(args) -> str | None:
    """The input a command works on, named in an error that names none."""
    for key in ("controller", "c1", "method"):
        if getattr(args, key, None):
            return str(getattr(args, key))
    return getattr(args, "designs", None)


def _message(exc: BaseException, where: str | None = None) -> str:
    """One printable line ``<file or option>: <problem>`` for an exception.

    Errors phrased for the user name their file or option themselves; any
    other is prefixed with ``where`` (the command's input) and its type.
    """
    if isinstance(exc, (Failure, ControllerError, OptionError)) \
            or type(exc).__name__ == "DefinitionError":
        text = str(exc)
    elif isinstance(exc, OSError) and exc.filename is not None:
        where = Path(os.fsdecode(exc.filename))
        text = f"{where}: {exc.strerror or exc}" + (
            "" if where.is_absolute() else f" (looked for {where.resolve()})")
    else:
        text = (f"{where}: " if where else "") + f"{type(exc).__name__}: {exc}"
    return printable(" ".join(text.split()), limit=500)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``robustdesign`` command.

    Returns the exit status: 0 every requirement met, 1 some not met, 2 bad
    input or a failure of the tool (one line on stderr, no traceback).

    Examples
    --------
    >>> main(["evaluate", "no-such-file.json"])
    2
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("robustdesign: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # every failure: one line, exit 2, never a traceback
        print(f"robustdesign: error: {_message(exc, _where(args))}", file=sys.stderr)
        return 2
