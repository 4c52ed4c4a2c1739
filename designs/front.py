"""The trade-off front: what each robust-stability margin on M2 costs in V.

Run from the repository root::

    nice -n 10 .venv/bin/python designs/front.py            # every point, then --collect
    nice -n 10 .venv/bin/python designs/front.py --margin 1.3
    .venv/bin/python designs/front.py --collect             # front.json from the files

Each point is polished's C2 re-tuned with the margin of the front's specs
(``designs/specs/front.py``), written as ``designs/front/C2_margin_<m>.json``
(``none``: the listed models only).  ``--collect`` evaluates every point
(and the shipped polished C2, the point at 1.1) with polished's C1 and
analyses it over M2 (``robustdesign robust``: the proven and the found
margin), and writes ``designs/front/front.json``, which the report's
trade-off figure draws.

Record of the points shipped on 2026-12-21 (one worker each, two points at a
time on the two cores; seed 2005; cost = beta_1 V_1 + beta_2 V_2, the box
check of each round over M1, M2 and M2 grown by the margin):

    none   2000 evaluations on the listed models only: 87.354 -> 86.509 (849 s)
    x1.3   round  scenarios   cost    M1 r / q          M2 r / q          x1.3 r
               0          1  87.605  0.999532 0.873    0.999753 0.641    1.000045  +1
               1          2  88.099  0.999541 0.883    0.999764 0.645    0.999929  holds
               2p         2  87.754  0.999545 0.938    0.999764 0.688    0.999985  holds (850 s)
    x1.5       0          1  88.386  0.999513 0.829    0.999744 0.600    1.000122  +1
               1          2  89.270  0.999503 0.819    0.999753 0.607    1.000028  +1
               2          3  88.950  0.999515 0.856    0.999744 0.637    0.999984  holds
               3p         3  88.551  0.999543 0.882    0.999768 0.682    0.999943  holds (973 s)
    x1.8       0          1  89.812  0.999476 0.776    0.999736 0.555    1.000461  +1
               1          2  92.323  0.999426 0.629    0.999713 0.473    1.000158  +1
               2          3  90.785  0.999514 0.851    0.999753 0.639    0.999976  holds
               3p         3  90.059  0.999517 0.852    0.999753 0.641    0.999975  holds (1173 s)

Asked for x1.0 (the box itself), the same spec ended above the x1.1 point
(the shipped polished C2, 87.354), so it is not shipped: round 0 reached
86.914 unstable on M2 (radius 1.000898) and at ratio 0.987 on M1, and the
scenario rounds (+9, +8) brought it back at 87.869 (still unstable), 88.349
(holds) and, polished, 88.028 (1916 s).  Without the grown box the search
walks to the edge of stability; the x1.1 point is the front at x1.0 too.

The proven margins are the certificates of ``designs/front/certificates``
(``find_certificate(ctrl, M2, margin, budget=CERTIFICATE_BUDGET)`` at the
asked margin) and polished's shipped one: x1.3 is proven.  None was found
for the x1.5 and x1.8 points, each asked within 2 % of its destabilizing
scale: at 200,000 items per segment none at x1.5 (443 s) nor x1.8 (247 s),
nor at x1.45 (100,000, 220 s) nor x1.75 (200,000, 184 s).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import runpy
import time
import types
from pathlib import Path

import robustdesign as rd
from robustdesign.analysis.family import PlantFamily
from robustdesign.analysis.box_certificate import find_certificate, load_certificate
from robustdesign.analysis.robust import robust_stability
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.tune.registered import design_tuned
from robustdesign.evaluation import Evaluator
from robustdesign.evaluation.requirements import target_cost

HERE = Path(__file__).resolve().parent
FRONT = HERE / "front"
SPECS = runpy.run_path(str(HERE / "specs" / "front.py"))
#: Items per gear segment of the search for a point's certificate.
CERTIFICATE_BUDGET = 60000


def tag(margin) -> str:
    return "none" if margin is None else f"{margin:g}"


def point_file(margin) -> Path:
    return FRONT / f"C2_margin_{tag(margin)}.json"


def design(margin, workers: int) -> None:
    """Tune the front's point at ``margin`` and write its controller."""
    bench = rd.load_benchmark()
    spec = dataclasses.replace(SPECS["spec"](margin), workers=workers)
    print(f"front point, margin {tag(margin)}: {spec}\n", flush=True)
    partner = types.SimpleNamespace(
        controller=rd.load_controller(HERE / "controllers" / "polished_C1.json"))
    t0 = time.perf_counter()
    res = design_tuned(PlantFamily.from_benchmark(bench), spec, partner=partner, bench=bench,
                       progress=lambda s: print(s, flush=True))
    ctrl = dataclasses.replace(res.controller, name=f"front C2, margin {tag(margin)}")
    FRONT.mkdir(exist_ok=True)
    ctrl.save(point_file(margin))
    print(f"wrote {point_file(margin)}: cost {res.cost:.4f} in "
          f"{time.perf_counter() - t0:.0f} s\n", flush=True)


