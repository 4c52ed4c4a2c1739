"""How the searched mu specs were found: CMA-ES over the D-K problem's weights and box.

Run from the repository root (C1 ~1 s, C2 ~7 s an evaluation)::

    nice -n 10 .venv/bin/python designs/mu_weights.py C1 --budget 400
    nice -n 10 .venv/bin/python designs/mu_weights.py C2 --start C2-box \
        --fix k1_fraction,box_fraction,gain --sigma 0.15 --budget 250

(the shipped C2's first run: the whole M2 box and the x2.5 gain block kept,
the weights searched from the hinf method's C2 numbers; ``--fix`` keeps
any coordinates at the start's values; the record of every run is below).

The coordinates are the numbers of :data:`robustdesign.design.mu.weights.MU_PARAMETERS`
(C1 keeps ``alpha`` = 1 and ``gamma_excess`` = 0.02, the K-step's default,
and has no box for ``box_fraction``), searched
in log10 by CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial",
arXiv:1604.00772; the ``cma`` package, ``--seed`` (1), population 10, initial step
``--sigma`` decades).  Each candidate is a whole mu design
(:func:`robustdesign.design.mu.synthesis.mu_synthesis`: the D-K iteration of
the registered spec with the candidate's weights, box fractions and gain
block, reduced to the registered order), never a tuned controller, judged
on the evaluator:

* C1: ``V_nom``;
* C2: ``V1 + 0.3 V2`` with the boxes as a constraint: the worst closed-loop
  spectral radius over the weakly damped faces of the M1 and M2 boxes
  (``hinf_weights.weakly_damped_face``: 128 corners each, every gear slope)
  above 0.9996 costs ``1e5`` per unit of radius;
* every requirement not met costs 20, an unstable model 1000, a spec the
  synthesis rejects 10000; the last two plus 100 per decade of distance
  from the start, so that a generation of failures still points the way
  back (CMA-ES would stop on the flat fitness).

The search prints each improvement and writes the best point as JSON
(``--out``); :mod:`robustdesign.design.mu.weights` holds the result.
Deterministic: fixed seed, no clock in the objective.

The record.  Both sets were found by CMA-ES on the benchmark's cost
(every candidate a whole
D-K design, reduced, on the evaluator; C2 with the weakly damped faces of
the M1 and M2 boxes as a constraint):

* C1, judged on Mnom alone: the search shrinks the k1 block to a few per
  cent of the gear curve and the gain block to x1.1 (the x2.5 and 2 ms
  checks are the evaluator's, not the design's): for C1, mu-synthesis
  degenerates to nearly nominal performance at the design slope, the
  blocks acting as a regularizer, and the lag ``Wp`` (low-frequency gain
  ``kp zero / pole`` ~ 5000) is what makes the loop stiff.  V_nom 64.15 ->
  52.85 (the earlier Nelder-Mead search of six of these numbers had
  stalled at 64.15; with the unshrunk blocks at 67.8).
* C2: the whole M2 box (its twelve factors over their ranges, k1 over the
  gear curve times M2's range) and the x2.5 gain block, as in the
  benchmark; the real blocks are treated as complex in the iteration.  The
  search keeps the box and the gain block and moves the weights only,
  from the hinf method's C2 numbers (``designs/specs/mu.py``, ``PARAMS``): V1 + 0.3 V2
  108.07 -> 99.98, with ``alpha`` 1.93 (the performance block counts
  more than the box: the robust performance level is far above 1 and
  promises no robust performance) and a lag ``Wp`` of low-frequency gain
  ``kp zero / pole`` = 181 (before ``alpha``).  The box still shapes the
  loop: the same weights on a box shrunk to 5 % (and a x1.1 gain block)
  give 97.1, but a worst radius of 0.99981 on the weakly damped faces
  against the full box's 0.99956.  The search
  before this one, from the first mu spec with the box fractions and the
  gain block searched too, had stalled at 112.18: the start's weights, not
  the box, held it back.  What the whole box does is checked, not promised
  by the design: the worst-case search (``robustdesign robust``) and the
  mixed-mu bound of ``four_mass.box_stability`` (0.86 over M2 on its
  default grid, ``designs/mu.py``).

C1's runs (``designs/mu_weights.py C1``): 400 evaluations
from the earlier spec, V_nom 64.15 -> 54.18, then 300 more at step 0.15 ->
52.85; rounded to four digits, V_nom 52.852.

C2's runs (``designs/mu_weights.py C2 --start C2-box
--fix k1_fraction,box_fraction,gain``: the whole M2 box and the x2.5 gain block
kept, the weights searched from the hinf method's C2 numbers, where V1 + 0.3 V2
is 108.07; 250 evaluations at step 0.15 -> 103.09; ``--start`` that point 200
at step 0.08 -> 101.12 (seed 2 at step 0.2 found nothing better); from there
200 at step 0.05, seed 3 -> 99.98).  The search before, from the first mu spec
with the box fractions and the gain block searched too, had stalled at 112.18
(k1's range x0.77, the others x1.09, gains 0.52 ... 14).  Full precision: four
digits moved the earlier C2's V1 by 2.
"""
from __future__ import annotations

