"""Glover-McFarlane loop-shaping design of C1 (Mnom) and C2 (Mnom, M1, M2).

Run from the repository root::

    .venv/bin/python designs/loopshape.py

Each controller: shape the plant with ``W1 = kp (s + wi)/s (s/wd + 1)/(s/wl + 1)``
(a PI with a lead), robustly stabilize the shaped plant of one design member
(:func:`robustdesign.design.loopshape.loopshape`, with a prescribed degree of
stability sigma), then reduce the order to the lowest that still meets every
requirement on the evaluator and keeps the worst-case Ms within 10 % of the
full-order controller's.  The shaping numbers below were found by a
Nelder-Mead search of V (C1: V_nom; C2: V1 + 0.3 V2) over (kp, wi, wd,
wl/wd, sigma) on the evaluator, started from kp = 60, wi = 5, wd = 20,
wl = 200, sigma = 3 (C2: from C1's numbers, on the stiff, light corner model
M1:2, the design member from which every model of the family stays stable);
they are the design's spec, and this script re-derives the controllers from
them.  (A longer search finds V1 = 69.6 for C2, but with the disk margin on
M2:1 down from 0.23 to 0.13; the more robust point is kept.)

Writes ``designs/controllers/loopshape_{C1,C2}.json`` and prints each
design's table, the order reduction, worst-case margins and the evaluation.
"""
from __future__ import annotations

from _reduced_pair import run  # designs/_reduced_pair.py, beside this script

from robustdesign.analysis.family import PlantFamily
from robustdesign.design.loopshape import loopshape
from robustdesign.design.weights import shaping

#: (design member, kp, wi, wd, wl, sigma) per controller.
SPECS = {
    "C1": ("nom / k1=58.35", 208.52, 2.778, 65.772, 65.772 * 6.698, 2.781),
    "C2": ("M1:2 / k1=110", 279.211, 2.795, 75.862, 75.862 * 6.173, 2.678),
}


def design(key: str, family: PlantFamily, order: int | None = None):
    member, kp, wi, wd, wl, sigma = SPECS[key]
    return loopshape(family[member], shaping(kp, wi, wd, wl), shift=sigma, order=order,
                     name=f"loopshape {key}")


def main():
    run("loopshape", design)


if __name__ == "__main__":
    main()
