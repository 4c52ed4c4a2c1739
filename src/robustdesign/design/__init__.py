"""Design methods: one module per method, each behind one contract, all in one registry.

The contract (:mod:`.method`, :mod:`.result`): a method's entry point
``design(family, spec, *, partner=None, bench=None, progress=None)`` takes the
plant family and a spec object and returns a :class:`DesignResult` subclass
with the discrete ``controller``, the promised ``bound`` (name, value, what it
bounds), ``verify(family)`` (the promise re-checked by independent means),
``table()`` and ``plot()``; an infeasible design raises :class:`DesignError`.
:mod:`.registry` maps each method's name to its spec type, entry point and
default C1/C2 specs; ``robustdesign design METHOD`` runs it.

**Adding a method is one module and one registry line**: write
``design/<method>.py`` (a spec dataclass, a result subclass with ``bound`` and
``verify``, the entry point, ``METHOD = Method(...)``) and add its module name
to ``registry.MODULES``; ``tests/test_design_contract.py`` then checks it.

==============  =========================================================================
``hinf``        mixed-sensitivity H-infinity (``hinf_mixsyn``, ``hinfsyn``), weights in
                ``weights``; registered as ``hinf`` (``HinfDesign``, ``design_hinf``)
``loopshape``   Glover-McFarlane loop shaping (``glover_mcfarlane``, ``ncfsyn``); registered as
                ``loopshape``
``qft``         quantitative feedback theory: ``templates``, ``bounds``, the controller
                ``loop`` (``LoopController``), ``shaping`` (``automatic_loop_shaping``,
                and ``loop_against_bounds``: one loop against the bounds); ``qft.design``
                registers ``qft``
``sliding``     linear discrete sliding mode (``sliding_mode``), boundary-layer version;
                registered as ``sliding``
``lmi``         package: ``full_order`` (``hinf_lmi`` on a ``GeneralizedPlant``),
                ``region``, ``fixed_order``; ``lmi.design`` registers ``lmi``
``tune``        direct tuning of fixed structures (``tune``, ``structures``); registered
                as ``tuned``
``generalized`` the generalized plant ``GeneralizedPlant`` (w, u -> z, y)
``reduction``   the lowest order that keeps every promise
==============  =========================================================================
"""
from ._lmi_tools import SolverError
from .generalized import GeneralizedPlant
from .hinf import (HinfDesign, HinfError, HinfResult, MixedSensitivitySpec, closed_loop,
                   design_hinf, generalized_plant, hinf_mixsyn, hinfsyn)
from .lmi import (FixedOrderResult, HinfLMIResult, Region, certify, fixed_order, hinf_lmi,
                  hinf_plant)
from .lmi.design import LMIDesign, design_lmi
from .loopshape import (LoopShapeDesign, LoopShapeResult, NCFSynthesis, coprime_margin,
                        design_loopshape, glover_mcfarlane, ncfsyn)
from .method import BOX_RADIUS, Method
from .qft import (Bound, BoundSet, ControlEffort, InputDisturbance, LoopController, LoopShape,
                  QFTResult, RobustStability, Sensitivity, Spec, Templates, ToolDisturbance,
                  automatic_loop_shaping, compute_bounds, gear_grid_family,
                  loop_against_bounds)
from .qft.design import QFTDesign, design_qft
from .reduction import (cost_acceptance, evaluate_target, lowest_order, reduce_to_requirements,
                        requirements_met, worst_ms)
from .registry import METHODS, design_pair, get, names
from .result import Check, DesignBound, DesignError, DesignResult, Verification
from .sliding import (BoundaryLayerController, SlidingDesign, SlidingResult, SlidingSpec,
                      design_sliding, sliding_mode, sliding_surface)
from .structures import (PID, Biquad, Fixed, Gain, Integrator, LeadLag, Structure,
                         augmented_structure, order_n_structure, pid_notch_structure,
                         pid_structure)
from .tune import TunedDesign, TuneResult, design_tuned, tune
from .weights import WeightError, check_weight, constant, high_pass, low_pass, second_order, shaping

__all__ = [
    "Method", "BOX_RADIUS", "METHODS", "design_pair", "get", "names",
    "DesignResult", "DesignBound", "DesignError", "Check", "Verification",
    "lowest_order", "reduce_to_requirements", "requirements_met", "worst_ms",
    "evaluate_target", "cost_acceptance",
    "GeneralizedPlant",
    "HinfDesign", "design_hinf", "HinfError", "HinfResult", "MixedSensitivitySpec",
    "closed_loop", "generalized_plant", "hinf_mixsyn", "hinfsyn",
    "WeightError", "check_weight", "constant", "high_pass", "low_pass", "second_order", "shaping",
    "LoopShapeDesign", "design_loopshape", "LoopShapeResult", "NCFSynthesis", "coprime_margin",
    "glover_mcfarlane", "ncfsyn",
    "QFTDesign", "design_qft",
    "Templates", "gear_grid_family", "Spec", "RobustStability", "Sensitivity",
    "InputDisturbance", "ToolDisturbance", "ControlEffort", "Bound", "BoundSet",
    "compute_bounds", "LoopController", "LoopShape", "QFTResult", "loop_against_bounds",
    "automatic_loop_shaping",
    "SlidingDesign", "design_sliding",
    "BoundaryLayerController", "SlidingResult", "SlidingSpec", "sliding_mode", "sliding_surface",
    "LMIDesign", "design_lmi",
    "SolverError", "FixedOrderResult", "HinfLMIResult", "Region", "certify", "fixed_order",
    "hinf_lmi", "hinf_plant",
    "PID", "Biquad", "Fixed", "Gain", "Integrator", "LeadLag", "Structure",
    "augmented_structure", "order_n_structure", "pid_notch_structure", "pid_structure",
    "TunedDesign", "design_tuned", "TuneResult", "tune",
]
