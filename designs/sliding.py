"""Linear sliding-mode design of C1 (Mnom) and C2 (Mnom, M1, M2).

Run from the repository root::

    .venv/bin/python designs/sliding.py            # design from the registered specs
    .venv/bin/python designs/sliding.py --search   # re-run the weight search first

Each controller is :func:`robustdesign.design.sliding.sliding_mode` on the
nominal model at the middle gear slope (k1 = 58.35): a current-estimate
Kalman observer of the sampled plant with its one-sample delay, an integral
state, the LQ-optimal sliding surface of Utkin & Young and the equivalent
control with a linear reaching law, combined into one order-10 controller.

The six weights (tool-rate, integral and motor-rate weights of the surface,
reaching pole, process-noise variances of w and v) were found by CMA-ES
(seed 1, population 8) on log10 coordinates, minimizing the design target
(V_nom for C1, beta_1 V1 + beta_2 V2 for C2; ``evaluation.requirements``) on
the evaluator plus 50 per unmet requirement, after a screen of the
linearized loops (every member, and the benchmark's gain and delay tests on
Mnom); ``--search`` repeats that search (a few minutes) and uses its result.

C2 must hold on the whole M1 and M2 boxes (BENCHMARK.md, "Uncertainty
boxes"), so its search also screens the loop on every corner of both boxes
(2^12 extreme members each, at every gear slope): a candidate whose spectral
radius there reaches ``BOX_SCREEN`` scores 1000 plus 1e6 times the excess,
so the search first walks into the robust region and then lowers the cost
inside it.  It runs in the stages of ``C2_STAGES``: from the weights of the
pre-box design (``PRE_BOX_C2``, the unscreened search's) on the order-10
controller, then from the first stage's best at the shipped order.  The spec then promises (and ``verify`` checks) a
spectral radius below 0.9997 on every corner.

The order-10 controllers are then reduced by balanced truncation to the
registered spec's order: the lowest order that meets every requirement with
a cost within 1 % of the full order's (for C2 also a spectral radius below
0.9997 on every box corner); the script re-checks every order and prints the
table.

Writes ``designs/controllers/sliding_{C1,C2}.json`` and prints each design's
spec, table, verification, worst-case margins and the evaluation.  Last, the
boundary-layer (switching) version of C1 runs through the evaluator's
general path (a controller object, about 10 s) beside the linear C1: its
torque noise against the linear one's.
"""
from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from _common import run  # designs/_common.py, beside this script

import robustdesign as rd
from robustdesign.analysis.convert import balanced_truncation
from robustdesign.analysis.family import PlantFamily
from robustdesign.design import registry
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.sliding import (BoundaryLayerController, box_corner_worst,
                                         sliding_mode, spec_from_log10)
from robustdesign.evaluation import Evaluator
from robustdesign.evaluation.requirements import stability_tests, target_cost, target_sets

#: Boundary layer of the switching version: phi = PHI * (rms of sigma at rest under
#: the linear C1, 0.0245), eta = ETA * phi.
PHI, ETA, SIGMA_REST = 20.0, 0.3, 0.0245


def cost(key, ev, bench):
    """The design target's cost of an evaluation (V_nom or beta_1 V1 + beta_2 V2)."""
    return target_cost(bench, key, {s: ev.sets[s].V for s in target_sets(key)})


#: The search's screen on the box corners (C2): a little below the promised 0.9997.
BOX_SCREEN = 0.99962
#: The C2 weights before the box screen (the first stage's start).
PRE_BOX_C2 = [-3.867, -1.141, -4.894, 0.0, -1.965, 0.653]
#: C2's search stages: (start, sigma, evaluations, truncation order or None, box screen).
C2_STAGES = [("pre-box", 0.4, 120, None, 0.9996), ("previous", 0.2, 88, 7, BOX_SCREEN)]


def box_radius(c, boxes):
    """The largest closed-loop spectral radius over the corners of ``boxes``."""
    return max(box_corner_worst(c, b)[0] for b in boxes)


def objective(key, x, member, family, evaluator, order=None, boxes=(), screen=BOX_SCREEN):
    """Search objective: the target's cost plus 50 per unmet requirement of ``key``
    (after the linear screens; with ``boxes``, the box corners' screen first)."""
    c = sliding_mode(member, spec_from_log10(x), evaluator.bench).controller
    if order is not None:
        c = balanced_truncation(c, order).controller
    nom = family.nominal()
    screen = family if key == "C2" else nom
    tests = [(g, d) for g, d in stability_tests(evaluator.bench).values()]
    r = max([max(np.abs(m.closed_loop_poles(c)).max() for m in screen)]
            + [max(np.abs(m.closed_loop_poles(c, gain=g, delay=d)).max() for m in nom)
               for g, d in tests])
    if r >= 0.9999:
        return 1e4 + 1e6 * (r - 0.9999)
    rb = box_radius(c, boxes) if boxes else 0.0
    if rb >= screen:
        return 1e3 + 1e6 * (rb - screen)
    ev = evaluator.evaluate(c, c, quick=(key == "C1"))
    mine = [f for f in ev.failures
            if (f.model == "Mnom" or f.requirement.endswith("C1")) == (key == "C1")]
    V = {s: (ev.sets[s].V if ev.sets[s].V is not None else 1e3) for s in target_sets(key)}
    return target_cost(evaluator.bench, key, V) + 50 * len(mine)


