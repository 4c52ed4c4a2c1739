"""Mixed-sensitivity H-infinity design of C1 (Mnom) and C2 (Mnom, M1, M2).

Run from the repository root::

    .venv/bin/python designs/hinf.py

Each controller: the disturbance-to-tool problem of
:mod:`robustdesign.design.hinf` on one design member (weights on the tool
position and the torque, integral action by construction, the gear-stiffness
uncertainty channel ``k1 = k1_member +- dk``, a prescribed degree of stability
sigma), synthesized in the w-plane of the sampled plant, then reduced to the
lowest order that still meets every requirement on the evaluator and keeps
the worst-case Ms within 10 % of the full-order controller's.  The
numbers below were found by a Nelder-Mead search of V (C1: V_nom; C2:
V1 + 0.3 V2; requirements as penalties, the closed-loop spectral radii over
the family as the penalty while unstable, and a penalty on the worst Ms
above 3 (C1) or 4 (C2))
over the weights on the evaluator; they are the design's spec, and this
script re-derives the controllers from them.

Writes ``designs/controllers/hinf_{C1,C2}.json`` and prints each design's
table, the order reduction, worst-case margins and the evaluation.
"""
from __future__ import annotations

from _reduced_pair import run  # designs/_reduced_pair.py, beside this script
from control import series

from robustdesign.analysis.family import PlantFamily
from robustdesign.design.hinf import MixedSensitivitySpec, hinf_mixsyn
from robustdesign.design.weights import constant, high_pass


def specs() -> dict:
    """(design member, spec) per controller."""
    return {
        "C1": ("nom / k1=58.35",
               MixedSensitivitySpec(Wp=constant(1.209), Wu=high_pass(0.1299, 38.02, 7.771),
                                    integral=2.633 + 1.0, shift=2.633, stiffness_radius=34.01,
                                    Wn=6.808e-4,
                                    Wt=series(constant(1 / 6.808e-4),
                                              high_pass(0.134, 661.3, 51.5)))),
        # C2 as C1, on a stiffer design member with a wider k1 channel.  In both,
        # the weight on the motor angle with the noise input (Wn) bounds T by
        # gamma / |W_T| (robust stability against multiplicative uncertainty at
        # the measurement, S&P 2005 eq. 7.33).
        "C2": ("nom / k1=79.17",
               MixedSensitivitySpec(Wp=constant(1.191), Wu=high_pass(0.1327, 63.21, 7.112),
                                    integral=2.542 + 1.0, shift=2.542, stiffness_radius=58.26,
                                    Wn=3.73e-4,
                                    Wt=series(constant(1 / 3.73e-4),
                                              high_pass(0.07444, 97.72, 44.82)))),
    }


def design(key: str, family: PlantFamily, order: int | None = None):
    member, spec = specs()[key]
    return hinf_mixsyn(family[member], spec, order=order, name=f"hinf {key}")


def main():
    run("hinf", design)


if __name__ == "__main__":
    main()
