"""``robustdesign robust CONTROLLER``: worst case of a C2 over an uncertainty box.

The linear analysis (:func:`robustdesign.analysis.robust.robust_stability`:
worst closed-loop spectral radius and margins, the stability margin's
bounds) and the nonlinear search
(:func:`robustdesign.evaluation.worstcase.worst_case_performance`: settling,
torque noise, limit cycles) over the box of ``--set`` (or a box of your own,
``--box``), judged by that set's requirements (BENCHMARK.md, "Uncertainty
boxes"); ``--corners`` adds every corner of the box to the nonlinear
search.  The evaluator's stability tests of C2 on Mnom (loop gain x2.5,
4 samples of delay: BENCHMARK.md, "Requirements") are run too, and margin
requirements of the user's (``--min-gm``, ``--min-pm``, ``--min-dm``,
``--min-disk``) are judged on the worst margins found over the box.
``--no-certify`` leaves out the certified lower bound of the margin (JSON
``linear.margin.lower_computed`` false; the table says "not computed");
``--certify-steps`` searches it longer; ``--certificate FILE`` checks a
stored certificate instead (``analysis.box_certificate``; by default the one
of ``../certificates/<controller>_<set>.json.gz`` beside the controller's
folder, if there is one, as for the shipped C2s): the verdict says
"proven stable over the box" only when a certified margin is at least 1.  The
verdict line names every rule checked and every rule left out.  Exit
status: 0 when nothing found violates a checked requirement, 1 when
something does, 2 for bad input.
"""
from __future__ import annotations

import argparse
import json
import math

from .common import (OptionError, add_definition, add_progress, check_controller_file,
                     controller_from, positive_number, whole_number, workers_count)

__all__ = ["add_parser", "parse_box", "run", "stability_tests", "margin_checks",
           "rules_checked"]


def add_parser(sub) -> None:
    """Add the ``robust`` sub-command to the CLI's sub-parsers."""
    p = sub.add_parser("robust", help="worst case of a C2 over an uncertainty box (M1, M2)")
    p.add_argument("controller", help="a .json or .mat controller file, or 'pid'")
    p.add_argument("--set", default="M2",
                   help="the box and the requirements' rule: M1 or M2, any case (default M2)")
    p.add_argument("--box", metavar="RANGES",
                   help="a box of your own instead of the set's: name=r (factor in [1-r, 1+r]) "
                        "or name=lower:upper, comma-separated, e.g. k1=0.3,Jm=0.9:1.2")
    p.add_argument("--samples", type=whole_number, default=1024,
                   help="space-filling points of the linear search (default 1024)")
    p.add_argument("--runs", type=whole_number, default=32,
                   help="space-filling points of the nonlinear search (default 32; 0: none)")
    p.add_argument("--seed", type=whole_number, default=0, help="seed of the samples (default 0)")
    p.add_argument("--corners", action="store_true",
                   help="also simulate every corner of the box in the nonlinear search "
                        "(2^n runs: 4096 for M1 or M2, about a minute)")
    p.add_argument("--backend", choices=("serial", "local", "dask"), default="serial",
                   help="where the nonlinear runs go (default serial)")
    p.add_argument("--workers", type=workers_count, default=None, help="workers of the backend")
    p.add_argument("--min-gm", type=positive_number, metavar="DB",
                   help="require both gain margins at least DB dB over the box (upper "
                        ">= DB, lower <= -DB)")
    p.add_argument("--min-pm", type=positive_number, metavar="DEG",
                   help="require a phase margin of at least DEG deg (computed at the nominal "
                        "and at the worst point of every searched margin)")
    p.add_argument("--min-dm", type=positive_number, metavar="MS",
                   help="require a delay margin of at least MS ms over the box")
    p.add_argument("--min-disk", type=positive_number, metavar="ALPHA",
                   help="require a symmetric disk margin alpha of at least ALPHA over the box")
    p.add_argument("--certify", action=argparse.BooleanOptionalAction, default=True,
                   help="compute the certified lower bound of the margin beside the nonlinear "
                        "runs (default; --no-certify: the searches alone, faster)")
    p.add_argument("--certify-steps", type=whole_number, default=1, metavar="N",
                   help="attempts of the certified margin's bisection (default 1: half the "
                        "destabilizing scale found; each more halves the gap, at more time)")
    p.add_argument("--certificate", metavar="FILE",
                   help="check this stored certificate (analysis.box_certificate) instead of "
                        "computing one; a rejected one is reported and proves nothing")
    p.add_argument("--json", action="store_true", help="print the JSON document")
    add_definition(p)
    add_progress(p, quiet="no progress line")
    p.set_defaults(func=run)