def search(key, member, family, evaluator, x0=(-2, 0, -6, 0.5, 0, 0), sigma=0.7, evals=160,
           **screen):
    import cma

    es = cma.CMAEvolutionStrategy(list(x0), sigma,
                                  {"seed": 1, "maxfevals": evals, "verbose": -9, "popsize": 8})
    while not es.stop():
        X = es.ask()
        es.tell(X, [objective(key, x, member, family, evaluator, **screen) for x in X])
        print(f"  {key} search: {es.countevals} evaluations, best {es.result.fbest:.2f}")
    return [round(float(v), 3) for v in es.result.xbest]


def search_c2(member, family, evaluator):
    """C2's box-screened search, stage by stage (``C2_STAGES``)."""
    boxes = [UncertaintyBox.from_benchmark(evaluator.bench, s) for s in ("M1", "M2")]
    x = PRE_BOX_C2
    for start, sigma, evals, order, screen in C2_STAGES:
        x = search("C2", member, family, evaluator, PRE_BOX_C2 if start == "pre-box" else x,
                   sigma, evals, order=order, boxes=boxes, screen=screen)
        print(f"  C2 stage ({start}, order {order}): {x}")
    return x


def order_table(key, res, evaluator, members, c1=None):
    """The cost of every truncation order of the full design (how the order was chosen)."""
    def judge(c):
        return evaluator.evaluate(c, quick=True) if key == "C1" else evaluator.evaluate(c1, c)

    full = res.full
    print(f"  {key} order reduction (full order {full.order}: cost "
          f"{cost(key, judge(full), evaluator.bench):.2f})")
    n_unstable = int(np.sum(np.abs(full.poles()) >= 1 - 1e-9))   # kept by the truncation
    for n in range(max(n_unstable, 1), full.order):
        c = balanced_truncation(full, n, name=f"{full.name} (order {n})").controller
        if any(np.abs(m.closed_loop_poles(c)).max() >= 1 for m in members):
            print(f"    order {n:2d}: linearized loop unstable on some member")
            continue
        ev = judge(c)
        box = f", box corners |z| <= {box_radius(c, res.boxes):.6f}" if res.boxes else ""
        print(f"    order {n:2d}: " + (f"{cost(key, ev, evaluator.bench):.2f}" if ev.met else
                                       f"{len(ev.failures)} requirement(s) not met") + box)
    print(f"  shipped: order {res.controller.order}, H-infinity error bound "
          f"{res.reduction.bound:.4g}\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--search", action="store_true", help="re-run the weight search")
    args = parser.parse_args()
    bench = rd.load_benchmark()
    family = PlantFamily.from_benchmark(bench)
    evaluator = Evaluator(bench, keep_signals=False)
    specs = registry.get("sliding").defaults()
    if args.search:
        found = {"C1": search("C1", family[specs["C1"].member], family, evaluator),
                 "C2": search_c2(family[specs["C2"].member], family, evaluator)}
        specs = {k: dataclasses.replace(s, weights=spec_from_log10(found[k]))
                 for k, s in specs.items()}
    results = run("sliding", specs)
    for key, res in results.items():
        members = family.nominal() if key == "C1" else family
        order_table(key, res, evaluator, members, results["C1"].controller)
    ev = evaluator.evaluate(results["C1"].controller, quick=True)
    phi = PHI * SIGMA_REST
    bl = BoundaryLayerController(results["C1"], ETA * phi, phi, family[specs["C1"].member])
    ev_bl = evaluator.evaluate(bl, quick=True)
    lin, nl = ev.sets["nom"].metrics, ev_bl.sets["nom"].metrics
    print(f"boundary-layer C1 ({bl.name}, on the order-10 design): V_nom "
          f"{ev_bl.sets['nom'].V:.2f} (shipped linear C1 {ev.sets['nom'].V:.2f}), TNOISE "
          f"{nl['TNOISE']:.3f} Nm (linear {lin['TNOISE']:.3f} Nm), TMAX {nl['TMAX']:.2f} Nm "
          f"(linear {lin['TMAX']:.2f}); "
          f"requirements {'met' if ev_bl.met else 'NOT met: ' + '; '.join(ev_bl.failures)}")


if __name__ == "__main__":
    main()
