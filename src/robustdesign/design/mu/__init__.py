"""Structured singular value (mu) analysis and mu-synthesis by D-K iteration.

=============  ==========================================================================
``structure``  ``Block`` (real repeated scalar, full complex), ``BlockStructure``
``ssv``        bounds at one matrix: ``mu_upper`` (SLICOT AB13MD), ``perron_upper``
               (Perron scales, quick), ``mu_upper_lmi`` (cvxpy + Clarabel),
               ``certificate_holds``, ``mu_lower``
``analysis``   ``mu_analysis`` of an N-Delta loop on a frequency grid -> ``MuAnalysis``
``scales``     ``fit_scale``: stable minimum-phase rational D scales (the D-step)
``dk``         ``UncertainPlant`` (the w/u -> z/y partition), ``dk_iteration`` -> ``DKResult``
``weights``    the mu design's own performance weights, ``HinfStart`` (the C2 scales' start)
``cover``      ``multiplicative_cover``: a box of one's own plant as ``P0 (1 + W Delta)``
``family``     ``MuFamilyDesign``, ``design_mu_family``: mu-synthesis over that cover
=============  ==========================================================================
"""
from .analysis import MuAnalysis, frequency_response, mu_analysis, refined_grid
from .dk import DKResult, DKStep, UncertainPlant, dk_iteration, scaled_plant
from .scales import ScaleFit, ScaleFitError, fit_scale
from .ssv import (MuPoint, certificate_holds, mu_lower, mu_upper, mu_upper_lmi, perron_upper,
                  structured_delta)
from .structure import Block, BlockStructure, StructureError

__all__ = ["Block", "BlockStructure", "StructureError",
           "MuPoint", "mu_upper", "mu_upper_lmi", "perron_upper", "certificate_holds", "mu_lower",
           "structured_delta",
           "MuAnalysis", "mu_analysis", "frequency_response", "refined_grid",
           "ScaleFit", "ScaleFitError", "fit_scale",
           "UncertainPlant", "DKStep", "DKResult", "dk_iteration", "scaled_plant"]

from .synthesis import METHOD, MuDesign, MuResult, MuSpec, design_mu, mu_synthesis  # noqa: E402
from .cover import CoverError, MultiplicativeCover, multiplicative_cover  # noqa: E402
from .family import MuFamilyDesign, MuFamilyResult, design_mu_family  # noqa: E402

__all__ += ["MuSpec", "MuResult", "MuDesign", "design_mu", "mu_synthesis", "METHOD",
            "CoverError", "MultiplicativeCover", "multiplicative_cover", "MuFamilyDesign",
            "MuFamilyResult", "design_mu_family"]
