"""Wall time of ``robustdesign report`` with an empty and with a warm cache (``make bench``).

Runs ``robustdesign report --out TMP`` from the repository root three times,
each in a new process, the box analyses' cache (``ROBUSTDESIGN_REPORT_CACHE``)
in a fresh temporary folder:

1. empty cache: every design's box analysis computed;
2. nothing changed: every box analysis read back;
3. one controller changed (a copy of the designs with one coefficient of
   ``tuned_C2.json`` moved by one ulp): that design's two analyses computed.

Prints the wall and CPU time (user + system of the process and its workers)
of each, with the load average before and after: on this 2-core machine
shared with other jobs a figure taken under load lies between the CPU time
over 2 and a few times that.  Asserts nothing.

Run: ``.venv/bin/python benchmarks/bench_report.py [--box-samples N]``.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CLI = str(Path(sys.executable).with_name("robustdesign"))


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def run(args: list[str], env: dict) -> tuple[float, float, int]:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([CLI, "report", *args], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), proc.returncode


def _one_ulp(designs: Path) -> None:
    path = designs / "tuned_C2.json"
    doc = json.loads(path.read_text())
    row = doc["A"][0] if "A" in doc else doc["num"]
    row[0] = float(np.nextafter(row[0], np.inf))
    path.write_text(json.dumps(doc))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--box-samples", default=None, help="report --box-samples (default: its own)")
    opts = ap.parse_args()
    extra = [] if opts.box_samples is None else ["--box-samples", str(opts.box_samples)]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = dict(os.environ, ROBUSTDESIGN_REPORT_CACHE=str(tmp / "cache"))
        designs = tmp / "designs"
        shutil.copytree(ROOT / "designs" / "controllers", designs)
        cases = [("empty cache", ["--designs", str(designs)], None),
                 ("nothing changed", ["--designs", str(designs)], None),
                 ("tuned C2 changed by one ulp", ["--designs", str(designs)], _one_ulp)]
        print(f"{'robustdesign report':<34} {'wall s':>8} {'cpu s':>8} {'exit':>5}  load before / after")
        for name, args, prepare in cases:
            if prepare:
                prepare(designs)
            before = _load()
            wall, cpu, rc = run(args + ["--out", str(tmp / "out")] + extra, env)
            print(f"{name:<34} {wall:8.1f} {cpu:8.1f} {rc:5d}  {before} / {_load()}")


if __name__ == "__main__":
    main()
