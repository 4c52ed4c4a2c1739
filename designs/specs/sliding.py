"""The shipped sliding pair's specs (``designs/controllers/sliding_{C1,C2}.json``).

Each is a linear discrete sliding-mode design on the nominal member at the
middle slope, its six weights given in log10
(:func:`robustdesign.design.sliding.spec_from_log10`), truncated to order 5;
C2 is promised a spectral radius below ``BOX_RADIUS`` on every corner of the
M1 and M2 boxes.

How the numbers were found: ``designs/sliding.py --search`` (the record).
Reproduce: ``robustdesign design sliding --out DIR``.
"""
from robustdesign.design.box import BoxRequirement
from robustdesign.design.sliding import SlidingDesign, spec_from_log10

#: The six weights of each design, log10 (CMA-ES, seed 1, population 8).
LOG10_WEIGHTS = {"C1": [-4.283, 0.106, -6.078, 0.649, -1.619, -0.320],
                 "C2": [-3.231, -1.618, -5.432, 0.469, -1.432, 0.049]}

SPECS = {
    "C1": SlidingDesign("C1", spec_from_log10(LOG10_WEIGHTS["C1"]), order=5),
    "C2": SlidingDesign("C2", spec_from_log10(LOG10_WEIGHTS["C2"]), order=5,
                        boxes=(BoxRequirement("M1", samples=0, rounds=1),
                               BoxRequirement("M2", samples=0, rounds=1))),
}