def parse_box(text: str, bench, name: str):
    """``"k1=0.3,Jm=0.9:1.2"`` -> :class:`UncertaintyBox` (``name=r`` or ``name=lo:hi``).

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> parse_box("k1=0.3, Jm=0.9:1.2", load_benchmark(), "mine").upper.tolist()
    [1.3, 1.2]
    """
    from ..analysis.uncertainty import UncertaintyBox, UncertaintyError

    ranges = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq:
            raise UncertaintyError(f"box range {item!r} must read name=r or name=lower:upper")
        if key in ranges:
            raise UncertaintyError(f"parameter {key} is given twice")
        try:
            parts = [float(v) for v in value.split(":")]
        except ValueError:
            raise UncertaintyError(f"range of {key} must be numbers, got {value.strip()!r}") from None
        if len(parts) not in (1, 2):
            raise UncertaintyError(f"range of {key} must be r or lower:upper, got {value!r}")
        ranges[key] = parts[0] if len(parts) == 1 else tuple(parts)
    if not ranges:
        raise UncertaintyError("names no parameter (want e.g. k1=0.3,Jm=0.9:1.2)")
    return UncertaintyBox.from_ranges(ranges, bench, name)


def _failures(lin, nl) -> list[str]:
    from ..analysis.uncertainty import off_nominal

    out = []
    w = lin.worst["radius"]
    if not lin.stable:
        out.append(f"unstable: linearized loop at k1 = {w.k1:.4g} Nm/rad (pole modulus "
                   f"{w.value:.7g}) at {off_nominal(w.factors, '.4g', ', ')}")
    if nl is not None:
        seen = set()
        for v in nl.failures:  # worst first: one line per kind (unstable, Ts1.., TNOISE)
            for f in v.failures:
                kind, _, rest = f.partition(":")
                key = kind + (rest.split()[0] if kind == "settling" else "")
                if key in seen:
                    continue
                seen.add(key)
                out.append(f"{f} (nonlinear run) at {off_nominal(v.factors, '.4g', ', ')}")
        if nl.failures:
            out.append(f"{len(nl.failures)} of {nl.runs} simulated models violate a requirement")
    return out


def _num(x):
    return None if x is None or not math.isfinite(x) else float(x)


def stability_tests(ctrl, bench) -> dict:
    """The evaluator's stability tests of ``ctrl`` on Mnom, as the evaluator runs them.

    Loop gain x``gain_factor`` and ``delay_test_samples`` samples of delay
    (BENCHMARK.md, "Requirements"): the nonlinear run of the benchmark's
    sequence and the linearized loop at every gear slope
    (:func:`robustdesign.evaluation.checks.stability_of`).

    Returns
    -------
    dict
        Test name (``"gain"``, ``"delay"``) -> ``{"what", "stable", "reason",
        "radius"}``.
    """
    from ..evaluation.checks import stability_of
    from ..evaluation.requirements import stability_tests as tests
    from ..simulate import Simulator

    sim, req, out = Simulator(bench, workers=1), bench.requirements, {}
    for test, (gain, delay) in tests(bench).items():
        st = stability_of(sim.run("nom", ctrl, gain=gain, delay=delay), sim.plant("nom"), bench)
        what = (f"loop gain x{req.gain_factor:g}" if test == "gain"
                else f"delay {req.delay_test_samples} samples")
        out[test] = {"what": what, "stable": st.stable, "reason": st.reason(),
                     "radius": st.radius}
    return out


#: Margin requirements: option -> (worst-case quantity, unit, the requirement's text).
MARGIN_RULES = {"min_gm": ("gain", "dB", "gain margins >= {:g} dB"),
                "min_pm": ("pm", "deg", "phase margin >= {:g} deg"),
                "min_dm": ("delay", "ms", "delay margin >= {:g} ms"),
                "min_disk": ("disk", "", "disk margin alpha >= {:g}")}


def _phase_margin(lin):
    """Smallest phase margin (deg) at the nominal and at every worst point found."""
    from ..analysis.margins import loop_margins

    import numpy as np

    loop, best = lin.loop, None
    cands = [(np.zeros(loop.box.dim), s) for s in range(loop.slopes.size)]
    cands += [(w.point, w.segment) for w in lin.worst.values()]
    for point, seg in cands:
        lm = loop_margins(loop.ctrl, loop.box.members(point, loop.delay)[seg], check=False)
        if lm.stable and (best is None or lm.pm < best[0]):
            best = (float(lm.pm), loop.box.factors(point), float(lm.pm_omega))
    return best


