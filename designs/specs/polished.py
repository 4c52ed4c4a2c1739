"""The shipped polished pair's specs (``designs/controllers/polished_{C1,C2}.json``).

Direct tuning by CMA-ES from other methods' shipped designs, each written as
pole/zero sections of its own order with two identity biquads appended (at 25
and 40 Hz): C1 from mu's C1 on V_nom in two stages (order 10 with a wide
step, then 14 with the biquads), with every settling time and TNOISE at most
98 % of its limit; C2 from tuned's C2 (order 6 -> 10)
on beta_1 V_1 + beta_2 V_2, robust over the M1 and M2 boxes with the margins
of the tuned pair's specs (``designs/specs/tuned.py``: pole
modulus at most 0.9998, settling and TNOISE at most 95 % of their limits over
1024 Sobol' points, 16 runs and every corner; on M2 also stable when grown x1.1).

How the numbers were found: ``designs/polished.py`` (the record).
Reproduce: ``robustdesign design polished --out DIR`` or
``.venv/bin/python designs/reproduce.py polished``.
"""
from robustdesign.design.shipped import shipped_value
from robustdesign.design.tune import TunedDesign

#: The boxes and margins of the tuned pair's C2.
BOX = shipped_value("tuned", "BOX")

SPECS = {
    "C1": TunedDesign("C1", budget=3000, sigma=0.1, start="mu", integrator="exact",
                      margin=0.02, seed=1,
                      then=TunedDesign("C1", budget=5000, sigma=0.05, extra_freqs=(25.0, 40.0),
                                       integrator="exact", margin=0.02, seed=3)),
    "C2": TunedDesign("C2", budget=1000, sigma=0.03, start="tuned", extra_freqs=(25.0, 40.0),
                      integrator="exact", box=BOX, rounds=5, add=8, round_budget=600,
                      polish=(1500, 0.02)),
}
