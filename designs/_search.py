"""What the weight searches (``hinf_weights.py``, ``mu_weights.py``) share.

``arguments`` is their command line, ``cma_search`` the CMA-ES loop (Hansen,
"The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772; the ``cma``
package, population 10) that prints each improvement and writes the best
point as JSON.  A candidate's share of the benchmark cost is
:func:`robustdesign.design.reduction.evaluate_target`'s.
"""
from __future__ import annotations

import argparse
import json
import math

import numpy as np


def arguments(doc: str, starts: dict, argv=None, fixable: tuple = ()):
    """``(args, start)``: the parsed command line and the start point (a key of
    ``starts`` or a JSON file written by ``--out``, its ``cost`` dropped).

    With ``fixable`` (coordinate names), ``--fix a,b`` keeps those coordinates
    at the start's values (``args.fix``, a tuple; empty without the option)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("target", choices=("C1", "C2"))
    ap.add_argument("--budget", type=int, default=400)
    ap.add_argument("--sigma", type=float, default=0.3)
    ap.add_argument("--start", default=None,
                    help=f"{', '.join(starts)} (the START points) or a JSON file")
    ap.add_argument("--out", default=None)
    ap.add_argument("--seed", type=int, default=1)
    if fixable:
        ap.add_argument("--fix", default="", help="coordinates kept at the start's values "
                        f"(comma-separated, of: {', '.join(fixable)})")
    a = ap.parse_args(argv)
    a.fix = tuple(k for k in getattr(a, "fix", "").split(",") if k)
    unknown = [k for k in a.fix if k not in fixable]
    if unknown:
        ap.error(f"--fix: no coordinate {', '.join(unknown)} (of: {', '.join(fixable)})")
    key = a.start or a.target
    start = dict(starts[key]) if key in starts else json.load(open(key))
    start.pop("cost", None)
    return a, start


def cma_search(cost, x0, params_of, label: str, budget: int, sigma: float,
               out: str | None, seed: int = 1, **options) -> dict:
    """Minimize ``cost`` from ``x0``; the best point as ``params_of(x)`` plus its ``cost``."""
    import cma

    best = {"cost": math.inf}

    def scored(x):
        v = cost(x)
        if v < best["cost"]:
            best.clear()
            best.update(params_of(x), cost=v)
            print(f"{label}: best {v:.3f}", flush=True)
            if out:
                with open(out, "w") as fh:
                    json.dump(best, fh, indent=1)
        return v

    x0 = np.asarray(x0, dtype=float)
    scored(x0)
    es = cma.CMAEvolutionStrategy(x0.tolist(), sigma, {"seed": seed, "maxfevals": budget,
                                                       "popsize": 10, "verbose": -9,
                                                       **options})
    while not es.stop():
        X = es.ask()
        es.tell(X, [scored(x) for x in X])
    return best
