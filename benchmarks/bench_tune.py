"""Throughput of the tuner's candidate evaluations: prints figures, asserts nothing.

Measures, on this machine, for C1 candidates (3 runs each: Mnom, gain x2.5,
delay 4) and C2 candidates (22 runs: M1, M2, gain, delay), all of which pass
the linear screen and are simulated, with the exact per-segment integrator
(the default, "after") and with RK4 (the reference integrator, "before"):

1. evaluations per second in the calling process (``backend="serial"``), the
   candidates one by one (``map``) and in batches (``map_batches``: their runs in
   compiled calls of several runs, the metrics taken as runs finish);
2. evaluations per second on the local process pool with 1 and 2 workers, in
   batches, and the speed-up of 2 over 1;
3. for the exact path, the same on a Dask ``LocalCluster`` with 2 single-threaded
   worker processes.

"per core" is one evaluation over the CPU time a worker spends on it (a loaded
machine does not inflate CPU time as it does wall time); the machine's load
average is printed with every figure.  Every backend is warmed up first (worker
start, numba cache, per-worker simulator); the times are of the ordered map
alone, best of ``--repeats``.  The scores of every backend are checked to be
identical, bit for bit.  Last, two short tunings end to end, pool start included
(``--tune-c1``, ``--tune-c2`` evaluations): their wall time and evaluations per second.

Run: ``nice -n 10 .venv/bin/python benchmarks/bench_tune.py [--repeats N]``.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from robustdesign.design.structures import PID, Biquad, Structure
from robustdesign.design.tune import TuningObjective
from robustdesign.parallel import DaskBackend, ProcessBackend, SerialBackend

#: The tuned C2 of designs/tuned.py (a PID with two damping biquads; it meets
#: every requirement); the candidates are small perturbations of it, so every
#: one passes the linear screen and is simulated.
CENTER = Structure((PID(157.7, 314.14, 9.0595, 0.001585),
                    Biquad(19.274, 0.24495, 7.3418, 0.013091),
                    Biquad(6.2721, 0.11556, 7.4603, 0.035986)), 5e-4, "bench")


class Timed:
    """The objective on one candidate, also returning the worker's CPU seconds."""

    def __init__(self, objective):
        self.objective = objective

    def __call__(self, x):
        t = time.process_time()
        score = self.objective(x)
        return score, time.process_time() - t


class TimedBatch:
    """The objective on a batch of candidates, with the worker's CPU seconds per candidate."""

    def __init__(self, objective):
        self.objective = objective

    def __call__(self, xs):
        t = time.process_time()
        scores = self.objective.batch(xs)
        cpu = (time.process_time() - t) / len(xs)
        return [(s, cpu) for s in scores]


def candidates(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [CENTER.x0 + 1e-4 * rng.standard_normal(CENTER.n_params) for _ in range(n)]


def best_time(run, repeats: int):
    """Best wall time of ``run()`` after one warm-up call, and its last output."""
    run()                                  # every worker: start, numba cache, simulator
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t)
    return min(times), out


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


def measure(target: str, integrator: str, n: int, repeats: int, dask: bool) -> dict:
    obj = TuningObjective(CENTER, target, integrator=integrator)
    one, batch = Timed(obj), TimedBatch(obj)
    xs = candidates(n)
    rows = [("serial, one by one", SerialBackend, lambda b: b.map(one, xs)),
            ("serial, batches", SerialBackend, lambda b: b.map_batches(batch, xs, size=8)),
            ("local x1, batches", lambda: ProcessBackend(1, import_main=True), lambda b: b.map_batches(batch, xs)),
            ("local x2, batches", lambda: ProcessBackend(2, import_main=True), lambda b: b.map_batches(batch, xs))]
    if dask:
        rows.append(("dask x2, batches", lambda: DaskBackend(workers=2),
                     lambda b: b.map_batches(batch, xs)))
    rate, scores = {}, {}
    for label, make, run in rows:
        with make() as b:
            t, out = best_time(lambda: run(b), repeats)
        scores[label] = [o[0] for o in out]
        cpu = statistics.median(o[1] for o in out)
        rate[label] = n / t
        workers = 2 if "x2" in label else 1
        print(f"{target} {integrator:5s} {label:19s} {n:3d} evaluations ({scores[label][0].runs} "
              f"runs each) in {t:6.2f} s: {n / t:6.1f} evals/s, {n / t / workers:6.1f} per "
              f"worker; worker CPU {1e3 * cpu:6.1f} ms per evaluation = {1 / cpu:6.1f} evals/s "
              f"per core  (load {_load()})", flush=True)
    same = all(s == scores["serial, one by one"] for s in scores.values())
    print(f"{target} {integrator:5s} speed-up 2 vs 1 worker: "
          f"{rate['local x2, batches'] / rate['local x1, batches']:.2f}; identical scores on "
          f"every backend and batching: {same}", flush=True)
    return {"rate": rate, "scores": scores}


def tuning_time(budget_c1: int, budget_c2: int) -> None:
    """Short tunings end to end (CMA-ES, batches, 2 workers): from mu's C1 on V_nom, and from
    the shipped tuned C2 on the listed models, both as pole/zero structures."""
    from pathlib import Path

    from robustdesign import load_controller
    from robustdesign.design.pole_zero import pole_zero_structure
    from robustdesign.design.tune import tune

    controllers = Path(__file__).resolve().parents[1] / "designs" / "controllers"
    c1 = load_controller(controllers / "mu_C1.json")
    for target, start, budget, partner in (("C1", c1, budget_c1, None),
                                           ("C2", load_controller(controllers / "tuned_C2.json"),
                                            budget_c2, load_controller(controllers /
                                                                       "tuned_C1.json"))):
        s = pole_zero_structure(start)
        t = time.perf_counter()
        res = tune(s, target, budget=budget, sigma0=0.01, seed=1, backend="local", workers=2,
                   partner=partner, callback=None)
        dt = time.perf_counter() - t
        print(f"tuning {target} from {start.name} ({s.n_params} pole/zero coordinates): "
              f"{res.evaluations} evaluations in {dt:.1f} s = {res.evaluations / dt:.1f} "
              f"evals/s with 2 workers, start included (load {_load()})", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--tune-c1", type=int, default=240, help="budget of the short C1 tuning")
    ap.add_argument("--tune-c2", type=int, default=48, help="budget of the short C2 tuning")
    args = ap.parse_args(argv)
    print(f"cores {os.cpu_count()}, load average {_load()} at start "
          "(the cores are shared: wall-clock figures are lower bounds)")
    for target, n in (("C1", 48), ("C2", 12)):
        before = measure(target, "rk4", n, args.repeats, dask=False)
        after = measure(target, "exact", n, args.repeats, dask=True)
        b, a = before["rate"]["serial, batches"], after["rate"]["serial, batches"]
        close = all(abs(x.cost / y.cost - 1) < 1e-3 for x, y in
                    zip(after["scores"]["serial, batches"], before["scores"]["serial, batches"]))
        print(f"{target} exact vs RK4 (serial, batches): {a / b:.2f}x the evaluations per "
              f"second; every cost within 0.1 % of RK4's: {close}\n", flush=True)
    tuning_time(args.tune_c1, args.tune_c2)
    print(f"load average {_load()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
