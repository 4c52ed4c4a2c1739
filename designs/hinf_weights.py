"""How the weights of the hinf method's defaults were found: CMA-ES on the benchmark cost.

Run from the repository root (a heavy job: ~1-2 s an evaluation)::

    nice -n 10 .venv/bin/python designs/hinf_weights.py C1 --budget 400 --start C1
    nice -n 10 .venv/bin/python designs/hinf_weights.py C2 --budget 700 --start C2

The coordinates are the fourteen numbers of
:func:`robustdesign.design.hinf.weights_from`, searched in log10 by CMA-ES
(Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772; the
``cma`` package, seed 1, population 10, initial step ``--sigma`` decades).
Each candidate is designed at full order on the method's design member
(:func:`robustdesign.design.hinf.hinf_mixsyn`), truncated to order 10
(``convert.balanced_truncation``) and judged on the evaluator:

* C1: ``V_nom`` (C1 is judged on Mnom only);
* C2: ``V1 + 0.3 V2`` (its share of V) with the M2 box as a constraint: the
  worst closed-loop spectral radius over the weakly damped face of the box
  (every damper and friction at its lower end, k1 at either end, every
  corner of the six inertia and arm-stiffness factors: 128 models, every
  gear slope; the face where the box searches of the earlier designs found
  their worst loops) above 0.9996 costs ``1e5`` per unit of radius;
* every requirement not met costs 20, an unstable model 1000, weights the
  synthesis rejects 10000.

The search prints each improvement and writes the best point as JSON
(``--out``); its numbers, to five digits, are what
``designs/specs/hinf.py`` holds.  The runs behind them (AB09MD reducer):

* C1: ``--start C1 --budget 400`` (cost 68.67 -> 62.09), then
  ``--start <its JSON> --budget 300 --sigma 0.15`` (-> 58.71);
* C2: ``--start C2 --budget 700`` (122.98 -> 97.53; run with this
  objective from a scratch copy of the script, before it was written
  here), then ``--start <its JSON> --budget 400 --sigma 0.15``, which found
  nothing better.

What the search changed against the earlier weights: a smaller prescribed
degree of stability (C1 0.95 rad/s, was 3.60; C2 1.26, was 3.40); a stronger
low-frequency tool weight (``kp zero / pole``: C1 67, was 1.26; C2 150, was
84); and the inputs of the tool torque and the spring channels scaled
(``wv``, ``wk``: C1 0.048 and 0.096, C2 3.56 and 0.22). In the earlier C1
those channels, which the controller can barely change (peaks of the shifted
loop near ``s = -sigma`` and at the motor's antiresonance), set gamma while
the tool-position channel stayed far below it, so the weights on the
performance did not shape the loop: its gain between 10 and 70 rad/s was
about 50 Nm/rad, a quarter of the other designs'; now about 200.

The design itself (``robustdesign design hinf``) then chooses the order and,
for C2, runs the adversarial box loop of ``design.hinf.method._design_for_box``.
Deterministic: fixed seed, no clock in the objective.
"""
from __future__ import annotations

import itertools
import json
import warnings

import numpy as np

import robustdesign as rd
from robustdesign.analysis.convert import balanced_truncation
from robustdesign.analysis.family import PlantFamily
from robustdesign.analysis.robust import BoxLoop
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.hinf import WEIGHT_PARAMETERS, hinf_mixsyn, weights_from
from robustdesign.design.reduction import evaluate_target
from robustdesign.evaluation import Evaluator
from _search import arguments, cma_search  # designs/_search.py, beside this script

#: The starting points: C2's are the registered defaults before the box requirement's
#: search; C1's the end of a first CMA-ES run from the earlier C1 defaults
#: (13 coordinates, without ``wv`` and ``wk``, numpy reducer: V_nom 70.33 -> 68.67).
START = {
    "C1": {"kp": 0.4748, "zero": 11.11, "pole": 7.481, "wu_dc": 0.1301, "wu_wc": 24.74,
           "wu_hf": 9.791, "shift": 4.102, "stiffness_radius": 9.534, "wn": 8.811e-4,
           "wt_dc": 0.2003, "wt_wc": 3231.0, "wt_hf": 3.551, "wv": 1.0, "wk": 1.0},
    "C2": {"kp": 7.909, "zero": 52.57, "pole": 4.944, "wu_dc": 0.1327, "wu_wc": 63.21,
           "wu_hf": 7.112, "shift": 3.397, "stiffness_radius": 58.26, "wn": 3.73e-4,
           "wt_dc": 0.07444, "wt_wc": 47.99, "wt_hf": 57.86, "wv": 1.0, "wk": 1.0},
}
#: ``integral - shift`` of each design (no effect on the controller, see weights_from).
GAP = {"C1": 0.1682, "C2": 1.448}
MEMBER = {"C1": "nom / k1=58.35", "C2": "nom / k1=79.17"}
RADIUS = 0.9996


def weakly_damped_face(box: UncertaintyBox) -> np.ndarray:
    """Normalized points of the box's weakly damped face (module docstring)."""
    lo, hi = dict(zip(box.names, box.lower)), dict(zip(box.names, box.upper))
    free = ("Jm", "Ja1", "Ja2", "Ja3", "k2", "k3")
    points = []
    for k1 in (lo["k1"], hi["k1"]):
        for ends in itertools.product((0, 1), repeat=len(free)):
            f = {n: lo[n] for n in ("d1", "d2", "d3", "fm", "fa")}
            f.update({n: (lo, hi)[e][n] for n, e in zip(free, ends)}, k1=k1)
            points.append(box.coordinates(f))
    return np.vstack(points)


class Objective:
    """The search's cost of one point (log10 coordinates), see the module docstring."""

    def __init__(self, target: str):
        bench = rd.load_benchmark()
        self.target, self.family = target, PlantFamily.from_benchmark(bench)
        self.evaluator = Evaluator(bench, keep_signals=False)
        self.c1 = rd.load_controller("designs/controllers/hinf_C1.json")
        self.box = UncertaintyBox.from_benchmark(bench, "M2")
        self.face = weakly_damped_face(self.box)

    def controller(self, params: dict):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = hinf_mixsyn(self.family[MEMBER[self.target]],
                              weights_from(params, GAP[self.target]), n_grid=20)
            if res.controller.order > 10:
                return balanced_truncation(res.full, 10).controller
            return res.controller

    def __call__(self, x) -> float:
        params = dict(zip(WEIGHT_PARAMETERS, (10.0 ** np.asarray(x)).tolist()))
        try:
            c = self.controller(params)
            ev, V = evaluate_target(self.evaluator, self.target, c, {"C1": self.c1})
        except Exception:               # weights the synthesis or the truncation rejects
            return 1e4
        if V is None:
            return 1e3
        penalty = 20.0 * len(ev.failures)
        if self.target == "C2":
            r, _ = BoxLoop(c, self.box).radii(self.face)
            penalty += 1e5 * max(0.0, float(r.max()) - RADIUS)
        return V + penalty


def search(target: str, start: dict, budget: int, sigma: float, out: str | None,
           seed: int = 1) -> dict:
    x0 = np.log10([start[k] for k in WEIGHT_PARAMETERS])
    return cma_search(Objective(target), x0,
                      lambda x: dict(zip(WEIGHT_PARAMETERS, (10.0 ** np.asarray(x)).tolist())),
                      target, budget, sigma, out, seed)


def main(argv=None):
    a, start = arguments(__doc__, START, argv)
    best = search(a.target, start, a.budget, a.sigma, a.out, a.seed)
    print(json.dumps(best, indent=1))


if __name__ == "__main__":
    main()
