"""Command line of robustdesign: evaluate controllers, build the report, run a design.

``robustdesign --help`` lists the commands, ``robustdesign COMMAND --help``
their options.  Exit status: 0 when every requirement is met, 1 when some is
not, 2 for bad input or any failure of the tool, printed as one line
``robustdesign: error: <file or option>: <problem>`` (never a traceback: a
crash must not read as a verdict).  Options are checked before any work
starts.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .benchmark import load_benchmark
from .controller import ControllerError, load_controller, printable, reference_pid
from .robust_cli import whole_number

__all__ = ["main"]

#: Names accepted in place of a controller file.
BUILTIN = {"pid": reference_pid, "reference": reference_pid}


class _Failure(Exception):
    """An error already phrased for the user (``robustdesign: error: <text>``)."""


def _usage_problem(message: str) -> str:
    """argparse's message as ``<option>: <problem>``.

    Examples
    --------
    >>> _usage_problem("argument --seed: must be >= 0, got -1")
    '--seed: must be >= 0, got -1'
    >>> _usage_problem("the following arguments are required: controller")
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


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line, ``robustdesign: error: <option>: <problem>``."""

    def error(self, message):
        self.exit(2, f"robustdesign: error: {printable(_usage_problem(message), 500)} "
                     f"(see {self.prog} --help)\n")


def _check_controller_file(spec: str | None) -> None:
    """A controller argument checked before any work: a builtin name or an existing file."""
    if spec is None:
        return
    path = Path(spec)
    if spec.lower() in BUILTIN and not path.exists():
        return
    if path.is_dir():
        raise _Failure(f"{spec}: is a folder, not a controller file (.json or .mat, or 'pid')")
    if not path.is_file():
        raise _Failure(f"{spec}: no such controller file (looked for {path.resolve()}; "
                       "or give 'pid')")


def _set_name(text: str) -> str:
    """``--set`` of ``evaluate --model``: nom, M1 or M2, in any case."""
    names = {"nom": "nom", "mnom": "nom", "m1": "M1", "m2": "M2"}
    if text.strip().lower() not in names:
        raise argparse.ArgumentTypeError(f"unknown set {text!r}; the sets are nom, M1, M2")
    return names[text.strip().lower()]


def _controller(spec: str, bench):
    if spec.lower() in BUILTIN and not Path(spec).exists():
        return BUILTIN[spec.lower()](bench)
    from .evaluation.evaluator import check_order

    c = load_controller(spec)
    try:
        c.check_sample_time(bench.control.h)
        check_order(c)
    except ControllerError as exc:
        raise ControllerError(f"{spec}: {exc}") from None
    return c


def _emit(text: str) -> None:
    """Print to stdout; a reader that went away (``| head``) is not an error."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        # keep the verdict's exit status; silence the interpreter's final flush
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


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


def _evaluate(args) -> int:
    from .evaluation import Evaluator
    from .simulate import Simulator

    _check_controller_file(args.c1)
    _check_controller_file(args.c2)
    bench = load_benchmark(args.definition)
    c1 = _controller(args.c1, bench)
    c2 = _controller(args.c2, bench) if args.c2 else c1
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
        raise _Failure(f"{files}: evaluation failed ({type(exc).__name__}: {exc})") from exc
    status = 0 if ev.met else 1
    _emit(ev.to_json() if args.json else ev.table())
    return status


def _evaluate_model(args, bench, ctrl) -> int:
    import json

    from .evaluation.worstcase import evaluate_model, parse_factors

    v = evaluate_model(ctrl, parse_factors(args.model), set=args.set, bench=bench)
    if args.json:
        print(json.dumps({"model": v.name, "set": v.set, "parameters": v.factors,
                          "metrics": v.metrics, "stable": v.stability.stable,
                          "requirements": {"met": v.met, "failures": v.failures}}, indent=1))
    else:
        print(v.table())
    return 0 if v.met else 1


def _robust(args) -> int:
    from .robust_cli import run_robust

    _check_controller_file(args.controller)
    return run_robust(args, _controller)


