"""What every design script does after choosing its specs: design, save, show.

``run(method, specs=None)`` designs C1 and C2 through the registry
(:func:`robustdesign.design.registry.design_pair`), writes
``designs/controllers/<method>_{C1,C2}.json`` and prints each design's table,
its verification (``result.verify``), the worst-case margins over the
members it was designed for, and the evaluation of the pair.  It returns the
results.
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import robustdesign as rd
from robustdesign.analysis.family import PlantFamily
from robustdesign.analysis.margins import margins
from robustdesign.design import registry
from robustdesign.evaluation import Evaluator

CONTROLLERS = Path(__file__).resolve().parent / "controllers"


def run(method: str, specs: dict | None = None, out: Path = CONTROLLERS) -> dict:
    """Design, save and report C1 and C2 of a registered ``method``."""
    t0 = time.perf_counter()
    bench = rd.load_benchmark()
    family = PlantFamily.from_benchmark(bench)
    specs = specs if specs is not None else registry.get(method).defaults()
    for key, spec in specs.items():
        print(f"{key} spec: {spec}\n")
    results = registry.design_pair(method, specs, bench, family, progress=print)
    for path in registry.save_pair(method, results, out):
        print("wrote", path)
    for key, res in results.items():
        print()
        print(res.table(), "\n")
        print(res.verify(family).table(), "\n")
        members = PlantFamily([family[n] for n in res.designed_for])
        print(f"{key} worst-case margins over {len(members)} members:")
        for q, (value, where) in margins(res.controller, members).worst().items():
            print(f"  {q:<11} {value:10.4g}   ({where})")
    print()
    print(Evaluator(bench, keep_signals=False).evaluate(results["C1"].controller,
                                                        results["C2"].controller))
    print(f"\ndesign time {time.perf_counter() - t0:.1f} s")
    return results


def tuning_main(method: str, description: str, argv=None) -> int:
    """The command line of a CMA-ES design script: ``--workers``, ``--scale``, ``--out``.

    ``--scale`` multiplies every evaluation budget of the method's shipped
    specs (each at least 8); at 1.0 they are the shipped ones.  Exit 0 when
    both designs meet every requirement, 1 otherwise.
    """
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--scale", type=float, default=1.0, help="budget multiplier")
    ap.add_argument("--out", type=Path, default=CONTROLLERS)
    args = ap.parse_args(argv)

    def budget(n: int) -> int:
        return max(8, int(n * args.scale))

    def scaled(spec):
        change = dict(workers=args.workers, budget=budget(spec.budget),
                      pid_budget=budget(spec.pid_budget))
        if spec.round_budget is not None:
            change["round_budget"] = budget(spec.round_budget)
        if spec.polish is not None:
            change["polish"] = (budget(spec.polish[0]), spec.polish[1])
        return dataclasses.replace(spec, **change)

    specs = {k: scaled(s) for k, s in registry.get(method).defaults().items()}
    results = run(method, specs, out=args.out)
    return 0 if all(r.met for r in results.values()) else 1
