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
stiff model M2:8 at its stiffest slope, see the record below).  C2 is
designed for the M2 box, with a stability margin of 1.1: its
weights come from the search continued with a penalty on the box's worst
radius, and its order is the lowest that also keeps the closed-loop spectral
radius over the whole M2 box (corners, Sobol' samples, local search) at most
``box_radius`` (M1's box lies inside M2's).

Record of C2's stability margin (2026-12-21): designed on M1:2 the C2 was
destabilized by M2 grown only x1.04 (its full order x1.037): the stiffest,
lightest, least damped corner grown by 1.1 (Ja 0.67, k 1.33, d and f 0.45) is
unstable at 50 rad/s, k1 = 133 Nm/rad.  A grid over kp (250-650), wd (30-75),
wl/wd (4-10), wi and sigma (1.8-4.5) on M1:2 found no point stable on M2 x1.1
(radius <= 0.99998, 16-32 Sobol' points) that also passes the gain x2.5 and
4-sample delay tests: more gain buys the margin and loses those tests.  The
same weights designed on other members, at order 6 after the box reduction
(C2 with the shipped C1; V of the pair, worst radius found on M2 x1.1):

    M2:2 / k1 = 130     V 140.1   0.999796   (M2:2: the stiff, light corner)
    M2:2 / k1 = 102.9   V 139.7   0.999809   (kp 270: 138.8; wd 66: 138.9)
    M2:2 / k1 = 75.86   no order stable on M2 x1.1
    M2:8 / k1 = 128.2   V 133.9   0.999951   (shipped)

M2:8 keeps V below 135 (the limit every pair is held to); its margin is the
narrowest of the shipped C2s: destabilized at M2 x1.117 (found), proven
stable up to x1.1 (31,560 items, 39 s).  Scratch runs:
``robustdesign.design.loopshape.design_loopshape`` with these members and
``box_worst_radius`` on the grown box.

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
