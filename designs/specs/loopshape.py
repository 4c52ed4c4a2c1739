"""The shipped loopshape pair's specs (``designs/controllers/loopshape_{C1,C2}.json``).

Glover-McFarlane designs with the pre-compensator ``W1 = kp (s + wi)/s
(s/wd + 1)/(s/wl + 1)`` (:func:`robustdesign.design.weights.shaping`) and a
prescribed degree of stability ``shift``.  C2 is designed on the stiff
model M2:8 (heavier arm) at its stiffest gear slope, for the M2 box (which
contains M1): its order is chosen on that box, at a worst radius found of at
most 0.9999 (64 Sobol' points, seed 0, and the corners), and stable on the M2
box grown x1.1 (a robust stability margin of at least 1.1).

How the numbers were found: ``designs/loopshape.py`` (the record).
Reproduce: ``robustdesign design loopshape --out DIR``.
"""
from robustdesign.design.box import BoxRequirement
from robustdesign.design.loopshape import LoopShapeDesign
from robustdesign.design.weights import shaping

SPECS = {
    "C1": LoopShapeDesign("C1", "nom / k1=58.35", shaping(208.52, 2.778, 65.772, 65.772 * 6.698),
                          shift=2.781),
    "C2": LoopShapeDesign("C2", "M2:8 / k1=128.2", shaping(315.782, 2.727, 57.932, 57.932 * 6.630),
                          shift=2.701, box=BoxRequirement("M2", radius=0.9999, samples=64,
                                                          rounds=1, margin=1.1)),
}
