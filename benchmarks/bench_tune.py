"""Throughput of the tuner's candidate evaluations: prints figures, asserts nothing.

Measures, on this machine, for C1 candidates (3 runs each: Mnom, gain x2.5,
delay 4) and C2 candidates (22 runs: M1, M2, gain, delay), all of which pass
the linear screen and are simulated:

1. evaluations per second in the calling process (``backend="serial"``);
2. evaluations per second on the local process pool with 1 and 2 workers, and
   the speed-up of 2 over 1;
3. the same on a Dask ``LocalCluster`` with 2 single-threaded worker
   processes, and its overhead per evaluation and worker (wall time a worker
   spends per evaluation, minus the process pool's) with the same number of
   workers.

Besides wall-clock rates it prints the CPU time a worker spends per
evaluation, which a loaded machine does not inflate.

Every backend is warmed up first (worker start, numba cache, per-worker
simulator); the times are of the ordered ``map`` alone, best of ``--repeats``.
The numbers of every backend are checked to be identical.

Run: ``nice -n 10 .venv/bin/python benchmarks/bench_tune.py [--repeats N]``.
"""
from __future__ import annotations

import argparse
import os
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
    """The objective, also returning the CPU seconds the worker spent on it."""

    def __init__(self, objective):
        self.objective = objective

    def __call__(self, x):
        t = time.process_time()
        score = self.objective(x)
        return score, time.process_time() - t


def candidates(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [CENTER.x0 + 1e-4 * rng.standard_normal(CENTER.n_params) for _ in range(n)]


def best_time(backend, fn, xs, repeats: int):
    """Best wall time of ``backend.map(fn, xs)`` after one warm-up map of the same size."""
    backend.map(fn, xs)                   # every worker: start, numba cache, simulator
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = backend.map(fn, xs)
        times.append(time.perf_counter() - t)
    return min(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    print(f"cores {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} at start "
          "(the cores are shared: figures are lower bounds)")
    for target, n in (("C1", 48), ("C2", 12)):
        fn = Timed(TuningObjective(CENTER, target))
        xs = candidates(n)
        rate, results = {}, {}
        backends = [("serial", lambda: SerialBackend()),
                    ("local x1", lambda: ProcessBackend(1)),
                    ("local x2", lambda: ProcessBackend(2)),
                    ("dask x2", lambda: DaskBackend(workers=2))]
        for label, make in backends:
            with make() as b:
                t, out = best_time(b, fn, xs, args.repeats)
            scores, cpu = [o[0] for o in out], 1e3 * np.mean([o[1] for o in out])
            rate[label], results[label] = n / t, scores
            print(f"{target} {label:9s} {n:3d} evaluations ({scores[0].runs} runs each) in "
                  f"{t:6.2f} s: {n / t:6.1f} evaluations/s; worker CPU {cpu:6.1f} ms per "
                  "evaluation", flush=True)
        same = all(r == results["serial"] for r in results.values())
        overhead = 1e3 * (2 / rate["dask x2"] - 2 / rate["local x2"])
        print(f"{target} speed-up 2 vs 1 worker: {rate['local x2'] / rate['local x1']:.2f}; "
              f"Dask overhead per evaluation and worker vs the process pool: "
              f"{overhead:+.1f} ms; identical scores on every backend: {same}\n", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
