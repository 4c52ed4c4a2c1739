"""What the weight searches (``hinf_weights.py``, ``mu_weights.py``) share.

``share_of_v`` is a controller's share of the benchmark's cost (C1: ``V_nom``;
C2: ``V1 + 0.3 V2``, BENCHMARK.md eq. 18-19), ``cma_search`` the CMA-ES loop
(Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772; the
``cma`` package, population 10) that prints each improvement and writes the
best point as JSON.
"""
from __future__ import annotations

import json
import math

import numpy as np


def share_of_v(evaluator, target: str, c1, ctrl):
    """``(V_nom or V1 + 0.3 V2, evaluation)``; the figure is None when a model is unstable."""
    if target == "C1":
        ev = evaluator.evaluate(ctrl, quick=True)
        return ev.nom.V, ev
    ev = evaluator.evaluate(c1, ctrl)
    V1, V2 = ev.sets["M1"].V, ev.sets["M2"].V
    return (None if V1 is None or V2 is None else V1 + 0.3 * V2), ev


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
