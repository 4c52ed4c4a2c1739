"""The shipped tuned pair's specs (``designs/controllers/tuned_{C1,C2}.json``).

Direct tuning of a PID and two biquads on the benchmark's cost by CMA-ES.  C2
must hold on the M1 and M2 boxes with margins: no closed-loop pole modulus
above 0.9998 (a decay of 0.4 1/s at h = 0.5 ms), no settling time or TNOISE
above 95 % of its limit, as far as 1024 Sobol' points and the corners
(linear) and 16 runs, the linear worst points and every corner (nonlinear)
can tell, and the radius bound also on M2 grown x1.1 (a robust stability
margin of at least 1.1), in six scenario rounds, then a polish.

How the numbers were found: ``designs/tuned.py`` (the record).
Reproduce: ``robustdesign design tuned --out DIR`` (about an hour) or ``make reproduce``.
"""
from robustdesign.design.box import BoxRequirement
from robustdesign.design.tune import TunedDesign

#: The M1 and M2 boxes: radius 0.9998, ratio 0.95, 1024 linear points, 16 nonlinear runs
#: and every corner; on M2 the radius bound holds on the box grown x1.1.
BOX = tuple(BoxRequirement(name, radius=0.9998, ratio=0.95, samples=1024, runs=16,
                           corners=True, margin=margin)
            for name, margin in (("M1", 1.0), ("M2", 1.1)))

SPECS = {
    "C1": TunedDesign("C1", budget=3000, sigma=0.15, divergence="order"),
    "C2": TunedDesign("C2", budget=2000, sigma=0.2, integrator="exact", box=BOX, rounds=6,
                      round_budget=800, polish=(2500, 0.07)),
}
