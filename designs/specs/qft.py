"""The shipped qft pair's specs (``designs/controllers/qft_{C1,C2}.json``).

C1 (judged on Mnom alone) starts from the arm-mode loop: ``|z/w|`` capped at
0.25 mm/Nm, ``|z/v|`` at 8 mm/Nm, the noise bound 1200 Nm/rad above 500
rad/s, the gain/delay checks at ``|T| <= 20``, decay rate 1 /s.  C2 starts
from the PID-like initial loop, caps ``|z/w|`` at 1 mm/Nm, noise 2000 Nm/rad,
and is designed for the M2 box: templates of its least damped faces and 16
Sobol' points in the robust stability bound, their loops held to decay
0.6 /s (radius 0.9997: the decay rates name the box, so they set its radius),
and up to two adversarial rounds of 256 Sobol' points each.

How the numbers were found: ``designs/qft.py`` (the record).
Reproduce: ``robustdesign design qft --out DIR`` or ``make reproduce``.
"""
from robustdesign.design.box import BoxRequirement
from robustdesign.design.qft.design import QFTDesign

SPECS = {
    "C1": QFTDesign("C1", mu=2.4, cap_w=0.25e-3, cap_v=8e-3, noise=1200.0, check_mu=20.0,
                    decay_rate=1.0, start="arm"),
    "C2": QFTDesign("C2", mu=3.0, stiff=2.5, stiff_v=1.2, cap_w=1.0e-3, cap_v=8e-3,
                    noise=2000.0, check_mu=20.0,
                    decay_rate={"nom": 1.5, "M1": 1.5, "M2": 0.5, "M2 box": 0.6},
                    box=BoxRequirement("M2", samples=256, rounds=2)),
}
