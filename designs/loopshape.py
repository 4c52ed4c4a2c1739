"""Glover-McFarlane loop-shaping design of C1 (Mnom) and C2 (Mnom, M1, M2).

Run from the repository root::

    .venv/bin/python designs/loopshape.py
    .venv/bin/robustdesign design loopshape --out designs/controllers --force   # the same

Each controller: shape the plant with ``W1 = kp (s + wi)/s (s/wd + 1)/(s/wl + 1)``
(a PI with a lead), robustly stabilize the shaped plant of one design member
(:func:`robustdesign.design.loopshape.loopshape`, with a prescribed degree of
stability sigma), then reduce the order to the lowest that still meets every
requirement on the evaluator and keeps the worst-case Ms within 10 % of the
full-order controller's.  The shaping numbers are the registered method's
default specs (``designs/specs/loopshape.py``: a Nelder-Mead
search of V over (kp, wi, wd, wl/wd, sigma) on the evaluator; C2 on the
stiff, light corner model M2:2 at its stiffest slope, see the record below).  C2 is designed for the M2 box: its
weights come from the search continued with a penalty on the box's worst
radius, and its order is the lowest that also keeps the closed-loop spectral
radius over the whole M2 box (corners, Sobol' samples, local search) at most
``box_radius`` (M1's box lies inside M2's).

Record of C2's stability margin (2026-12-21): designed on M1:2 the C2 was
destabilized by M2 grown only x1.04 (its full order x1.037): the stiffest,
lightest, least damped corner grown by 1.1 (Ja 0.67, k 1.33, d and f 0.45) is
unstable at 50 rad/s, k1 = 133 Nm/rad.  A grid over kp (250-650), wd (30-75),
wl/wd (4-10), wi and sigma (1.8-4.5) on M1:2 found no point stable on M2 x1.1
(radius <= 0.99998, 16-32 Sobol' points) that also passes the gain x2.5 and 4-sample
delay tests: more gain buys the margin and loses those tests.  The same
weights designed on M2:2 at its stiffest slope (k1 = 130 Nm/rad), the M2 box's
stiff, light corner model, keep M2 x1.1 stable (worst radius 0.999796 found)
and pass every test at order 6; V rises from 133.4 to 140.1.  The spec now
asks for that margin (``BoxRequirement(..., margin=1.1)``).  Scratch runs:
``kp, wd, wl/wd, sigma -> worst radius on M2 x1.1`` with
``robustdesign.design.loopshape.box_worst_radius``.

Writes ``designs/controllers/loopshape_{C1,C2}.json`` and prints each
design's spec, table, verification, worst-case margins and the evaluation.

Record of C2's box penalty: the point of the search without it (kp = 279.2,
wi = 2.795, wd = 75.86, wl/wd = 6.17, sigma = 2.678) is unstable at the M2
box's heavy corner (radius 1.00028); with the penalty on the corners' largest
radius above 0.9994 the search moved to more lead lower down (wd 76 -> 58)
and a little less integral action.
"""
from __future__ import annotations

from _common import run  # designs/_common.py, beside this script


def main():
    run("loopshape")


if __name__ == "__main__":
    main()
