"""Mu-synthesis of C1 (Mnom) and C2 (the M2 box) by D-K iteration.

Run from the repository root::

    .venv/bin/python designs/mu.py        # or: .venv/bin/robustdesign design mu

Each controller: :func:`robustdesign.design.mu.synthesis.mu_synthesis` with the
method's own performance weights (:mod:`robustdesign.design.mu.weights`, in
the style of :mod:`robustdesign.design.hinf`) on the LFT of the four-mass
plant at the design slope 58.35 Nm/rad, the registered method's default specs
(``registry.get("mu").defaults()``, i.e. ``design.mu.synthesis._defaults``):

* C1: two real parameters, the gear slope and the loop gain, each block
  shrunk by C1's weight search (``weights.C1_K1_FRACTION``: k1 in 50.8 ...
  65.9 Nm/rad; ``weights.C1_GAIN``: x0.83 ... x1.27) with a lag ``Wp``
  (``weights.C1_SEARCHED``, found by a Nelder-Mead search of V_nom on the
  evaluator around the D-K design and its reduction): for C1, judged on Mnom
  alone, mu-synthesis degenerates to nearly nominal performance; whole-curve
  stability and the x2.5 / 2 ms checks are met (evaluator,
  ``tests/test_mu_box.py``), not certified by mu; order 10;
* C2: the twelve factors of the M2 box (BENCHMARK.md, "Uncertainty boxes";
  the LFT of ``design.mu.four_mass``, fourteen real channels with ``fa``
  repeated three times), the gear slope over the curve times M2's k1 range
  (11.7 ... 130 Nm/rad), and the loop gain; the error weights times 0.05
  so that the robustness channels count in the bound; the iteration starts
  from the scales of a full-order H-infinity loop (``weights.c2_start``):
  one D-step, one K-step (a second iteration lowers the bound but softens
  the loop, ``synthesis._defaults``); order 8.

The D-K iterations treat the real blocks as complex; C1's bound is not
monotone and the best iteration is kept (the reasons: each result's
``dk.monotone_note``).  Writes ``designs/controllers/mu_{C1,C2}.json``;
``designs/mu_box.py`` then checks C2 over the M1 and M2 boxes.

What mu says of the shipped C2 over the M2 box (robust stability: the mixed
real mu upper bound of the sampled LFT with the twelve M2 factors,
``four_mass.box_stability(c2, bench, "M2")``, at every gear slope): on the
default grid (150 frequencies, refined at the loop's pole frequencies) the
bound of the C2 shipped now (reduced by SLICOT AB09MD) peaks at 0.640,
0.707, 0.800, 0.883 and 0.931 at k1 = 16.7, 37.5, 58.4, 79.2 and
100 Nm/rad (138-147 rad/s): margin >= 1.07 on that grid.  The peak at
100 Nm/rad is sharp: on 592 frequencies (the 150 plus 0.25 rad/s steps
over 100-180 rad/s and 1 rad/s steps over 380-500 rad/s) it is 0.987 at
135.5 rad/s (the previous reduction's C2: 0.987 too).  Below 1 on the
grid, so no point of the box destabilizes the sampled-LFT loop at those
frequencies; a grid figure, not a certificate
between grid points, and the LFT is the ZOH approximation of the uncertain
channels.  That the whole box holds rests on the worst-case search
(``robustdesign robust``: largest radius 0.999566, seed 0 and seed 1 with
2048 samples).
"""
from __future__ import annotations

from _common import run  # designs/_common.py, beside this script


def main():
    run("mu")


if __name__ == "__main__":
    main()
