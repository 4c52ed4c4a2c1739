"""Speed of the box analysis (``make bench``): a profile of one ``robustdesign robust`` run.

Runs the analysis of ``robustdesign robust designs/controllers/<design>_C2.json
--set M2`` with the command's defaults (1024 Sobol' points, 32 nonlinear runs,
seed 0, serial backend unless ``--backend``/``--workers`` say otherwise) in this
process, as the command does (``evaluation.boxcheck.search_box``: the
certification beside the nonlinear runs; a version without it runs them one
after the other), and prints

* the wall and CPU time of each phase: the linear search (nominal, corners,
  samples, local maximization of the radius, its confirmation), the margin
  searches, the upper-margin bisection, the certification and the nonlinear
  runs;
* per hot function: calls, total and per-call wall time (inclusive, so nested
  functions are counted in their callers too);
* the load average before and after (the machine is shared: a figure taken
  under load is between the CPU time and a few times it).

With ``--cli`` it also times the command itself in a new process (start and
import included); with ``--every-c2`` it times the command for every shipped
C2 (``designs/controllers/*_C2.json``), one after the other, each line with the
load average.  Asserts nothing.

Run: ``.venv/bin/python benchmarks/bench_robust.py [--design tuned] [--set M2]
[--cli] [--every-c2] [--backend local --workers 2]``.
"""
from __future__ import annotations

import argparse
import functools
import importlib
import os
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = str(Path(sys.executable).with_name("robustdesign"))

#: Phases of one analysis: (module, function, phase); a call counts for its phase when
#: no other phase is active on its thread (``_search_radius`` also runs inside
#: ``_upper_margin``).
PHASES = [("robustdesign.analysis.robust", "_search_radius", "radius search + confirmation"),
          ("robustdesign.analysis.robust", "_confirm_radius", "radius search + confirmation"),
          ("robustdesign.analysis.robust", "_search_margins", "margin searches"),
          ("robustdesign.analysis.robust", "_upper_margin", "upper-margin bisection"),
          ("robustdesign.analysis.certify", "certified_margin", "certification")]

#: Hot functions: (module, attribute path); those a version lacks are skipped.
HOT = [("robustdesign.analysis.robust", "BoxLoop.radii"),
       ("robustdesign.analysis.robust", "BoxLoop.margins"),
       ("robustdesign.analysis.robust", "_local"),
       ("robustdesign.analysis.robust", "_exact_margins"),
       ("robustdesign.analysis.robust", "_ray_scale"),
       ("robustdesign.analysis.robust", "_ray_scales"),
       ("robustdesign.analysis.certify", "certify_box"),
       ("robustdesign.analysis.certify", "subbox_test"),
       ("robustdesign.analysis.certify", "_small_gain"),
       ("robustdesign.analysis.certify", "_split_dim"),
       ("robustdesign.evaluation.worstcase", "judge"),
       ("robustdesign.evaluation.worstcase", "judge_many")]


class Profile:
    """Inclusive wall time and calls of wrapped functions, and the wall time of each phase.

    Phases may overlap in time when they run on different threads; the
    screen is the time from the candidates' construction to the radius search.
    """

    def __init__(self):
        self.calls = defaultdict(int)
        self.wall = defaultdict(float)
        self.phase_wall = defaultdict(float)
        self.marks = {}
        self.local = threading.local()     # the active phases, per thread
        self.lock = threading.Lock()
        self.undo = []

    def _wrap(self, owner, attr: str, label: str, phase: str | None):
        fn = getattr(owner, attr)

        @functools.wraps(fn)
        def timed(*a, **k):
            active = self.local.__dict__.setdefault("active", [])
            top = phase is not None and not active
            if phase is not None:
                active.append(phase)
            w0 = time.perf_counter()
            if label == "_search_radius" and top:
                self.marks.setdefault("screen_end", w0)
            try:
                return fn(*a, **k)
            finally:
                w1 = time.perf_counter()
                with self.lock:
                    self.calls[label] += 1
                    self.wall[label] += w1 - w0
                    if label == "_candidates":
                        self.marks.setdefault("screen_start", w1)
                    if phase is not None:
                        active.pop()
                        if top:
                            self.phase_wall[phase] += w1 - w0

        setattr(owner, attr, timed)
        self.undo.append((owner, attr, fn))

    def install(self):
        robust = importlib.import_module("robustdesign.analysis.robust")
        self._wrap(robust, "_candidates", "_candidates", None)
        for mod, name, phase in PHASES:
            self._wrap(importlib.import_module(mod), name, name, phase)
        for mod, path in HOT:
            owner = importlib.import_module(mod)
            *parents, attr = path.split(".")
            for p in parents:
                owner = getattr(owner, p)
            if hasattr(owner, attr):   # older or newer versions lack some
                self._wrap(owner, attr, path, None)
        return self

    def remove(self):
        for owner, attr, fn in reversed(self.undo):
            setattr(owner, attr, fn)


