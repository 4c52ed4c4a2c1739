"""The shipped lmi pair's specs (``designs/controllers/lmi_{C1,C2}.json``).

Each starts from the sliding-mode design with the shipped sliding weights
(``designs/specs/sliding.py``) at the design order (integrator included) and
puts every vertex's poles in ``|z| < radius`` (a decay rate of 1.0 /s for C1,
0.6 /s for C2).  The vertices are the listed models at their extreme slopes
(C2: the corner models, soft/heavy/weakly damped and stiff/light/well
damped); C2's box corners (M1 and M2) are screened and the worst added as
vertices, for five cutting-plane rounds.

How the numbers were found: ``designs/lmi.py`` (the record).
Reproduce: ``robustdesign design lmi --out DIR`` or ``make reproduce``.
"""
from dataclasses import replace

from robustdesign.design.box import BoxRequirement
from robustdesign.design.lmi.design import LMIDesign
from robustdesign.design.method import BOX_RADIUS
from robustdesign.design.shipped import shipped_specs

SLIDING = shipped_specs("sliding")


def start(key: str, order: int):
    """The sliding-mode start: the shipped weights, no box, truncated to ``order``."""
    return replace(SLIDING[key], order=order, boxes=())


SPECS = {
    "C1": LMIDesign("C1", start("C1", 5), 0.9995, ("nom",), iters=6, rounds=3),
    "C2": LMIDesign("C2", start("C2", 6), BOX_RADIUS, ("nom", "M1:1", "M1:2", "M2:1", "M2:2"),
                    iters=3, boxes=(BoxRequirement("M1", samples=0, rounds=1),
                                    BoxRequirement("M2", samples=0, rounds=1)), rounds=5),
}
