"""``robustdesign evaluate C1 [--c2 C2]``: the benchmark's evaluation of a controller pair."""
from __future__ import annotations

import argparse
import sys

from ..benchmark import load_benchmark
from ..controller import ControllerError
from .common import (Failure, add_definition, add_progress, check_controller_file,
                     controller_from, emit)

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    """Add the ``evaluate`` sub-command to the CLI's sub-parsers."""
    ev = sub.add_parser("evaluate", help="evaluate a controller pair on the benchmark")
    ev.add_argument("c1", help="C1: a .json or .mat controller file, or 'pid'")
    ev.add_argument("--c2", help="C2 (default: C1)")
    ev.add_argument("--quick", action="store_true", help="Mnom only (V_nom, C1 checks)")
    ev.add_argument("--json", action="store_true", help="print the JSON document")
    add_definition(ev)
    ev.add_argument("--integrator", choices=("exact", "rk4"), default="exact",
                    help="plant integrator: the exact per-segment sampled maps (default) or "
                         "the RK4 reference")
    add_progress(ev, shown="a progress bar")
    ev.add_argument("--model", metavar="FACTORS",
                    help="evaluate C2 (or C1) on one model of your own factors, e.g. "
                         "Jm=1.05,k1=0.9 (others 1)")
    ev.add_argument("--set", type=_set_name,
                    help="with --model: whose band and settling limit judge it (default: "
                         "M1 if the model is in the M1 box, M2 if in the M2 box)")
    ev.set_defaults(func=run)


def _set_name(text: str) -> str:
    """``--set`` of ``evaluate --model``: nom, M1 or M2, in any case."""
    names = {"nom": "nom", "mnom": "nom", "m1": "M1", "m2": "M2"}
    if text.strip().lower() not in names:
        raise argparse.ArgumentTypeError(f"unknown set {text!r}; the sets are nom, M1, M2")
    return names[text.strip().lower()]


class _Progress:
    """A one-line progress bar on stderr (only when stderr is a terminal)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        width = 30
        filled = width * done // total
        sys.stderr.write(f"\revaluating [{'#' * filled}{'.' * (width - filled)}] "
                         f"{done}/{total} runs")
        if done == total:
            sys.stderr.write("\r" + " " * (width + 30) + "\r")
        sys.stderr.flush()


def run(args) -> int:
    """Run ``robustdesign evaluate``."""
    from ..evaluation import Evaluator
    from ..simulate import Simulator

    check_controller_file(args.c1)
    check_controller_file(args.c2)
    bench = load_benchmark(args.definition)
    c1 = controller_from(args.c1, bench)
    c2 = controller_from(args.c2, bench) if args.c2 else c1
    if args.model is not None:
        return _evaluate_model(args, bench, c2)
    show = sys.stderr.isatty() if args.progress is None else args.progress
    try:
        sim = Simulator(bench, integrator=args.integrator)
        ev = Evaluator(bench, sim, keep_signals=False).evaluate(c1, c2, quick=args.quick,
                                                                progress=_Progress(show))
    except ControllerError:
        raise
    except Exception as exc:  # a failure of the tool on these files, not a verdict
        files = args.c1 + (f" / {args.c2}" if args.c2 else "")
        raise Failure(f"{files}: evaluation failed ({type(exc).__name__}: {exc})") from exc
    status = 0 if ev.met else 1
    emit(ev.to_json() if args.json else ev.table())
    return status


def _evaluate_model(args, bench, ctrl) -> int:
    import json

    from ..evaluation.worstcase import evaluate_model, parse_factors

    v = evaluate_model(ctrl, parse_factors(args.model), set=args.set, bench=bench)
    if args.json:
        print(json.dumps({"model": v.name, "set": v.set, "parameters": v.factors,
                          "metrics": v.metrics, "stable": v.stability.stable,
                          "requirements": {"met": v.met, "failures": v.failures}}, indent=1))
    else:
        print(v.table())
    return 0 if v.met else 1
