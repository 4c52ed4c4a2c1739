"""``robustdesign report``: evaluate every design of a folder and write the report."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..benchmark import load_benchmark
from ..controller import printable
from .common import Failure, add_definition, add_progress, emit, whole_number

__all__ = ["add_parser", "run", "BOX_SAMPLES"]

#: Default budget of the report's search over the boxes (``report --box-samples``).
BOX_SAMPLES = 256


def add_parser(sub) -> None:
    """Add the ``report`` sub-command to the CLI's sub-parsers."""
    rep = sub.add_parser("report", help="evaluate every shipped design and write the report")
    rep.add_argument("--out", default="reports", help="output folder (default: reports)")
    rep.add_argument("--designs", default="designs/controllers",
                     help="folder of <name>_C1.json / <name>_C2.json files (default: "
                          "designs/controllers, relative to the current folder)")
    add_definition(rep)
    rep.add_argument("--box-samples", type=whole_number, default=BOX_SAMPLES, metavar="N",
                     help="Sobol' points of the search over the uncertainty boxes per design "
                          f"and box (default: {BOX_SAMPLES}; 0 leaves the section out)")
    rep.add_argument("--box-corners", action=argparse.BooleanOptionalAction, default=True,
                     help="also run the nonlinear evaluator at every corner of each box, so "
                          "that the worst requirement ratio includes them (default: on; "
                          "about a minute of one core per design and box)")
    rep.add_argument("--no-cache", action="store_true",
                     help="recompute every box analysis (default: read back the unchanged "
                          "ones from $ROBUSTDESIGN_REPORT_CACHE or ~/.cache/robustdesign/report)")
    add_progress(rep, quiet="no progress line and no 'designs:' line on stderr")
    rep.set_defaults(func=run)


def run(args) -> int:
    """Run ``robustdesign report``."""
    from ..progress import ProgressLine
    from ..report import build_report
    from ..report.cache import BoxCache

    line = ProgressLine.for_command(args.progress, args.quiet)
    stage = [None]

    def progress(name: str, done: int, total: int) -> None:
        what = ("box analyses" if " over box " in name else
                "margins" if " margins (" in name else "evaluations")
        if what != stage[0]:            # the time left of each stage, from its own pace
            stage[0] = what
            line.restart()
        line.update(f"{what} [{done}/{total}] {printable(name)}", done / total)

    def notice(text: str) -> None:
        line.note(f"robustdesign: warning: {text}")

    import time

    t0 = time.perf_counter()
    designs = Path(args.designs)
    if not designs.is_dir():
        raise Failure(f"{designs}: no such designs folder (looked for <name>_C1.json / "
                       f"<name>_C2.json in {designs.resolve()}); run from the repository "
                       "root or give --designs DIR")
    from ..report.collect import discover_designs

    if not discover_designs(designs):
        raise Failure(f"--designs {designs}: no <name>_C1.json / <name>_C2.json in "
                       f"{designs.resolve()}; the report compares designs with the "
                       "reference PID, so it needs at least one")
    if not args.quiet:
        print(f"designs: {designs.resolve()}", file=sys.stderr, flush=True)
    bench = load_benchmark(args.definition)
    from ..report.robustness import BoxSettings

    robust = None if args.box_samples == 0 else BoxSettings(
        samples=args.box_samples, nonlinear_corners=args.box_corners)
    cache = None if args.no_cache else BoxCache(notice=notice)
    try:
        index = build_report(args.out, designs, bench, progress, robust, cache,
                             workers=os.cpu_count() or 1)
    finally:
        line.close()
    import json

    skipped = json.loads((index.parent / "results.json").read_text())["skipped"]
    for name, s in skipped.items():
        print(f"robustdesign: error: {printable(' '.join(s['error'].split()), 500)} "
              f"(design {printable(name)!r} left out of the report)", file=sys.stderr)
    emit(f"report written to {index} in {time.perf_counter() - t0:.1f} s"
          + (f"; {len(skipped)} design(s) could not be evaluated" if skipped else ""))
    return 2 if skipped else 0
