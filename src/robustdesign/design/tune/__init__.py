"""Direct tuning: fixed-structure controllers optimized on the benchmark cost V.

The problem (paper, section 7, eq. 17-20; BENCHMARK.md "Cost" and
"Requirements") for a structure ``x -> C_x`` (:mod:`.structures`)::

    C1:  minimize V_nom(C_x)                         subject to  g(x) <= 0 on Mnom
    C2:  minimize beta_1 V_1(C_x) + beta_2 V_2(C_x)  subject to  g(x) <= 0 on M1, M2

with ``g`` every requirement: settling times below their limit, TNOISE below
5 Nm, stability of every run and of the linearized loop at every gear slope,
and stability on Mnom with the loop gain x2.5 and with the 4-sample delay.

The optimizer is CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial",
arXiv:1604.00772; the ``cma`` package) on the log10 coordinates of the
structure, with the requirements as a graded penalty (a "death penalty" with
a slope, so that infeasible candidates still rank by how far they are off)::

    f(x) = J(x)                                    all requirements met
         = J(x) + w * sum_i max(0, g_i(x))         settling / TNOISE violated, or
                                                   a run rings (a limit cycle counts 1)
         = F_SIM + ...                             a run diverged
         = F_LIN + ...                             linearized loop unstable

Each candidate is first screened on the linearized loops (every model of its
runs and Mnom, at every gear slope, and the gain and delay tests) - cheap
eigenvalues - and simulated only when that screen passes.  Candidates are scored in
batches (their runs simulated together, :meth:`TuningObjective.batch`) by a
:mod:`robustdesign.parallel` backend and handed back to CMA-ES in index
order, so a seed gives the same run on every backend, worker count and batch.  The
controller returned is re-judged by the independent
:class:`~robustdesign.evaluation.Evaluator`; ``result.met`` is its verdict.

=================  ==============================================================
``objective``      :class:`TuningObjective`, :class:`Score`, :class:`Scenario`, the penalties
``search``         :func:`tune`, its :class:`Progress` reporter, :class:`TuneResult`
``rounds``         :func:`tune_robust` and its :class:`Round`, :class:`RobustTuneResult`
``registered``     the method ``tuned`` (:class:`TunedDesign`, :func:`design_tuned`)
``polished``       the pair ``polished``: the same stages from other methods' shipped designs
``family``         a cost of the user's own on a family of any plant (:func:`tune_family`,
                   :class:`FamilyTuning`, :func:`step_iae`)
=================  ==============================================================
"""
from .family import FamilyTuneResult, FamilyTuning, step_iae, tune_family
from .objective import F_LINEAR, F_SIMULATION, W_VIOLATION, Scenario, Score, TuningObjective
from .registered import METHOD, TunedDesign, design_tuned
from .rounds import RobustTuneResult, Round, restart, tune_robust
from .search import Generation, Progress, TuneResult, tune

__all__ = ["Score", "Scenario", "Round", "RobustTuneResult", "tune_robust", "restart",
           "TuningObjective", "Generation", "TuneResult", "tune", "Progress", "TunedDesign",
           "design_tuned", "METHOD", "F_LINEAR", "F_SIMULATION", "W_VIOLATION",
           "FamilyTuning", "FamilyTuneResult", "tune_family", "step_iae"]