#: Default budget of the report's search over the boxes (``report --box-samples``).
BOX_SAMPLES = 256


def _report(args) -> int:
    from .progress import ProgressLine
    from .report import build_report
    from .report.cache import BoxCache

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
        raise _Failure(f"{designs}: no such designs folder (looked for <name>_C1.json / "
                       f"<name>_C2.json in {designs.resolve()}); run from the repository "
                       "root or give --designs DIR")
    from .report.collect import discover_designs

    if not discover_designs(designs):
        raise _Failure(f"--designs {designs}: no <name>_C1.json / <name>_C2.json in "
                       f"{designs.resolve()}; the report compares designs with the "
                       "reference PID, so it needs at least one")
    if not args.quiet:
        print(f"designs: {designs.resolve()}", file=sys.stderr, flush=True)
    bench = load_benchmark(args.definition)
    from .report.robustness import BoxSettings

    robust = None if args.box_samples == 0 else BoxSettings(samples=args.box_samples)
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
    _emit(f"report written to {index} in {time.perf_counter() - t0:.1f} s"
          + (f"; {len(skipped)} design(s) could not be evaluated" if skipped else ""))
    return 2 if skipped else 0


def _design(args) -> int:
    import time

    from .design import SolverError, registry
    from .design.result import DesignError
    from .evaluation import Evaluator

    from .progress import ProgressLine

    line = ProgressLine.for_command(args.progress, args.quiet)
    t0 = time.perf_counter()
    method = registry.get(args.method)
    c2_started = [False]

    def progress(text: str) -> None:
        first = text.splitlines()[0] if text else ""
        if line.enabled:     # C1 then C2: half the work is done when C2 starts
            c2_started[0] = c2_started[0] or first.startswith(f"{method.name} C2:")
            line.update(f"[{1 + c2_started[0]}/2] {first}", 0.5 if c2_started[0] else 0.0)
        elif not args.quiet:
            print(text, file=sys.stderr, flush=True)

    _check_out(Path(args.out), method.name, args.force)
    bench = load_benchmark(args.definition)
    try:
        specs = registry.load_specs(method, args.spec) if args.spec else None
    except ValueError as exc:
        raise _Failure(str(exc)) from None
    from .analysis.family import PlantFamily

    family = PlantFamily.from_benchmark(bench)
    try:
        results = registry.design_pair(method.name, specs, bench, family, progress=progress,
                                       verify=False)
    except (DesignError, SolverError) as exc:
        raise _Failure(f"design {method.name}: {exc}") from None
    finally:
        line.close()
    failed = []
    for key, res in results.items():
        print(res.table(), "\n")
        check = res.verify(family)
        print(check.table(), "\n")
        if not check.ok:
            failed.append(key)
    if failed:        # nothing is written: a design its own check rejects is no result
        raise _Failure(f"design {method.name}: verify() fails for {', '.join(failed)} (see the "
                       f"verification tables above); nothing written to {args.out}")
    paths = registry.save_pair(method.name, results, args.out)
    ev = Evaluator(bench, keep_signals=False).evaluate(results["C1"].controller,
                                                       results["C2"].controller)
    print(ev.table())
    for path in paths:
        print(f"wrote {path}")
    print(f"design time {time.perf_counter() - t0:.1f} s")
    return 0 if ev.met else 1


def _check_out(out: Path, name: str, force: bool) -> None:
    """``design --out``: a folder (made if missing), existing designs kept without --force."""
    if out.exists() and not out.is_dir():
        raise _Failure(f"--out {out}: is a file, not a folder")
    taken = [out / f"{name}_{k}.json" for k in ("C1", "C2") if (out / f"{name}_{k}.json").exists()]
    if taken and not force:
        raise _Failure(f"--out {out}: {', '.join(p.name for p in taken)} exist(s); give "
                       "--force to overwrite them, or another folder")


