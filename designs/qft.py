"""QFT design of C1 (templates of Mnom) and C2 (templates of Mnom, M1 and M2).

Run from the repository root::

    .venv/bin/python designs/qft.py [--no-figures]
    .venv/bin/robustdesign design qft --out designs/controllers --force   # the same

The specs, design frequencies and decay rates are the registered method's
defaults (:mod:`robustdesign.design.qft.design`): robust stability, output
sensitivity, disturbance rejection at the tool weighted from the reference
PID and capped for the benchmark's disturbances, a noise bound and the
benchmark's gain and delay checks as stability bounds; automatic shaping
coarse to fine.  C1 starts from a PID with the arm's first mode
phase-stabilized (a right half-plane controller pole pair); C2 starts from a
filtered PID and is designed for the M2 box (templates of box points in its
robust stability bound, their closed loops watched by the shaper, and
adversarial rounds that search the box and add its worst point).

Writes ``designs/controllers/qft_{C1,C2}.json`` and the figures
``designs/figures/qft_{C1,C2}_{templates,nichols}.{png,svg}``, prints each
design's table, verification, worst-case margins and the evaluation summary.

Record of the shipped specs (``designs/specs/qft.py``):
The shipped specs (redesigned for the box requirement: V 142.9 -> 134.6). C1
(judged on Mnom alone) starts from :func:`arm_mode_loop`; its bounds are chosen
for the benchmark's disturbances: ``|z/w|`` capped at 0.25 mm/Nm (was 0.8: the
10 Nm motor steps e1-e4 are a third of V_nom, and the old cap let ``|z/w|``
peak at 0.76 mm/Nm at the antiresonance, 15 rad/s), ``|z/v|`` capped at 8 mm/Nm
(was 4: the tool steps e5, e7 are set by the arm's static compliance, and the
tighter cap only kept the loop gain low at 17 rad/s), the noise bound 1200
Nm/rad above 500 rad/s (was 4000, inactive: the shaper's local search stops at
the bound, not at the noise optimum), the gain/delay checks at ``|T| <= 20``
(their loops' stability is watched by the shaper anyway), decay rate 1 /s (the
antiresonance modes of the arm decay at about 1 /s at any loop gain). C2 starts
from :func:`initial_loop` (the right half-plane pair of C1 does not carry over
the M2 box: from C1's loop the box search finds radii above 0.9998), caps
``|z/w|`` at 1 mm/Nm, noise 2000 Nm/rad, and is designed for the M2 box:
templates of its least damped faces and 16 Sobol' points in the robust
stability bound, their loops held to decay 0.6 /s (radius 0.9997), and up to
two adversarial rounds (the first search finds 0.99946, inside that radius: no
point is added).
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from _common import run  # designs/_common.py, beside this script

from robustdesign.design import registry

HERE = Path(__file__).resolve().parent

#: Design frequencies whose templates and bounds the figures show (rad/s).
FIGURE_OMEGA = (4.0, 18.0, 31.0, 78.0, 300.0, 800.0)


def figures(results: dict, folder: Path) -> list[Path]:
    """Templates and Nichols charts of the designs, as PNG and SVG files in ``folder``
    (the PNG at 110 dpi, the report's resolution)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from robustdesign.plotting.qft import plot_qft_nichols, plot_templates

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for target, res in results.items():
        omega = res.bounds.omega
        which = [int(np.argmin(abs(omega - w))) for w in FIGURE_OMEGA]
        for kind, fig in (("templates", plot_templates(res.templates, which)),
                          ("nichols", plot_qft_nichols(res, which))):
            fig.suptitle(f"QFT {target}: {kind}", fontsize=11)
            path = folder / f"qft_{target}_{kind}.png"
            fig.savefig(path, dpi=110)
            with matplotlib.rc_context({"svg.hashsalt": "robustdesign"}):
                fig.savefig(path.with_suffix(".svg"), metadata={"Date": None})
            plt.close(fig)
            out.append(path)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--max-evals", type=int, default=3000)
    args = ap.parse_args(argv)
    specs = {k: dataclasses.replace(s, max_evals=args.max_evals)
             for k, s in registry.get("qft").defaults().items()}
    results = run("qft", specs)
    if not args.no_figures:
        for path in figures(results, HERE / "figures"):
            print("wrote", path.relative_to(HERE.parent))


if __name__ == "__main__":
    main()
