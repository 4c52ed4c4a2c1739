"""Linear analysis of the loop: plant families, discretization, controller algebra, margins.

=====================  ==============================================================
``family``             ``PlantFamily`` / ``FamilyMember``: every model x every gear slope,
                       continuous and sampled (ZOH + measurement delay) models
``convert``            ``series``, ``parallel``, ``feedback``, ``loop``, ``c2d``, ``d2c``,
                       ``balanced_truncation``, ``minimal_realization``,
                       ``fractional_delay``, ``poles``, ``zeros``, ``freqresp``
``margins``            ``margins`` -> ``MarginReport`` of ``LoopMargins``
``models``             ``plant_member``, ``as_family``: the user's plant (python-control
                       model or A, B, C, D) as a member / family
``discrete``           ``zoh``, ``closed_loop_matrix``, ``spectral_radius`` (the evaluator's)
``uncertainty``        ``UncertainParameter``, ``UncertaintyBox``: the M1 / M2 boxes, points,
                       corners, samples, plants and family members of a box
``robust``             ``robust_stability`` -> ``RobustStability``: worst radius and margins
                       over a box, robust stability margin bounds (robstab analogue)
``model_box``          ``ModelBox``: a box of named parameters of the user's plant
                       (``UncertaintyBox.from_model``)
``model_robust``       the same search over a ``ModelBox``; ``robust_stability`` takes both
``zero_exclusion``     the robust stability test of the sampled loop over a box: mapping
                       theorem on frequency intervals x sub-boxes (branch and bound)
``box_certificate``    ``find_certificate``, ``BoxCertificate`` (stored, checked),
                       ``certified_margin``: the guaranteed lower bound of ``robust``
``certify``            ``certify_box``, ``certified_margin``: the small-gain bound, the
                       fallback for loops zero exclusion does not take
=====================  ==============================================================
"""
from .convert import (Reduction, balanced_truncation, c2d, d2c, feedback, fractional_delay,
                      loop, minimal_realization, parallel, series)
from .discrete import closed_loop_matrix, spectral_radius, zoh
from .family import FamilyMember, FamilyResponse, PlantFamily
from .margins import LoopMargins, MarginReport, loop_margins, margins
from .models import PlantError, as_family, plant_member
from .uncertainty import UncertainParameter, UncertaintyBox, UncertaintyError
from .robust import RobustStability, WorstCase
from .model_box import ModelBox, ModelParameter
from .model_robust import ModelRobustStability, robust_stability, robust_stability_models
from .certify import Certificate, certified_margin, certify_box
from .box_certificate import BoxCertificate, find_certificate, load_certificate

__all__ = ["closed_loop_matrix", "spectral_radius", "zoh",
           "FamilyMember", "FamilyResponse", "PlantFamily",
           "Reduction", "balanced_truncation", "c2d", "d2c", "feedback", "fractional_delay",
           "loop", "minimal_realization", "parallel", "series",
           "LoopMargins", "MarginReport", "loop_margins", "margins",
           "PlantError", "as_family", "plant_member",
           "UncertainParameter", "UncertaintyBox", "UncertaintyError",
           "RobustStability", "WorstCase", "robust_stability",
           "ModelBox", "ModelParameter", "ModelRobustStability", "robust_stability_models",
           "Certificate", "certified_margin", "certify_box",
           "BoxCertificate", "find_certificate", "load_certificate"]
