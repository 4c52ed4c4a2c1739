"""Robust stability of a shipped C2 over the M1 and M2 boxes: samples, the proof, mixed mu.

Run from the repository root::

    .venv/bin/python designs/mu_box.py [NAME ...]     # default: mu tuned hinf

For each C2 and box: the largest closed-loop spectral radius of the sampled
loop (``evaluation.checks.linearized_radii``, exact ZOH of each model) over
the box's 2^12 corners' seeded subset and uniform samples at every gear
slope; the proven margin, from the certificate shipped beside the
controllers (``designs/certificates``, checked in full: zero exclusion of
the exact sampled loop over all frequencies, ``analysis.box_certificate``);
then, for comparison, the mixed-mu upper bound per slope
(``design.mu.four_mass.box_stability``: the sampled LFT with its ZOH
uncertainty channels, on a frequency grid: an estimate, not a proof).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import robustdesign as rd
from robustdesign.analysis.box_certificate import load_certificate
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.mu.four_mass import box_factors, box_stability
from robustdesign.evaluation.checks import linearized_radii
from robustdesign.plant import Plant

CONTROLLERS = Path(__file__).resolve().parent / "controllers"
CERTIFICATES = Path(__file__).resolve().parent / "certificates"


def sampled_worst(ctrl, bench, box: str, n: int = 300, seed: int = 0):
    """(largest radius, its k1, its factors) over ``n`` seeded points (half corners)."""
    factors = box_factors(bench, box)
    rng = np.random.default_rng(seed)
    worst = (0.0, None, None)
    for i in range(n):
        d = rng.choice([-1.0, 1.0], len(factors)) if i % 2 else rng.uniform(-1, 1, len(factors))
        f = {p.name: p.centre + p.half_width * x for p, x in zip(factors, d)}
        for k1, r in linearized_radii(Plant.from_factors(bench, "sample", f), ctrl, bench.h):
            if r > worst[0]:
                worst = (r, k1, f)
    return worst


def proven(ctrl, bench, name: str, box: str) -> str:
    """What the shipped certificate of ``name``'s C2 proves over ``box`` (checked in full)."""
    paths = sorted(CERTIFICATES.glob(f"{name}_C2_*.json.gz"))
    if not paths:
        return "no certificate shipped"
    t0 = time.perf_counter()
    scale, check = load_certificate(paths[0]).margin_for(ctrl, UncertaintyBox.from_benchmark(
        bench, box))
    took = f"checked in {time.perf_counter() - t0:.1f} s"
    if scale is None:
        return f"not proven ({check.reason}; {took})"
    return f"stable over {box} x{scale:.4g}{' (the whole box)' if scale >= 1 else ''}, {took}"


def main(names):
    bench = rd.load_benchmark()
    for name in names:
        ctrl = rd.load_controller(CONTROLLERS / f"{name}_C2.json")
        for box in ("M1", "M2"):
            t0 = time.perf_counter()
            r, k1, _ = sampled_worst(ctrl, bench, box)
            print(f"{name}_C2 over {box}: largest radius of 300 seeded samples x 5 slopes "
                  f"{r:.6f} at k1 = {k1:.4g} ({'stable' if r < 1 else 'UNSTABLE'}), "
                  f"{time.perf_counter() - t0:.1f} s", flush=True)
            print(f"  proven: {proven(ctrl, bench, name, box)}", flush=True)
            t0 = time.perf_counter()
            print(box_stability(ctrl, bench, box, name=f"{name}_C2"))
            print(f"  ({time.perf_counter() - t0:.1f} s)\n", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or ["mu", "tuned", "hinf"])
