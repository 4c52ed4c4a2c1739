"""The tuner run from other methods' shipped designs: mu's C1 and tuned's C2.

Run from the repository root (two worker processes by default)::

    nice -n 10 .venv/bin/python designs/polished.py [--workers 2] [--scale 1.0]
    # or: nice -n 10 .venv/bin/robustdesign design polished --out designs/controllers --force

CMA-ES from other designs (:class:`robustdesign.design.tune.TunedDesign` with
``start``, the registered pair's default specs ``designs/specs/polished.py``):

1. C1 from mu's shipped C1 (order 10) as pole/zero coordinates, on V_nom, then
   that result with two identity biquads appended (order 14), on V_nom again
   (``TunedDesign.then``);
2. C2 from tuned's shipped C2 (order 6) with two identity biquads appended
   (order 10), on beta_1 V_1 + beta_2 V_2 over the twenty listed models,
   robust over the M1 and M2 boxes with the margins of the tuned pair
   (:func:`robustdesign.design.tune.tune_robust`).

Record of the C1 shipped on 2026-12-21 (its second version; exact plant
maps, every settling time and TNOISE at most 98 % of its limit,
``margin=0.02``; 292 s on 2 workers with another run beside it):

    stage  order  evaluations  sigma  seed   V_nom
        1     10         3000   0.10     1   52.85 (mu) -> 51.90
        2     14         5000   0.05     3   51.90 -> 51.28

Ts4 = 2.84 s on Mnom, and 2.84 s under each of ten other noise seeds (V_nom
50.88 to 51.39 there).  How that path was found, single stages of 3000
evaluations at sigma 0.1 from every shipped C1: mu 51.90, QFT 51.77 (order
5), LMI 52.19, hinf 52.41, loopshape 53.67, tuned 58.57; the previous
polished C1 (52.59, below) did not move at sigma 0.1 or 0.2, a local optimum.
Stage 1 from mu with other seeds: 51.40 (seed 2), 52.19 (4), 52.57 (5), and
64.84 at sigma 0.15 (6); stage 2 from the 51.40 did not move (130 s).
QFT's C1 at sigma 0.15 (4000 evaluations) reached 51.55, but with Ts4 =
2.94 s, and it fails under each of ten other noise seeds (the 2 ms delay
test diverges, e.g. at t = 12.07 s with seed 1, and Ts4 reaches 3.09 s), so
it is not shipped.  The biquads from the start (mu's C1 + two biquads in
one stage at sigma 0.1, 6000 evaluations) stayed above 55 (stopped at 4700).
Continuing the shipped C1 did not move it: two more biquads at 60 and
100 Hz (sigma 0.03, 5000 evaluations), or none (sigma 0.02, stopped at 2731).

The first version (shipped earlier the same day), one stage of 8000
evaluations at sigma 0.02 from mu's C1 with the two biquads, on the RK4
reference: V_nom 52.85 -> 52.59, Ts4 = 2.71 s.  Without the margin that
search went to 51.09 with Ts4 = 2.998 s: a C1 tuned to the last samples of
the definition's noise sequence, over 3 s (up to 3.14 s) under 5 of 20 other
seeds; ``tests/test_noise_realizations.py`` now runs every shipped pair
under five other seeds.  With margin 0.05 it stood at 53.08 after 2000
evaluations (stopped); restarting the margin-0.02 search from the 51.09
controller stood at 52.98 after 2900 (stopped).

Where the rest of the gap to V = 115 lies (README, "Where the rest of the
gap..."): each search run again with one thing removed from a copy of the
definition (``dataclasses.replace`` of the loaded benchmark: ``noise.sigma =
0``, or ``requirements.gain_factor = 1`` with ``delay_test_samples = 1``),
exact maps, one worker each:

    C1 from the shipped C1, 3000 evaluations, sigma 0.03, seed 3, margin 0.02:
        as defined 51.28 (no move); no tests 51.28 (no move); no noise 48.06
    C1 from the first polished C1, 2500 evaluations, sigma 0.02, seed 2006:
        no tests 51.95; no noise 48.77 (86 s)
    C2 from polished's C2, the front's "none" spec (2000 at sigma 0.03, seed 2005):
        as defined 86.51; no noise 79.88 (581 s); no tests 87.07 (709 s)

One model alone, as Mnom of a copy (tests off, margin 0, 3000 evaluations
at sigma 0.05, seed 3): M1:1 from polished's C1 58.01, from its C2 64.48;
M2:1 (M2's band and limit) from the C1 56.33, from the C2 68.12.  M2's
models replaced by M1's (``model_sets["M2"]`` = M1's, margin 0): from
polished's C2 (2000 at sigma 0.03, seed 2005) 85.00 -> 84.50, V1 66.01 (494
s); from polished's C1 (2500 at sigma 0.05, seed 22) 81.95, V1 64.77, still
falling at the end, unstable on M2:1, 2, 4, 7 and 8 (393 s).  That C2 tuned
on all twenty models directly found no candidate meeting every requirement
in 780 evaluations (stopped); through M2's factors raised to 0.5 (1500
evaluations, 83.81 there), then 0.8 (1500, 86.64 there), then the real M2
(2000, seeds 31-33, 2 workers, 506 s in all) it ends at 88.28, above the
86.51 of polished's C2 on the same terms.

A high-frequency roll-off on C2 (polished's C2 has no zero near z = -1: its
gain is flat at 1452 from a quarter of the sample rate to Nyquist, where
the torque noise lives): polished's C2 times (z + a) / ((1 + a) z), a real
zero at -a with a pole at the origin, cuts M1's TNOISE from 0.851 to 0.694 Nm
at a = 0.6 (0.670 at a = 1), V1 + 0.3 V2 87.35 -> 87.05, but breaks the gain
test (x2.5: radius 1.017 at k1 = 100 Nm/rad).  Tuned from there on the
listed models, the front's "none" spec (2000 at sigma 0.03, seed 2005, one
worker, 777 s): a = 0.6 86.86 (TNOISE back up to 0.786), a = 1 87.07,
against 86.51 from polished's C2 as it is.  The noise the roll-off saves is
spent again on the gain margin.

Longer and wider C2 searches from polished's C2 on the listed models
(margin 0, 2 workers): continuing the front's "none" point (86.509, 4000 at
sigma 0.02, seed 2007) did not move in 600 (stopped); population 40 at
sigma 0.05 (3000, seed 2008) 86.91 (332 s); population 40 at sigma 0.03
(6000, seed 2009) 86.18 (655 s), continued at sigma 0.01 (seed 2010) 86.16
after 3600 with sigma down to 0.003 (stopped).  Budget is worth about 0.35
here, before the boxes take their 0.85.

Other C2 starts on the listed models, margin 0.05, 2000 evaluations at
sigma 0.1: mu's C2 (order 8) 86.85 (386 s), then with two biquads (25,
40 Hz, sigma 0.05) no move; QFT's 90.04 (290 s); LMI's at 88.83 after 550
(stopped: slow); from the shipped polished C1 (margin 0, sigma 0.05, 2500
evaluations) no candidate met every requirement (255 s).

C2 (shipped 2026-12-21, 21 min with other runs beside it), scenario rounds
(``TunedDesign.box``: the tuned pair's boxes), first
steps narrow (sigma 0.03, 1000 evaluations), 8 points per box and round:

    round  scenarios   cost    M1: radius, ratio   M2: radius, ratio, radius on M2 x1.1
        0          0   88.224  0.999571  0.983     0.999891  0.731  1.000100   +9
        1          9   88.201  0.999533  0.933     0.999746  0.677  0.999895   holds
        2p         9   87.354  0.999522  0.848     0.999742  0.639  0.999872   holds

A first try with wide steps (sigma 0.1, 3000 evaluations, 4 points per box
and round, polish 3000 at 0.05) left the boxes' feasible region: round 0
reached 86.97 with M2 unstable (radius 1.0024), the first round that held
cost 94.4, and its polishes (88.17, 87.88) broke Ts4 on M1 (ratio 0.99,
0.98) until the rounds ran out: it returned 94.4 after 36 minutes.

The pair: V = 0.6 x 51.28 + 66.05 + 0.3 x 71.00 = 118.1 (with the first C1
118.9; tuned 124.7, mu's C1 with tuned's C2 121.2).  Robust stability
margins of the C2 (``robustdesign robust``, certificates in
``designs/certificates``): M2 proven 1.12 / found 1.165, M1 proven 2.9 /
found 3.108.

Writes ``designs/controllers/polished_{C1,C2}.json`` and prints each stage's
table, each design's verification and the evaluation of the pair.
``--scale`` multiplies every budget (0.1 for a quick look); the seeds are
fixed, so a run is reproducible on any number of workers.
"""
from __future__ import annotations

from _common import tuning_main  # designs/_common.py, beside this script


def main(argv=None) -> int:
    return tuning_main("polished", __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    raise SystemExit(main())