def margin_checks(lin, args) -> dict:
    """The margin requirements asked for, judged on the worst margins of ``lin``.

    Gain margins in dB (``20 log10``; the lower one as its distance below
    0 dB), the delay margin in ms, the disk margin as alpha (Seiler, Packard
    and Gahinet, "An introduction to disk margins", IEEE CSM 40(5), 2020),
    the phase margin in deg at the nominal and the worst points
    (:func:`_phase_margin`).  Returns option -> ``{"rule", "worst", "unit",
    "limit", "met", "parameters"}``.
    """
    out = {}
    for opt, (q, unit, text) in MARGIN_RULES.items():
        limit = getattr(args, opt, None)
        if limit is None:
            continue
        worst, where = None, None
        if q == "gain":
            vals = []
            if "gain_upper" in lin.worst:
                w = lin.worst["gain_upper"]
                vals.append((20 * math.log10(w.value) if w.value > 0 else -math.inf, w.factors))
            if "gain_lower" in lin.worst:
                w = lin.worst["gain_lower"]
                vals.append((-20 * math.log10(w.value) if w.value > 0 else math.inf, w.factors))
            if vals:
                worst, where = min(vals, key=lambda v: v[0])
        elif q == "pm":
            found = _phase_margin(lin)
            if found is not None:
                worst, where = found[0], found[1]
        elif q in lin.worst:
            w = lin.worst[q]
            worst, where = (1e3 * w.value if q == "delay" else w.value), w.factors
        out[opt] = {"rule": text.format(limit), "worst": _num(worst), "unit": unit,
                    "limit": limit, "met": worst is not None and worst >= limit,
                    "parameters": None if where is None else
                    {k: round(v, 6) for k, v in where.items()}}
    return out


#: Units of the JSON document's numbers (``"units"`` in ``robust --json``).
UNITS = {"worst.radius": "1 (closed-loop pole modulus)", "worst.k1": "Nm/rad",
         "worst.parameters": "factor on the nominal", "margin": "factor k on the box size",
         "linear.worst_margins.gain_upper/gain_lower": "x (loop gain factor)",
         "linear.worst_margins.delay": "s", "linear.worst_margins.disk": "alpha",
         "linear.*.omega": "rad/s", "nonlinear.worst.e1..e8": "mm",
         "nonlinear.worst.Ts1..Ts4": "s", "nonlinear.worst.TNOISE/TMAX/TRMS": "Nm",
         "nonlinear.worst.limit_cycle": "m (peak-to-peak, late window)",
         "requirements.margins.worst/limit": "the margin's unit (dB, deg, ms or alpha)"}


def _extra_failures(tests: dict, margins: dict) -> list[str]:
    from ..analysis.uncertainty import off_nominal

    out = [f"unstable: C2 on model Mnom with {t['what']}, {t['reason']}"
           for t in tests.values() if not t["stable"]]
    for m in margins.values():
        if not m["met"]:
            shown = "none (no stable point)" if m["worst"] is None else (
                f"{m['worst']:.4g}{' ' + m['unit'] if m['unit'] else ''}")
            where = off_nominal(m["parameters"] or {}, ".4g", ", ")
            out.append(f"margin: {m['rule']} not met, worst {shown} at {where}")
    return out


def _short_rules(nl, tests: dict, margins: dict) -> str:
    """The rules of the verdict in a few words (the ``checked:`` line has them in full)."""
    out = ["linear stability over the box",
           "settling, TNOISE and limit cycles" + (" NOT checked (--runs 0)" if nl is None
                                                  else f" on {nl.runs} nonlinear runs")]
    out += [f"Mnom {t['what']}" for t in tests.values()]
    out += [m["rule"] for m in margins.values()]
    return ", ".join(out)


def rules_checked(lin, nl, bench, set_name: str, tests: dict, margins: dict) -> list[str]:
    """What the verdict rests on, one phrase per rule (and the rules left out)."""
    from ..evaluation.worstcase import set_rule

    band, limit = set_rule(bench, set_name)
    settle = [e.settle for e in bench.sequence.events if e.settle]
    out = [f"linearized loop stable at every gear slope ({lin.evaluations} points searched)"]
    if nl is None:
        out.append("NOT checked: settling, torque noise, limit cycles (no nonlinear runs)")
    else:
        out.append(f"{nl.runs} nonlinear runs (rule of {set_name}): no divergence or "
                   f"sustained limit cycle, {settle[0]}..{settle[-1]} < {limit:g} s in a "
                   f"{1e3 * band:g} mm band, TNOISE < {bench.requirements.tnoise_max:g} Nm")
    out.append("on Mnom: stable with " + " and with ".join(t["what"] for t in tests.values()))
    out += [m["rule"] for m in margins.values()]
    return out


