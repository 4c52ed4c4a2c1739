"""The shipped hinf pair's specs (``designs/controllers/hinf_{C1,C2}.json``).

Each controller is a mixed-sensitivity design whose weights are built from
fourteen numbers (:func:`robustdesign.design.hinf.weights_from`): C1 on the
nominal member at the middle slope, C2 on the nominal member at 79.17 Nm/rad,
made to hold on the M2 box (a :class:`BoxRequirement`: every corner, 256
Sobol' points and the adversarial search at radius <= ``BOX_RADIUS``).  Both
keep their reduced order's cost within 0.5 of the full order's.

How the numbers were found: ``designs/hinf_weights.py`` (the record).
Reproduce: ``robustdesign design hinf --out DIR`` or ``make reproduce``.
"""
from robustdesign.design.box import BoxRequirement
from robustdesign.design.hinf import HinfDesign, weights_from

#: The fourteen numbers of each weight set (``designs/hinf_weights.py``).
PARAMS = {
    "C1": dict(kp=0.24241, zero=896.73, pole=3.2399, wu_dc=0.005245, wu_wc=176.58,
               wu_hf=9.6266, shift=0.95071, stiffness_radius=20.222, wn=0.00032428,
               wt_dc=0.22752, wt_wc=3822.1, wt_hf=2.7118, wv=0.048212, wk=0.096432),
    "C2": dict(kp=8.9294, zero=23.229, pole=1.3818, wu_dc=0.35291, wu_wc=18.895, wu_hf=2.844,
               shift=1.2557, stiffness_radius=15.746, wn=4.1253e-4, wt_dc=0.22468,
               wt_wc=73.417, wt_hf=121.96, wv=3.5649, wk=0.21939),
}

SPECS = {
    "C1": HinfDesign("C1", "nom / k1=58.35", weights_from(PARAMS["C1"], 0.1682), cost_slack=0.5),
    "C2": HinfDesign("C2", "nom / k1=79.17", weights_from(PARAMS["C2"], 1.448),
                     box=BoxRequirement("M2"), cost_slack=0.5),
}
