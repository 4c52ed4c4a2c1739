"""Throughput of the tuner's candidate evaluations: prints figures, asserts nothing.

Measures, on this machine, for C1 candidates (3 runs each: Mnom, gain x2.5,
delay 4) and C2 candidates (22 runs: M1, M2, gain, delay), all of which pass
the linear screen and are simulated:

1. evaluations per second in the calling process (``backend="serial"``);
2. evaluations per second on the local process pool with 1 and 2 workers, and
   the speed-up of 2 over 1;
3. the same on a Dask ``LocalCluster`` with 2 single-threaded worker
   processes, and its overhead per evaluation against the process pool with
   the same number of workers.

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

#: A PID with two damping biquads meeting every requirement (a tuned C1); the
#: candidates are small perturbations of it.
CENTER = Structure((PID(286.0, 641.0, 5.08, 1.92e-3), Biquad(5.44, 0.393, 8.91, 0.204),
                    Biquad(21.0, 0.139, 7.97, 0.0592)), 5e-4, "bench")


def candidates(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [CENTER.x0 + 0.003 * rng.standard_normal(CENTER.n_params) for _ in range(n)]


def best_time(backend, objective, xs, repeats: int):
    backend.map(objective, xs[:2 * backend.workers])           # warm every worker
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = backend.map(objective, xs)
        times.append(time.perf_counter() - t)
    return min(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    print(f"cores {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} at start "
          "(the cores are shared: figures are lower bounds)")
    for target, n in (("C1", 48), ("C2", 12)):
        obj = TuningObjective(CENTER, target)
        xs = candidates(n)
        rate, results = {}, {}
        backends = [("serial", lambda: SerialBackend()),
                    ("local x1", lambda: ProcessBackend(1)),
                    ("local x2", lambda: ProcessBackend(2)),
                    ("dask x2", lambda: DaskBackend(workers=2))]
        for label, make in backends:
            with make() as b:
                t, out = best_time(b, obj, xs, args.repeats)
            rate[label], results[label] = n / t, out
            print(f"{target} {label:9s} {n:3d} evaluations in {t:6.2f} s: "
                  f"{n / t:6.1f} evaluations/s ({out[0].runs} runs each, "
                  f"{n * out[0].runs / t:6.1f} runs/s)", flush=True)
        same = all(r == results["serial"] for r in results.values())
        overhead = 1e3 * (1 / rate["dask x2"] - 1 / rate["local x2"])
        print(f"{target} speed-up 2 vs 1 worker: {rate['local x2'] / rate['local x1']:.2f}; "
              f"Dask overhead per evaluation vs the process pool: {overhead:+.1f} ms; "
              f"identical scores on every backend: {same}\n", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
