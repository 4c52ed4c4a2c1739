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
# ``margins`` names both a submodule and its function: imported now, so that the function
# is the package's attribute whenever the submodule is imported
from .margins import LoopMargins, MarginReport, loop_margins, margins
from .._lazy import lazy_names

#: Other public names -> the submodule that defines them, imported on first use (PEP 562):
#: an evaluation imports this package for ``discrete`` alone.
_WHERE = {
    **dict.fromkeys(("Reduction", "balanced_truncation", "c2d", "d2c", "feedback",
                     "fractional_delay", "loop", "minimal_realization", "parallel", "series"),
                    "convert"),
    **dict.fromkeys(("closed_loop_matrix", "spectral_radius", "zoh"), "discrete"),
    **dict.fromkeys(("FamilyMember", "FamilyResponse", "PlantFamily"), "family"),
    **dict.fromkeys(("PlantError", "as_family", "plant_member"), "models"),
    **dict.fromkeys(("UncertainParameter", "UncertaintyBox", "UncertaintyError"), "uncertainty"),
    **dict.fromkeys(("RobustStability", "WorstCase"), "robust"),
    **dict.fromkeys(("ModelBox", "ModelParameter"), "model_box"),
    **dict.fromkeys(("ModelRobustStability", "robust_stability", "robust_stability_models"),
                    "model_robust"),
    **dict.fromkeys(("Certificate", "certified_margin", "certify_box"), "certify"),
    **dict.fromkeys(("BoxCertificate", "find_certificate", "load_certificate"),
                    "box_certificate"),
}


__getattr__, __dir__ = lazy_names(__name__, _WHERE)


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