def _design_epilog() -> str:
    from .design import registry

    width = max(len(n) for n in registry.names())
    return "methods:\n" + "\n".join(f"  {m.name:<{width}}  {m.summary}"
                                     for m in registry.METHODS.values())


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``robustdesign`` command.

    The design registry (which imports every design method) is read only when
    ``argv`` asks for ``design`` (or is None), so that ``evaluate`` starts fast.
    """
    parser = _Parser(prog="robustdesign", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="evaluate a controller pair on the benchmark")
    ev.add_argument("c1", help="C1: a .json or .mat controller file, or 'pid'")
    ev.add_argument("--c2", help="C2 (default: C1)")
    ev.add_argument("--quick", action="store_true", help="Mnom only (V_nom, C1 checks)")
    ev.add_argument("--json", action="store_true", help="print the JSON document")
    ev.add_argument("--definition", help="a benchmark.toml (default: the shipped one)")
    ev.add_argument("--integrator", choices=("exact", "rk4"), default="exact",
                    help="plant integrator: the exact per-segment sampled maps (default) or "
                         "the RK4 reference")
    ev.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                    help="show a progress bar on stderr (default: when it is a terminal)")
    ev.add_argument("--model", metavar="FACTORS",
                    help="evaluate C2 (or C1) on one model of your own factors, e.g. "
                         "Jm=1.05,k1=0.9 (others 1)")
    ev.add_argument("--set", type=_set_name,
                    help="with --model: whose band and settling limit judge it (default: "
                         "M1 if the model is in the M1 box, M2 if in the M2 box)")
    ev.set_defaults(func=_evaluate)
    from .robust_cli import add_parser as add_robust

    add_robust(sub, _robust)
    rep = sub.add_parser("report", help="evaluate every shipped design and write the report")
    rep.add_argument("--out", default="reports", help="output folder (default: reports)")
    rep.add_argument("--designs", default="designs/controllers",
                     help="folder of <name>_C1.json / <name>_C2.json files (default: "
                          "designs/controllers, relative to the current folder)")
    rep.add_argument("--definition", help="a benchmark.toml (default: the shipped one)")
    rep.add_argument("--box-samples", type=whole_number, default=BOX_SAMPLES, metavar="N",
                     help="Sobol' points of the search over the uncertainty boxes per design "
                          f"and box (default: {BOX_SAMPLES}; 0 leaves the section out)")
    rep.add_argument("--no-cache", action="store_true",
                     help="recompute every box analysis (default: read back the unchanged "
                          "ones from $ROBUSTDESIGN_REPORT_CACHE or ~/.cache/robustdesign/report)")
    rep.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="show a progress line with the time left on stderr (default: when "
                          "it is a terminal)")
    rep.add_argument("--quiet", action="store_true",
                     help="no progress line and no 'designs:' line on stderr")
    rep.set_defaults(func=_report)
    methods = argv is None or (bool(argv) and argv[0] == "design")
    if methods:
        from .design import registry
    des = sub.add_parser("design", help="run a registered design method (C1 and C2)",
                         description="Design C1 and C2 by a registered method, verify each "
                         "design's promise, evaluate the pair and write METHOD_{C1,C2}.json.",
                         epilog=_design_epilog() if methods else None,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    des.add_argument("method", choices=registry.names() if methods else None, metavar="METHOD",
                     help="one of: " + ", ".join(registry.names()) if methods else
                     "a registered design method")
    des.add_argument("--out", required=True,
                     help="output folder (required; METHOD_C1.json and METHOD_C2.json there "
                          "are not overwritten without --force)")
    des.add_argument("--force", action="store_true",
                     help="overwrite METHOD_C1.json / METHOD_C2.json in --out")
    des.add_argument("--spec", help="a Python file defining SPECS = {'C1': spec, 'C2': spec} "
                     "(default: the method's shipped specs)")
    des.add_argument("--definition", help="a benchmark.toml (default: the shipped one)")
    des.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="a progress line with the time left on stderr (default: at a "
                          "terminal; elsewhere the steps are printed as lines)")
    des.add_argument("--quiet", action="store_true", help="no progress on stderr")
    des.set_defaults(func=_design)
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
        from . import __version__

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
    from .robust_cli import OptionError

    if isinstance(exc, (_Failure, ControllerError, OptionError)) \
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