import json
import warnings

import numpy as np

import robustdesign as rd
from hinf_weights import weakly_damped_face  # designs/hinf_weights.py, beside this script
from robustdesign.analysis.robust import BoxLoop
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.shipped import shipped_value
from robustdesign.design.mu import weights as muw
from robustdesign.design.mu.synthesis import mu_design_from, mu_synthesis
from robustdesign.design.reduction import evaluate_target
from robustdesign.evaluation import Evaluator
from _search import arguments, cma_search  # designs/_search.py, beside this script

#: Where the searches start: the mu specs shipped before the search (C2's
#: constant Wp as a lag with zero = pole).
START = {
    "C1": {"kp": 2.85, "zero": 103.0, "pole": 9.10, "wu_dc": 0.1299, "wu_wc": 27.76,
           "wu_hf": 7.771, "shift": 2.105, "wn": 6.808e-4, "wt_dc": 0.134, "wt_wc": 3217.0,
           "wt_hf": 51.5, "wv": 1.0, "alpha": 1.0, "k1_fraction": 0.182, "box_fraction": 1.0,
           "gain": 1.269, "gamma_excess": 0.02},
    "C2": {"kp": 1.191, "zero": 10.0, "pole": 10.0, "wu_dc": 0.1327, "wu_wc": 130.0,
           "wu_hf": 7.112, "shift": 2.542, "wn": 3.73e-4, "wt_dc": 0.07444, "wt_wc": 120.0,
           "wt_hf": 44.82, "wv": 1.0, "alpha": 0.05, "k1_fraction": 1.0, "box_fraction": 1.0,
           "gain": 2.5, "gamma_excess": 0.02},
}
#: ``--start C2-box``: the hinf method's C2 numbers (``designs/specs/hinf.py`` ``PARAMS``, without its
#: spring channel: the box is the uncertainty) on the whole M2 box and the x2.5 gain block.
START["C2-box"] = dict({k: v for k, v in shipped_value("hinf", "PARAMS")["C2"].items()
                        if k not in ("stiffness_radius", "wk")},
                       alpha=1.0, k1_fraction=1.0, box_fraction=1.0, gain=2.5, gamma_excess=0.02)
FIXED = {"C1": ("alpha", "box_fraction", "gamma_excess"), "C2": ()}
RADIUS = 0.9996


def coordinates(target: str, fix: tuple = ()) -> tuple:
    """The searched coordinates: all but the target's :data:`FIXED` and ``fix``."""
    return tuple(k for k in muw.MU_PARAMETERS if k not in FIXED[target] + tuple(fix))


class Objective:
    """The search's cost of one point (log10 coordinates), see the module docstring."""

    def __init__(self, target: str, start: dict, fix: tuple = ()):
        self.bench = rd.load_benchmark()
        self.target, self.start = target, dict(start)
        self.names = coordinates(target, fix)
        self.x0 = np.log10([self.start[k] for k in self.names])
        self.evaluator = Evaluator(self.bench, keep_signals=False)
        self.c1 = rd.load_controller("designs/controllers/mu_C1.json")
        self.faces = []
        for name in ("M1", "M2"):
            box = UncertaintyBox.from_benchmark(self.bench, name)
            self.faces.append((box, weakly_damped_face(box)))
        self.initial = muw.c2_start().controller(self.bench) if target == "C2" else None

    def distance(self, x) -> float:
        return 100.0 * float(np.linalg.norm(np.asarray(x) - self.x0))

    def params(self, x) -> dict:
        p = dict(self.start)
        p.update(zip(self.names, (10.0 ** np.asarray(x)).tolist()))
        return p

    def controller(self, p: dict):
        design = mu_design_from(p, self.target, self.bench)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return mu_synthesis(self.bench, design.spec, order=design.order,
                                initial=self.initial).controller

    def __call__(self, x) -> float:
        try:
            c = self.controller(self.params(x))
            ev, V = evaluate_target(self.evaluator, self.target, c, {"C1": self.c1})
        except Exception:               # a spec the synthesis or the truncation rejects
            return 1e4 + self.distance(x)
        if V is None:
            return 1e3 + self.distance(x)
        penalty = 20.0 * len(ev.failures)
        if self.target == "C2":
            r = max(float(BoxLoop(c, box).radii(face)[0].max()) for box, face in self.faces)
            penalty += 1e5 * max(0.0, r - RADIUS)
        return V + penalty


def search(target: str, start: dict, budget: int, sigma: float, out: str | None,
           seed: int = 1, fix: tuple = ()) -> dict:
    f = Objective(target, start, fix)
    return cma_search(f, f.x0, f.params, target, budget, sigma, out, seed,
                      tolflatfitness=budget)


def main(argv=None):
    a, start = arguments(__doc__, START, argv, fixable=muw.MU_PARAMETERS)
    start.setdefault("gamma_excess", 0.02)      # the JSONs written before it was searched
    best = search(a.target, start, a.budget, a.sigma, a.out, a.seed, a.fix)
    print(json.dumps(best, indent=1))


if __name__ == "__main__":
    main()