def collect() -> list[dict]:
    """Evaluate and analyse every point; write ``front.json``.

    The found margin is that of ``robustdesign robust --set M2`` (its searches),
    the destabilizing point kept at full precision in the M2 box's normalized
    coordinates; the proven one is the scale of the point's certificate (None
    without one).
    """
    bench = rd.load_benchmark()
    c1 = rd.load_controller(HERE / "controllers" / "polished_C1.json")
    m2 = UncertaintyBox.from_benchmark(bench, "M2")
    points = [(m, point_file(m)) for m in SPECS["MARGINS"]]
    points.append((1.1, HERE / "controllers" / "polished_C2.json"))
    rows = []
    for margin, path in sorted(points, key=lambda p: -1 if p[0] is None else p[0]):
        if not path.is_file():
            print(f"skipped {path.name}: not designed")
            continue
        c2 = rd.load_controller(path)
        ev = Evaluator(bench, keep_signals=False).evaluate(c1, c2)
        rs = robust_stability(c2, m2)
        crit = None if rs.critical_point is None else [float(t) for t in rs.critical_point]
        cert = _certificate(c2, m2, margin, path)
        lower = None if cert is None else load_certificate(HERE.parent / cert).scale
        V = {s: ev.sets[s].V for s in ("M1", "M2")}
        rows.append(dict(margin_asked=margin, file=str(path.relative_to(HERE.parent)),
                         V=ev.V, V1=V["M1"], V2=V["M2"], C2_cost=target_cost(bench, "C2", V),
                         margin_lower=lower, margin_upper=rs.margin_upper,
                         critical_point=crit, certificate=cert, met=ev.met))
        print(f"margin {tag(margin):>5}: V {ev.V:8.3f}  C2 cost {rows[-1]['C2_cost']:7.3f}  "
              f"M2 margin proven {lower} / found {rs.margin_upper}  met {ev.met}",
              flush=True)
    (FRONT / "front.json").write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def _certificate(ctrl, box, margin, path: Path) -> str | None:
    """A certificate of M2 grown by the asked ``margin`` (``CERTIFICATE_BUDGET`` items per
    gear segment; the shipped one for polished's C2): its path from the repository
    root, or None (no margin asked, or none found)."""
    shipped = HERE / "certificates" / f"{path.stem}_M2.json.gz"
    if path.parent.name == "controllers" and shipped.is_file():
        return str(shipped.relative_to(HERE.parent))
    if margin is None:
        return None
    cert, info = find_certificate(ctrl, box, margin, budget=CERTIFICATE_BUDGET)
    if cert is None:
        print(f"  no certificate of M2 x{margin:g}: {info.get('reason')}", flush=True)
        return None
    out = FRONT / "certificates" / f"{path.stem}_M2.json.gz"
    out.parent.mkdir(exist_ok=True)
    cert.save(out)
    return str(out.relative_to(HERE.parent))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--margin", action="append",
                    help="one point's margin (a number or 'none'); repeatable; default all")
    ap.add_argument("--collect", action="store_true", help="only write front.json")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    if not args.collect:
        margins = SPECS["MARGINS"] if not args.margin else [
            None if m == "none" else float(m) for m in args.margin]
        for m in margins:
            design(m, args.workers)
    collect()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
