"""Direct tuning of C1 and C2 on the benchmark cost, from the reference PID.

Run from the repository root (two worker processes by default)::

    nice -n 10 .venv/bin/python designs/tuned.py [--workers 2] [--scale 1.0]
    # or: nice -n 10 .venv/bin/robustdesign design tuned --out designs/controllers --force

Three CMA-ES stages, each starting where the previous one ended
(:class:`robustdesign.design.tune.TunedDesign`, the registered method's
default specs):

1. the four PID gains (Kp, Ki, Kd, Tf) from the reference PID, on V_nom;
2. C1 = that PID followed by two biquads that start as the identity, on V_nom
   (order 6): the biquads learn to damp the arm's resonances;
3. C2 = the same structure started at C1, on beta_1 V_1 + beta_2 V_2 over the
   twenty models of M1 and M2 (order 6), robust over the M1 and M2 boxes
   (:func:`robustdesign.design.tune.tune_robust`): the points of the boxes
   where the box check finds C1 (then each round's C2) unstable, too slow or
   too noisy are added as scenarios the next round must meet, until the check
   finds none (pole modulus <= 0.9998, settling and TNOISE <= 95 % of their
   limits over 1024 Sobol' points + the corners and 16 + the linear worst
   nonlinear runs per box, and every corner; M2 grown x1.1 stable).

Record of the run shipped on 2026-12-21 (``robustdesign design tuned``, 2 workers,
2330 s on a loaded machine).  The C2 shipped before held on M1 by 1 %: Ts4 =
2.972 s (ratio 0.991) at the corner Jm 0.95, Ja1 0.9, Ja2 and Ja3 1.1,
stiffnesses x0.9, dampers and frictions x0.8, which none of its nonlinear runs
had visited (all 4096 corners of M1 run in 59 s; the linear radius ranks that
corner 1266th, so it is no proxy).  The box check now runs every corner
nonlinearly and asks for stability on M2 grown x1.1.  The rounds:

    round  scenarios   cost    M1: radius, ratio   M2: radius, ratio, radius on M2 x1.1
        0          8   90.017  0.999582  0.975     0.999802  0.744  0.999838   +5
        1         13   95.308  0.999789  0.959     0.999830  0.772  0.999931   +5
        2         18   95.194  0.999524  0.937     0.999728  0.654  0.999757   holds
        3p        18   89.524  0.999572  0.944     0.999780  0.736  0.999856   holds

C1 came out at V_nom 58.57 (57.9 before: CMA-ES is chaotic in the last digits
of a rank), and the pair at V = 124.7 (123.4 before): the corners and the
margin cost 1.3.

Writes ``designs/controllers/tuned_{C1,C2}.json`` and prints each stage's
table, each design's verification and the evaluation of the pair.
``--scale`` multiplies every budget (0.1 for a quick look); the seeds are
fixed, so a run is reproducible on any number of workers.
"""
from __future__ import annotations

from _common import tuning_main  # designs/_common.py, beside this script


def main(argv=None) -> int:
    return tuning_main("tuned", __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    raise SystemExit(main())
