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
   nonlinear runs per box).

Writes ``designs/controllers/tuned_{C1,C2}.json`` and prints each stage's
table, each design's verification and the evaluation of the pair.
``--scale`` multiplies every budget (0.1 for a quick look); the seeds are
fixed, so a run is reproducible on any number of workers.
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from _common import CONTROLLERS, run  # designs/_common.py, beside this script

from robustdesign.design import registry


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--scale", type=float, default=1.0, help="budget multiplier")
    ap.add_argument("--out", type=Path, default=CONTROLLERS)
    args = ap.parse_args(argv)

    def scaled(spec):
        return dataclasses.replace(spec, workers=args.workers,
                                   budget=max(8, int(spec.budget * args.scale)),
                                   pid_budget=max(8, int(spec.pid_budget * args.scale)))

    specs = {k: scaled(s) for k, s in registry.get("tuned").defaults().items()}
    results = run("tuned", specs, out=args.out)
    return 0 if all(r.met for r in results.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
