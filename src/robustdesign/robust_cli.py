"""``robustdesign robust CONTROLLER``: worst case of a C2 over an uncertainty box.

The linear analysis (:func:`robustdesign.analysis.robust.robust_stability`:
worst closed-loop spectral radius and margins, the stability margin's
bounds) and the nonlinear search
(:func:`robustdesign.evaluation.worstcase.worst_case_performance`: settling,
torque noise, limit cycles) over the box of ``--set`` (or a box of your own,
``--box``), judged by that set's requirements (BENCHMARK.md, "Uncertainty
boxes"); ``--corners`` adds every corner of the box to the nonlinear
search.  Exit status: 0 when nothing found in the box violates a
requirement, 1 when something does, 2 for bad input.
"""
from __future__ import annotations

import argparse
import json
import math

__all__ = ["add_parser", "parse_box", "run_robust"]


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {n}")
    return n


def add_parser(sub, func) -> None:
    """Add the ``robust`` sub-command to the CLI's sub-parsers."""
    p = sub.add_parser("robust", help="worst case of a C2 over an uncertainty box (M1, M2)")
    p.add_argument("controller", help="a .json or .mat controller file, or 'pid'")
    p.add_argument("--set", default="M2",
                   help="the box and the requirements' rule: M1 or M2 (default M2)")
    p.add_argument("--box", metavar="RANGES",
                   help="a box of your own instead of the set's: name=r (factor in [1-r, 1+r]) "
                        "or name=lower:upper, comma-separated, e.g. k1=0.3,Jm=0.9:1.2")
    p.add_argument("--samples", type=_count, default=1024,
                   help="space-filling points of the linear search (default 1024)")
    p.add_argument("--runs", type=_count, default=32,
                   help="space-filling points of the nonlinear search (default 32; 0: none)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")
    p.add_argument("--corners", action="store_true",
                   help="also simulate every corner of the box in the nonlinear search "
                        "(2^n runs: 4096 for M1 or M2, about a minute)")
    p.add_argument("--backend", choices=("serial", "local", "dask"), default="serial",
                   help="where the nonlinear runs go (default serial)")
    p.add_argument("--workers", type=_count, default=None, help="workers of the backend")
    p.add_argument("--json", action="store_true", help="print the JSON document")
    p.add_argument("--definition", help="a benchmark.toml (default: the shipped one)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show progress on stderr (default: when it is a terminal)")
    p.set_defaults(func=func)


def parse_box(text: str, bench, name: str):
    """``"k1=0.3,Jm=0.9:1.2"`` -> :class:`UncertaintyBox` (``name=r`` or ``name=lo:hi``).

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> parse_box("k1=0.3, Jm=0.9:1.2", load_benchmark(), "mine").upper.tolist()
    [1.3, 1.2]
    """
    from .analysis.uncertainty import UncertaintyBox, UncertaintyError

    ranges = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq:
            raise UncertaintyError(f"box range {item!r} must read name=r or name=lower:upper")
        if key in ranges:
            raise UncertaintyError(f"parameter {key} is given twice in --box")
        try:
            parts = [float(v) for v in value.split(":")]
        except ValueError:
            raise UncertaintyError(f"range of {key} must be numbers, got {value.strip()!r}") from None
        if len(parts) not in (1, 2):
            raise UncertaintyError(f"range of {key} must be r or lower:upper, got {value!r}")
        ranges[key] = parts[0] if len(parts) == 1 else tuple(parts)
    if not ranges:
        raise UncertaintyError("--box names no parameter")
    return UncertaintyBox.from_ranges(ranges, bench, name)


def _failures(lin, nl) -> list[str]:
    out = []
    w = lin.worst["radius"]
    if not lin.stable:
        where = ", ".join(f"{k}={v:.4g}" for k, v in w.factors.items() if abs(v - 1) > 1e-9)
        out.append(f"unstable: linearized loop at k1 = {w.k1:.4g} Nm/rad (pole modulus "
                   f"{w.value:.7g}) at {where or 'nominal'}")
    if nl is not None:
        seen = set()
        for v in nl.failures:  # worst first: one line per kind (unstable, Ts1.., TNOISE)
            for f in v.failures:
                kind, _, rest = f.partition(":")
                key = kind + (rest.split()[0] if kind == "settling" else "")
                if key in seen:
                    continue
                seen.add(key)
                where = ", ".join(f"{k}={x:.4g}" for k, x in v.factors.items()
                                  if abs(x - 1) > 1e-9)
                out.append(f"{f} (nonlinear run) at {where or 'nominal'}")
        if nl.failures:
            out.append(f"{len(nl.failures)} of {nl.runs} simulated models violate a requirement")
    return out


def _num(x):
    return None if x is None or not math.isfinite(x) else float(x)


def run_robust(args, load_controller, progress_cls) -> int:
    """Run the ``robust`` command (see the module docstring)."""
    import sys

    from .analysis.robust import robust_stability
    from .analysis.uncertainty import UncertaintyBox, UncertaintyError
    from .benchmark import load_benchmark
    from .evaluation.worstcase import set_rule, worst_case_performance

    bench = load_benchmark(args.definition)
    if args.box is None and args.set not in bench.uncertainty:
        raise UncertaintyError(f"unknown set {args.set!r}; the definition's boxes are "
                               f"{', '.join(bench.uncertainty) or 'none'}")
    set_rule(bench, args.set)
    ctrl = load_controller(args.controller, bench)
    box = (parse_box(args.box, bench, "custom") if args.box
           else UncertaintyBox.from_benchmark(bench, args.set))
    show = sys.stderr.isatty() if args.progress is None else args.progress
    if show:
        print(f"linear analysis over box {box.name} ...", file=sys.stderr, flush=True)
    lin = robust_stability(ctrl, box, samples=args.samples, seed=args.seed)
    nl = None
    if args.runs or args.corners:
        extra = [w.point for w in lin.worst.values()]
        if args.corners:        # settling worst cases sit at corners the samples miss
            extra += list(box.corners())
        nl = worst_case_performance(ctrl, box, set=args.set, samples=args.runs, seed=args.seed,
                                    points=extra, backend=args.backend, workers=args.workers,
                                    progress=progress_cls(show))
    failures = _failures(lin, nl)
    w = lin.worst["radius"]
    doc = {"set": args.set, "box": box.name, "controller": ctrl.name, "stable": lin.stable,
           "worst": {"radius": w.value, "k1": w.k1,
                     "parameters": {k: round(v, 6) for k, v in w.factors.items()}},
           "margin": {"lower": _num(lin.margin_lower), "upper": _num(lin.margin_upper)},
           "requirements": {"met": not failures, "failures": failures},
           "linear": lin.to_dict(), "nonlinear": None if nl is None else nl.to_dict()}
    if args.json:
        print(json.dumps(doc, indent=1, allow_nan=False))
    else:
        print(lin.table())
        if nl is not None:
            print()
            print(nl.table())
        print()
        print("requirements over the box: " + ("no violation found" if not failures
                                                else f"{len(failures)} violation(s)"))
        for f in failures:
            print(f"  - {f}")
    return 0 if not failures else 1