def _beside(controller: str, set_name: str):
    """The certificate stored beside a controller file's folder, if any
    (``analysis.box_certificate.shipped_certificate``)."""
    from pathlib import Path

    from ..analysis.box_certificate import shipped_certificate

    path = Path(controller)
    if path.suffix != ".json":
        return None
    found = shipped_certificate(path.parent, path.stem, set_name)
    return None if found is None else str(found)


def _stored_certificate(path):
    """The certificate file of ``--certificate`` (None without one); bad files are bad input."""
    if path is None:
        return None
    from ..analysis.box_certificate import load_certificate

    try:
        return load_certificate(path)
    except ValueError as exc:
        raise OptionError(f"--certificate: {exc}") from None


def _set_of(text: str, bench, own_box: bool) -> str:
    """``--set`` matched to the definition's names in any case ("m2" -> "M2")."""
    from ..evaluation.worstcase import set_rule

    names = list(bench.uncertainty) + ([] if not own_box else ["nom"])
    match = [n for n in names if n.lower() == text.strip().lower()]
    if not match:
        raise OptionError(f"--set: unknown set {text!r}; the definition's boxes are "
                          f"{', '.join(bench.uncertainty) or 'none'}")
    try:
        set_rule(bench, match[0])
    except Exception as exc:
        raise OptionError(f"--set: {exc}") from None
    return match[0]


#: The stages of one analysis and their usual shares of its time (benchmarks/bench_robust.py),
#: for the progress line's estimate of the time left.
STAGES = {"screen": 4.0, "searches": 2.0, "upper bound": 1.5, "nonlinear runs": 3.0,
          "certification": 1.0}


def run(args) -> int:
    """Run ``robustdesign robust`` (see the module docstring)."""
    check_controller_file(args.controller)
    from ..analysis.uncertainty import UncertaintyBox, UncertaintyError
    from ..benchmark import load_benchmark
    from ..evaluation.boxcheck import search_box
    from ..progress import ProgressLine, stages

    bench = load_benchmark(args.definition)
    args.set = _set_of(args.set, bench, args.box is not None)
    try:
        box = (parse_box(args.box, bench, "custom") if args.box is not None
               else UncertaintyBox.from_benchmark(bench, args.set))
    except UncertaintyError as exc:
        raise OptionError(f"--box: {exc}") from None
    ctrl = controller_from(args.controller, bench)
    if args.certificate is None and args.certify and args.box is None:
        args.certificate = _beside(args.controller, args.set)
    stored = _stored_certificate(args.certificate)
    line = ProgressLine.for_command(args.progress, args.quiet)
    try:
        # settling worst cases sit at corners the samples miss: --corners adds them
        lin, nl = search_box(ctrl, box, args.set, samples=args.samples, runs=args.runs,
                             seed=args.seed, certify=args.certify or stored is not None,
                             certify_steps=args.certify_steps, certificate=stored,
                             recompute=False,
                             nonlinear=bool(args.runs or args.corners),
                             points=list(box.corners()) if args.corners else [],
                             backend=args.backend, workers=args.workers,
                             progress=stages(line, STAGES))
    finally:
        line.close()
    check = lin.certificate_check                 # the stored certificate's, checked beside the runs
    tests = stability_tests(ctrl, bench)
    margins = margin_checks(lin, args)
    failures = _failures(lin, nl) + _extra_failures(tests, margins)
    rules = rules_checked(lin, nl, bench, args.set, tests, margins)
    w = lin.worst["radius"]
    doc = {"set": args.set, "box": box.name, "controller": ctrl.name, "stable": lin.stable,
           "worst": {"radius": w.value, "k1": w.k1,
                     "parameters": {k: round(v, 6) for k, v in w.factors.items()}},
           "margin": {"lower": _num(lin.margin_lower), "upper": _num(lin.margin_upper),
                      "proven": lin.proven,
                      **{k: v for k, v in lin.to_dict()["margin"].items()
                         if k.startswith("critical_")},
                      "certificate_check": None if check is None else
                      {"ok": check.ok, "reason": check.reason, "file": args.certificate}},
           "requirements": {"met": not failures, "failures": failures, "checked": rules,
                            "stability_tests": tests, "margins": margins},
           "units": UNITS,
           "linear": lin.to_dict(), "nonlinear": None if nl is None else nl.to_dict()}
    if args.json:
        print(json.dumps(doc, indent=1, allow_nan=False))
    else:
        if check is not None:
            print(f"{args.certificate}: {check}")
        print(lin.table())
        if nl is not None:
            print()
            print(nl.table())
        print()
        print("checked: " + "; ".join(rules))
        print("requirements over the box: " + ("no violation found" if not failures
                                                else f"{len(failures)} violation(s)")
              + f" (rules checked: {_short_rules(nl, tests, margins)})")
        for f in failures:
            print(f"  - {f}")
    return 0 if not failures else 1
