"""Every shipped C2's room on both boxes, at random models no search saw.

Run from the repository root::

    .venv/bin/python designs/room_check.py                  # 3000 + 3000 models per box
    .venv/bin/python designs/room_check.py --uniform 200 --biased 200 --pairs tuned,polished

For each shipped C2 (``designs/controllers/*_C2.json``) and each box (M1,
M2), the nonlinear evaluator judges ``--uniform`` uniform models and
``--biased`` corner-biased ones (each factor at one end of its range with
probability 0.7, uniform otherwise), drawn by ``numpy.random.default_rng``
seeded with ``(--seed, pair, box)``.  It prints the largest requirement ratio
(settling time or TNOISE over its limit; inf if unstable) of each kind, the
failures and the worst model.  The report's worst ratios are those its searches
found; this is the independent check beside them (README, "With room to
spare").  Exit status 1 when a model fails or a ratio exceeds ``--limit``.

Record of the run of 2026-12-21 (the defaults, 9 min on 2 cores; no model
failed; largest ratios, uniform / corner-biased, against the report's found
worst):

    pair        M1 uniform  biased  report    M2 uniform  biased  report
    hinf            0.5177  0.5557   0.561        0.3164  0.3392   0.341
    lmi             0.5088  0.5467   0.557        0.3195  0.3455   0.343
    loopshape       0.8318  0.8493   0.850        0.5295  0.6446   0.653
    mu              0.5092  0.5173   0.518        0.3257  0.3354   0.337
    polished        0.8178  0.8383   0.848        0.5012  0.6388   0.639
    qft             0.5695  0.5800   0.582        0.3204  0.3799   0.383
    sliding         0.5265  0.5645   0.567        0.3135  0.3764   0.377
    tuned           0.9285  0.9435   0.944        0.5644  0.7368   0.736
"""
from __future__ import annotations

import argparse
import sys
import time
import zlib
from pathlib import Path

import numpy as np

import robustdesign as rd
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.evaluation.worstcase import judge_many
from robustdesign.simulate import Simulator

CONTROLLERS = Path(__file__).resolve().parent / "controllers"


def draw(dim: int, uniform: int, biased: int, seed: tuple) -> np.ndarray:
    """``uniform`` uniform points of [-1, 1]^dim, then ``biased`` corner-biased ones."""
    rng = np.random.default_rng([zlib.crc32(str(s).encode()) for s in seed])
    pts = rng.uniform(-1.0, 1.0, (uniform + biased, dim))
    ends = np.where(rng.uniform(size=(biased, dim)) < 0.5, -1.0, 1.0)
    pts[uniform:] = np.where(rng.uniform(size=(biased, dim)) < 0.7, ends, pts[uniform:])
    return pts


def check(name: str, set: str, args, bench, sim) -> bool:
    """Judge one pair's C2 on one box; print a line; True when it keeps its room."""
    ctrl = rd.load_controller(CONTROLLERS / f"{name}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, set)
    pts = draw(box.dim, args.uniform, args.biased, (args.seed, name, set))
    t = time.perf_counter()
    plants = [box.plant(p, name=f"{set} point {i}") for i, p in enumerate(pts)]
    verdicts = judge_many(bench, sim, plants, ctrl, set, pts)
    ratios = np.array([v.ratio(bench) for v in verdicts])
    failed = sum(not v.met for v in verdicts)
    k = int(np.argmax(ratios))
    u = ratios[:args.uniform].max(initial=0.0)
    b = ratios[args.uniform:].max(initial=0.0)
    print(f"{name:10s} {set}  {u:8.4f}  {b:8.4f}  {failed:5d}  {time.perf_counter() - t:5.0f} s  "
          f"worst: {box.label(pts[k])}", flush=True)
    return failed == 0 and ratios[k] <= args.limit


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--uniform", type=int, default=3000)
    ap.add_argument("--biased", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=2027)
    ap.add_argument("--limit", type=float, default=0.95)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--pairs", default=None, help="comma-separated (default: every shipped C2)")
    args = ap.parse_args(argv)
    pairs = (args.pairs.split(",") if args.pairs else
             sorted(p.name[:-len("_C2.json")] for p in CONTROLLERS.glob("*_C2.json")))
    bench = rd.load_benchmark()
    sim = Simulator(bench, workers=args.workers)
    print(f"{'pair':10s} box  {'uniform':>8s}  {'biased':>8s}  fails   time  (largest ratios)")
    ok = [check(name, s, args, bench, sim) for name in pairs for s in ("M1", "M2")]
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
