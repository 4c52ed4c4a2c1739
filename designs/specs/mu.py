"""The shipped mu pair's specs (``designs/controllers/mu_{C1,C2}.json``).

Each is a D-K iteration on the box's LFT with hinf-style weights built from
searched numbers (:func:`robustdesign.design.mu.synthesis.mu_design_from`):

* C1: ``k1`` alone (the gear curve about its centre, ``k1_fraction`` of its
  half-width) and the loop-gain block; three D-K iterations from unit scales
  with first-order scales; order 10;
* C2: the twelve factors of the M2 box (the whole box: the searched fractions
  are 1) and the x2.5 loop gain; one D-K iteration from the H-infinity start
  loop's constant scales; order 8.

How the numbers were found: ``designs/mu_weights.py`` (the record).
Reproduce: ``robustdesign design mu --out DIR``.
"""
from control import series

from robustdesign.design.hinf import MixedSensitivitySpec
from robustdesign.design.mu.synthesis import mu_design_from
from robustdesign.design.mu.weights import HinfStart
from robustdesign.design.weights import constant, high_pass

#: The start of C2's D-K iteration: the weights of hinf's C2 of the first mu design, with
#: a gear-stiffness channel of +-58.26 Nm/rad, on the stiffer nominal member.
START = HinfStart("nom / k1=79.17", MixedSensitivitySpec(
    Wp=constant(1.191), Wu=high_pass(0.1327, 63.21, 7.112), integral=2.542 + 1.0, shift=2.542,
    Wn=3.73e-4, Wt=series(constant(1 / 3.73e-4), high_pass(0.07444, 97.72, 44.82)),
    stiffness_radius=58.26))

#: The searched numbers of each design (``designs/mu_weights.py C1`` / ``C2``).
PARAMS = {
    "C1": {"kp": 25.45, "zero": 191.3, "pole": 0.9255, "wu_dc": 0.1646, "wu_wc": 47.49,
           "wu_hf": 1.807, "shift": 0.8969, "wn": 0.000167, "wt_dc": 0.0651,
           "wt_wc": 19960.0, "wt_hf": 8.021, "wv": 0.07229, "alpha": 1.0,
           "k1_fraction": 0.04032, "box_fraction": 1.0, "gain": 1.1, "gamma_excess": 0.02},
    "C2": {"kp": 2.459732126594114, "zero": 92.00479737134674, "pole": 1.2486680163991941,
           "wu_dc": 0.3112467950486727, "wu_wc": 8.245434242362334,
           "wu_hf": 2.8493708985391355, "shift": 1.2480569365650145,
           "wn": 0.0003809044232627557, "wt_dc": 0.20680153584032465,
           "wt_wc": 69.1303499728662, "wt_hf": 179.92219143109426, "wv": 6.754324511852051,
           "alpha": 1.9285020223818077, "k1_fraction": 1.0, "box_fraction": 1.0,
           "gain": 2.5, "gamma_excess": 0.013254971316103535},
}

SPECS = {"C1": mu_design_from(PARAMS["C1"], "C1"),
         "C2": mu_design_from(PARAMS["C2"], "C2", initial=START)}
