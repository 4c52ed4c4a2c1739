"""``robustdesign design METHOD --out DIR``: a registered method's C1 and C2, verified."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..benchmark import load_benchmark
from .common import Failure, add_definition, add_progress

__all__ = ["add_parser", "run"]


def add_parser(sub, argv: list[str] | None) -> None:
    """Add the ``design`` sub-command; the registry (every method) is read only when
    ``argv`` asks for ``design`` (or is None), so that ``evaluate`` starts fast."""
    methods = argv is None or (bool(argv) and argv[0] == "design")
    if methods:
        from ..design import registry
    des = sub.add_parser("design", help="run a registered design method (C1 and C2)",
                         description="Design C1 and C2 by a registered method, verify each "
                         "design's promise, evaluate the pair and write METHOD_{C1,C2}.json.",
                         epilog=_epilog() if methods else None,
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
    add_definition(des)
    add_progress(des, quiet="no progress on stderr",
                 elsewhere="; elsewhere the steps are printed as lines")
    des.set_defaults(func=run)


def run(args) -> int:
    """Run ``robustdesign design``."""
    import time

    from ..design import SolverError, registry
    from ..design.result import DesignError
    from ..evaluation import Evaluator

    from ..progress import ProgressLine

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
        raise Failure(str(exc)) from None
    from ..analysis.family import PlantFamily

    family = PlantFamily.from_benchmark(bench)
    try:
        results = registry.design_pair(method.name, specs, bench, family, progress=progress,
                                       verify=False)
    except (DesignError, SolverError) as exc:
        raise Failure(f"design {method.name}: {exc}") from None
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
        raise Failure(f"design {method.name}: verify() fails for {', '.join(failed)} (see the "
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
        raise Failure(f"--out {out}: is a file, not a folder")
    taken = [out / f"{name}_{k}.json" for k in ("C1", "C2") if (out / f"{name}_{k}.json").exists()]
    if taken and not force:
        raise Failure(f"--out {out}: {', '.join(p.name for p in taken)} exist(s); give "
                       "--force to overwrite them, or another folder")


def _epilog() -> str:
    from ..design import registry

    width = max(len(n) for n in registry.names())
    return "methods:\n" + "\n".join(f"  {m.name:<{width}}  {m.summary}"
                                     for m in registry.METHODS.values())
