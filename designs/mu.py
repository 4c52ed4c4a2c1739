"""Mu-synthesis of C1 (Mnom) and C2 (the M2 box) by D-K iteration.

Run from the repository root::

    .venv/bin/python designs/mu.py
    .venv/bin/robustdesign design mu --out designs/controllers --force   # the same

Each controller: :func:`robustdesign.design.mu.synthesis.mu_synthesis` with the
method's own weights on the LFT of the four-mass plant at the design slope
58.35 Nm/rad, the registered method's default specs
(``registry.get("mu").defaults()``: :func:`robustdesign.design.mu.synthesis.mu_design_from`
of ``designs/specs/mu.py`` (``PARAMS``), found by the CMA-ES
searches of ``designs/mu_weights.py`` on the benchmark's cost):

* C1: two real parameters, the gear slope (a few per cent of the gear
  curve) and the loop gain (x1.1), with a lag ``Wp``: for C1, judged on
  Mnom alone, mu-synthesis degenerates to nearly nominal performance;
  whole-curve stability and the x2.5 / 2 ms checks are met (evaluator,
  ``tests/test_mu_box.py``), not certified by mu; three D-K iterations with
  first-order scales; order 10;
* C2: the whole M2 box (BENCHMARK.md, "Uncertainty boxes"; the LFT of
  ``design.mu.four_mass``, fourteen real channels with ``fa`` repeated
  three times: the twelve factors, k1 over the gear curve times M2's
  range) and the x2.5 loop-gain block; the iteration starts from the
  scales of a full-order H-infinity loop (``weights.c2_start``): one
  D-step, one K-step; order 8 (a second iteration does not lower this
  spec's complex-mu bound, 400.2 -> 403.2 on the design grid, so the
  iteration keeps the first loop).  The search moved the weights only (from
  the hinf method's C2 numbers); its constraint was the weakly damped
  faces of the M1 and M2 boxes (radius <= 0.9996).

The D-K iterations treat the real blocks as complex.  The registered
method reports each design's robust performance level on the design grid
refined at the loop's poles (``MuResult.with_level``), and ``verify()``
recomputes it on a grid three times as dense.  Writes
``designs/controllers/mu_{C1,C2}.json``; ``designs/mu_box.py`` then checks
C2 over the M1 and M2 boxes.

What mu says of the shipped C2 (robust stability: the mixed real mu upper
bound of the sampled LFT with the twelve factors,
``four_mass.box_stability(c2, bench, box)``, at every gear slope; mixed
bounds at every grid point): over the M2 box, on the default grid (150
frequencies, refined at the loop's pole frequencies), 0.633, 0.649, 0.721,
0.795 and 0.861 at k1 = 16.7, 37.5, 58.4, 79.2 and 100 Nm/rad (peaks at
116 rad/s, 422 rad/s for the softest slope): margin >= 1.16 on that grid;
on 422 frequencies (the 150 plus 0.25 rad/s steps over 95-145 rad/s and
1 rad/s steps over 390-460 rad/s) the peak is 0.874 at 113.8 rad/s (k1 =
100; margin >= 1.14; the C2 shipped before: 0.903).  Over the M1 box: at
most 0.328 (margin >= 3.05).  Below 1 on the grid, so no point of the box
destabilizes the sampled-LFT loop at those frequencies: a grid figure, not
a certificate between grid points, and the LFT is the ZOH approximation of
the uncertain channels.  The proof is the zero-exclusion certificate of the
exact sampled loop (``designs/certificates/mu_C2_M2.json.gz``, checked by
``designs/mu_box.py`` and ``robustdesign robust``): the M2 box is proven
stable up to x1.27 (``mu_C2_M1.json.gz`` proves M1 on its own); the worst-case
search finds an instability at x1.313 (largest radius on the box itself
0.999605 over M2, 0.999231 over M1, at seed 0 and at seed 1 with 2048
samples).  The robust
performance level (complex, the weighted loop) is 473: with these weights
the performance block is not met over the box as complex blocks, and the
benchmark's cost is the evaluator's.
"""
from __future__ import annotations

from _common import run  # designs/_common.py, beside this script


def main():
    run("mu")


if __name__ == "__main__":
    main()
