"""Speed of the robust-stability certificate (``make bench``): find one, store it, check it.

For one shipped C2 over one box: the destabilizing scale found by
``robust_stability`` (no certification), then
``box_certificate.certified_margin`` (``--steps`` bisection attempts from
0.8 of it, ``--budget`` items per gear segment), the certificate saved and
loaded back, and ``BoxCertificate.check`` timed.  Prints the lower and upper
bounds, their ratio, the items of the proof, the wall times and the load
average.  Asserts nothing.

Run: ``.venv/bin/python benchmarks/bench_certificate.py [--design loopshape] [--set M2]
[--steps 3] [--budget 12000] [--save FILE]`` (``--save``: store the certificate found, as
the shipped ones in ``designs/certificates`` were).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default="loopshape")
    ap.add_argument("--set", default="M2")
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--budget", type=int, default=12000)
    ap.add_argument("--save", type=Path, default=None,
                    help="also store the certificate found there (e.g. designs/certificates/"
                         "<design>_C2_<set>.json.gz)")
    args = ap.parse_args()

    from robustdesign import load_benchmark, load_controller
    from robustdesign.analysis.box_certificate import certified_margin, load_certificate
    from robustdesign.analysis.robust import robust_stability
    from robustdesign.analysis.uncertainty import UncertaintyBox

    bench = load_benchmark()
    ctrl = load_controller(ROOT / "designs" / "controllers" / f"{args.design}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, args.set)
    print(f"certificate of {args.design} C2 over {args.set}; load average "
          f"{os.getloadavg()[0]:.2f}")
    t0 = time.perf_counter()
    res = robust_stability(ctrl, box, margins=False, certify=False)
    k_max = res.margin_upper if res.margin_upper is not None else res.searched_scale
    print(f"  search: upper bound {res.margin_upper} (searched to x{res.searched_scale:.3g}) "
          f"in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    lower, cert, info = certified_margin(ctrl, box, k_max, steps=args.steps, budget=args.budget)
    found = time.perf_counter() - t0
    for k, ok, why in info["attempts"]:
        print(f"    attempt x{k:.4g}: {'certified' if ok else 'not certified: ' + why}")
    if cert is None:
        print(f"  find: none certified in {found:.1f} s")
        return
    ratio = f"{lower / res.margin_upper:.3f}" if res.margin_upper else "-"
    print(f"  find: lower {lower:.4g}, upper {res.margin_upper}, ratio {ratio}, "
          f"{cert.items} items, {found:.1f} s")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cert.json"
        cert.save(path)
        size = path.stat().st_size
        t0 = time.perf_counter()
        check = load_certificate(path).check(ctrl, box, bench)
        print(f"  check: {check} in {time.perf_counter() - t0:.2f} s ({size / 1e3:.0f} kB)")
    if args.save is not None:
        cert.save(args.save)
        print(f"  saved to {args.save}")
    print(f"  load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
