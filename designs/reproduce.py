"""Redesign the shipped pairs from their specs and judge them by each method's tolerance.

Run from the repository root (``make reproduce``)::

    .venv/bin/python designs/reproduce.py                 # every registered method
    .venv/bin/python designs/reproduce.py sliding lmi     # some of them
    .venv/bin/python designs/reproduce.py --out DIR       # also keep the redesigned files

Each method is designed again through the registry
(:func:`robustdesign.design.registry.design_pair`, the same call as
``robustdesign design``) into a temporary folder, and compared with
``designs/controllers/<method>_{C1,C2}.json`` by
:func:`robustdesign.design.reproduce.compare_pair`: the same order, the
frequency response within the method's tolerance (``Method.reproducibility``;
not compared for the chaotic iterative methods), the design's own
``verify()``, every requirement met and V within the stated slack.  It prints
one table per method, then the environment (library versions, the BLAS
kernel, the CPU), and exits 0 when every method is reproduced, 1 otherwise.
The whole run takes about an hour and a half on two cores, most of it ``tuned`` and
``polished``.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import robustdesign as rd
from robustdesign.analysis.family import PlantFamily
from robustdesign.design import registry
from robustdesign.design.reproduce import compare_pair
from robustdesign.environment import summary
from robustdesign.evaluation import Evaluator

SHIPPED = Path(__file__).resolve().parent / "controllers"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("methods", nargs="*",
                    help=f"methods to redesign (default: all of {', '.join(registry.names())})")
    ap.add_argument("--out", type=Path, help="keep the redesigned files in this folder")
    args = ap.parse_args(argv)
    unknown = [m for m in args.methods if m not in registry.names()]
    if unknown:
        ap.error(f"unknown method {unknown[0]!r}; registered: {', '.join(registry.names())}")
    names = args.methods or registry.names()
    bench = rd.load_benchmark()
    family = PlantFamily.from_benchmark(bench)
    evaluator = Evaluator(bench, keep_signals=False)
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        for name in names:
            t0 = time.perf_counter()
            fresh = registry.design_pair(name, bench=bench, family=family, verify=False)
            registry.save_pair(name, fresh, out)
            shipped = {k: rd.load_controller(SHIPPED / f"{name}_{k}.json") for k in fresh}
            rep = compare_pair(name, fresh, shipped, registry.get(name).reproducibility,
                               family, evaluator)
            print(rep, f"\n  ({time.perf_counter() - t0:.0f} s)\n", flush=True)
            ok &= rep.ok
    print(summary())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