def profile(design: str, set_: str, backend: str, workers: int | None) -> None:
    from robustdesign import load_benchmark, load_controller
    from robustdesign.analysis.uncertainty import UncertaintyBox

    try:                 # the command's path: the certification beside the nonlinear runs
        from robustdesign.evaluation.boxcheck import search_box
    except ImportError:  # a version without it: one after the other
        search_box = None
    from robustdesign.analysis.robust import robust_stability
    from robustdesign.evaluation.worstcase import worst_case_performance

    bench = load_benchmark()
    ctrl = load_controller(ROOT / "designs" / "controllers" / f"{design}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, set_)
    prof = Profile().install()
    marks = {}

    def stage(name, fraction=0.0):
        marks.setdefault(name, time.perf_counter())

    try:
        w0, c0 = time.perf_counter(), time.process_time()
        if search_box is not None:
            lin, nl = search_box(ctrl, box, set_, samples=1024, runs=32, seed=0,
                                 backend=backend, workers=workers, progress=stage)
        else:
            lin = robust_stability(ctrl, box, samples=1024, seed=0)
            marks["nonlinear runs"] = time.perf_counter()
            nl = worst_case_performance(ctrl, box, set=set_, samples=32, seed=0,
                                        points=[w.point for w in lin.worst.values()],
                                        backend=backend, workers=workers)
        w2, c2 = time.perf_counter(), time.process_time()
    finally:
        prof.remove()
    m = prof.marks
    w1 = marks["nonlinear runs"]
    rows = [("screen (nominal, corners, samples)", m["screen_end"] - m["screen_start"])]
    rows += [(ph, prof.phase_wall[ph]) for ph in dict.fromkeys(p[2] for p in PHASES)]
    rows += [("start to the nonlinear runs", w1 - w0),
             (f"nonlinear runs ({nl.runs}, {backend}) to the end", w2 - w1)]
    print(f"\n{design} C2 over the {set_} box ({lin.evaluations} points x 5 slopes; "
          f"worst radius {lin.worst['radius'].value:.7f}, nonlinear met {nl.met})")
    print(f"{'phase (wall; phases on two threads overlap)':<44} {'wall s':>8}")
    for name, w in rows:
        print(f"{name:<44} {w:8.2f}")
    print(f"{'total':<44} {w2 - w0:8.2f}   ({c2 - c0:.2f} s CPU, all threads)")
    print(f"\n{'function (inclusive wall)':<34} {'calls':>7} {'wall s':>8} {'per call ms':>12}")
    for name in sorted(prof.calls, key=lambda k: -prof.wall[k]):
        n = prof.calls[name]
        print(f"{name:<34} {n:7d} {prof.wall[name]:8.2f} {1e3 * prof.wall[name] / n:12.2f}")


def time_cli(design: str, set_: str) -> None:
    import resource

    cmd = [CLI, "robust", f"designs/controllers/{design}_C2.json", "--set", set_, "--json"]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    print(f"\n$ {' '.join(cmd[1:])}: {wall:.1f} s wall, {cpu:.1f} s CPU, exit {proc.returncode}"
          f" (load {_load()})")


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--design", default="tuned")
    ap.add_argument("--set", default="M2")
    ap.add_argument("--backend", default="serial", choices=("serial", "local"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--cli", action="store_true", help="also time the command in a new process")
    ap.add_argument("--every-c2", action="store_true",
                    help="also time the command for every shipped C2")
    args = ap.parse_args()
    print(f"load average before: {_load()}")
    profile(args.design, args.set, args.backend, args.workers)
    if args.cli:
        time_cli(args.design, args.set)
    if args.every_c2:
        for path in sorted((ROOT / "designs" / "controllers").glob("*_C2.json")):
            time_cli(path.name.removesuffix("_C2.json"), args.set)
    print(f"\nload average after: {_load()}")


if __name__ == "__main__":
    main()
