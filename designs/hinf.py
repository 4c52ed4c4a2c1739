"""Mixed-sensitivity H-infinity design of C1 (Mnom) and C2 (Mnom, M1, M2).

Run from the repository root::

    .venv/bin/python designs/hinf.py
    .venv/bin/robustdesign design hinf --out designs/controllers --force   # the same

Each controller: the disturbance-to-tool problem of
:mod:`robustdesign.design.hinf` on one design member (weights on the tool
position and the torque, integral action by construction, the gear-stiffness
uncertainty channel ``k1 = k1_member +- dk``, a prescribed degree of stability
sigma), synthesized in the w-plane of the sampled plant, then reduced to the
lowest order that still meets every requirement on the evaluator, keeps the
worst-case Ms within 10 % of the full-order controller's and gives at most
0.5 of the cost away against the full order (``HinfDesign.cost_slack``).  C2
is designed for the M2 uncertainty box: the order must also keep the
closed-loop spectral radius at or below 0.9997 on the box's corners and 256
Sobol' points, and a worst-case search of the box
(``analysis.robust.robust_stability``) adds any worse point it finds to
those scenarios before the order is chosen again
(``robustdesign.design.hinf.method._design_for_box``).  The weights are the
registered method's default specs (``registry.get("hinf").defaults()``),
found by CMA-ES on the benchmark cost, C2's with the M2 box's weakly damped
face as a constraint: ``designs/hinf_weights.py`` (a heavy job, not run
here).

Writes ``designs/controllers/hinf_{C1,C2}.json`` and prints each design's
spec, table, verification, worst-case margins and the evaluation.
"""
from __future__ import annotations

from _common import run  # designs/_common.py, beside this script


def main():
    run("hinf")


if __name__ == "__main__":
    main()
