"""Wall time of a command-line evaluation, process start included (``make bench``).

Prints, on this machine, the median and minimum wall time and the median CPU
time (user + system, all threads) of N starts of

* ``robustdesign evaluate pid`` and of the tuned pair
  (``designs/controllers/tuned_C{1,2}.json``), with the kernel compiled ahead
  of time (the default once ``make setup`` has built it, ``simulate/aot.py``)
  and with the JIT kernel (``ROBUSTDESIGN_AOT=0``), the commands taking turns
  so that a change of load hits them alike;
* what the start is made of: an empty interpreter, ``import numpy``, the
  modules of the evaluate path, and what the JIT kernel adds (numba and the
  ``scipy.linalg`` its first call imports).

The segment maps of the definition's models are stored (``simulate/mapstore.py``)
by a first, untimed evaluation.  The load average is printed before and after:
on this 2-core machine shared with other jobs the wall time of a start is
between its CPU time and a few times that.  The last line of the second
table times a pure-Python loop of 10^7 additions in turn with the starts: the
machine's speed at the moment (about 1.1 s when it is quiet).

Run: ``.venv/bin/python benchmarks/bench_cli.py [--starts N]``.
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = str(Path(sys.executable).with_name("robustdesign"))
PAIR = ["designs/controllers/tuned_C1.json", "--c2", "designs/controllers/tuned_C2.json"]


def start(cmd: list[str], env: dict) -> tuple[float, float]:
    """Wall and CPU time (s) of one run of ``cmd`` in a new process."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def measure(cases: dict[str, tuple[list[str], dict]], n: int) -> dict[str, list]:
    """Each case ``n`` times, the cases in turn in each round."""
    out = {name: [] for name in cases}
    for _ in range(n):
        for name, (cmd, env) in cases.items():
            out[name].append(start(cmd, env))
    return out


def table(title: str, results: dict[str, list]) -> None:
    print(f"\n{title}")
    head = f"{'':44s} {'wall med':>9s} {'wall min':>9s} {'cpu med':>8s}"
    print(head + "\n" + "-" * len(head))
    for name, times in results.items():
        walls, cpus = [w for w, _ in times], [c for _, c in times]
        print(f"{name:44s} {statistics.median(walls):9.3f} {min(walls):9.3f} "
              f"{statistics.median(cpus):8.3f}")


#: The machine's speed at the moment, taking turns with the starts: a pure-Python loop
#: (about 1.1 s on this 2-core machine when it is quiet; a larger figure means a loaded
#: machine, which slows every start above in about the same ratio).
REFERENCE_LOOP = "reference: 10^7 additions in a Python loop"


def load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--starts", type=int, default=9, help="starts per command (default 9)")
    n = parser.parse_args().starts
    aot, jit = dict(os.environ), {**os.environ, "ROBUSTDESIGN_AOT": "0"}
    from robustdesign.simulate import aot as compiled

    print(f"robustdesign CLI start benchmark: {os.cpu_count()} cores, python "
          f"{sys.version.split()[0]}, {n} starts each; kernel compiled ahead of time: "
          f"{'yes' if compiled.load() else 'NO (make kernel)'}")
    print(f"load average before (1 / 5 / 15 min): {load()}")
    for env in (aot, jit):                                    # maps stored, caches warm
        start([CLI, "evaluate", "pid"], env)
    py = sys.executable
    table("evaluation from the command line (s)", measure({
        "evaluate pid": ([CLI, "evaluate", "pid"], aot),
        "evaluate pid (JIT kernel)": ([CLI, "evaluate", "pid"], jit),
        "evaluate tuned pair": ([CLI, "evaluate", *PAIR], aot),
        "evaluate tuned pair (JIT kernel)": ([CLI, "evaluate", *PAIR], jit),
    }, n))
    evaluate_path = "import robustdesign.cli, robustdesign.evaluation, robustdesign.simulate"
    table("what a start is made of (s; each line includes the ones above it)", measure({
        "python -c pass": ([py, "-c", "pass"], aot),
        "import numpy": ([py, "-c", "import numpy"], aot),
        "import the evaluate path": ([py, "-c", evaluate_path], aot),
        "  + numba and scipy.linalg (the JIT kernel's)": (
            [py, "-c", evaluate_path + ", numba, scipy.linalg"], aot),
        REFERENCE_LOOP: ([py, "-c", "s = 0\nfor i in range(10 ** 7):\n    s += i"], aot),
    }, n))
    print(f"\nload average after: {load()}")


if __name__ == "__main__":
    main()
