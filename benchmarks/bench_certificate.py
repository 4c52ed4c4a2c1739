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

``--shipped``: instead, one line per stored certificate in ``designs/certificates``: its
scale, items (passivity items among them) and the time to check it; with ``--find``
also the time to find it again at its scale (``--budget`` items per segment; the larger
M2 ones need up to 150,000).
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
    ap.add_argument("--shipped", action="store_true",
                    help="time the check (and with --find, the finding) of every stored one")
    ap.add_argument("--find", action="store_true")
    args = ap.parse_args()
    if args.shipped:
        return shipped(args.find, args.budget)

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


def shipped(find: bool, budget: int) -> None:
    """Check (and find again) every certificate in ``designs/certificates``."""
    from robustdesign import load_controller
    from robustdesign.analysis.box_certificate import find_certificate, load_certificate
    from robustdesign.analysis.uncertainty import UncertaintyBox

    print(f"stored certificates; load average {os.getloadavg()[0]:.2f}")
    print(f"  {'certificate':<22} {'scale':>6} {'items':>7} {'passive':>7} {'check':>8}"
          + (f" {'find':>8}" if find else ""))
    for path in sorted((ROOT / "designs" / "certificates").glob("*_C2_*.json.gz")):
        name, rest = path.name.split("_C2_")
        box = UncertaintyBox.from_benchmark(set=rest.split(".")[0])
        ctrl = load_controller(ROOT / "designs" / "controllers" / f"{name}_C2.json")
        cert = load_certificate(path)
        t0 = time.perf_counter()
        ok = cert.check(ctrl, box)
        line = (f"  {path.name.split('.')[0]:<22} {cert.scale:>6.4g} {cert.items:>7} "
                f"{sum(int(c.passive.sum()) for c in cert.covers):>7} "
                f"{time.perf_counter() - t0:>6.2f} s")
        if not ok:
            line += f"  {ok}"
        if find:
            t0 = time.perf_counter()
            again, info = find_certificate(ctrl, box, cert.scale, budget=budget)
            line += (f" {time.perf_counter() - t0:>6.1f} s" if again is not None
                     else f"  not found again: {info['reason']}")
        print(line, flush=True)
    print(f"  load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
