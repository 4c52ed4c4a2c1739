"""The registered pair ``polished``: the tuner run from other methods' shipped designs.

A separate, named pair so that every method keeps its own character: ``mu``
stays mu-synthesis and ``tuned`` stays the tuning from the reference PID,
while ``polished`` is what direct tuning (:func:`.registered.design_tuned`
with ``TunedDesign.start``) makes of the best of them.  Its specs say which
shipped design each controller starts from; the pair changes when that
design is re-shipped.

Part of :mod:`robustdesign.design.tune` (the problem and the penalty: its docstring).
"""
from __future__ import annotations

from dataclasses import replace

from ..method import Method
from ..shipped import shipped_specs
from .registered import CMA_ES_REPRODUCIBILITY, TunedDesign, design_tuned
from .search import TuneResult


def design_polished(family, spec: TunedDesign, *, partner=None, bench=None,
                    progress=None) -> TuneResult:
    """Direct tuning of ``spec.target`` from the shipped design ``spec.start`` names.

    The registered entry point (:mod:`robustdesign.design.method`): one stage
    of :func:`~robustdesign.design.tune.registered.design_tuned` from the
    pole/zero structure of the start, on V_nom for C1 and on
    beta_1 V_1 + beta_2 V_2 (robust over ``spec.box``) for C2, which is judged
    with ``partner``.

    Raises
    ------
    ValueError
        ``spec.start`` is None: a polish needs a design to start from.
    """
    if not isinstance(spec, TunedDesign) or spec.start is None:
        raise ValueError("polished: the spec must be a TunedDesign with start= (the shipped "
                         "design or controller file it polishes)")
    res = design_tuned(family, spec, partner=partner, bench=bench, progress=progress)
    return replace(res, method="polished",
                   controller=res.controller.with_name(f"polished {spec.target}"))


METHOD = Method("polished", "direct tuning (CMA-ES) from other methods' shipped designs",
                TunedDesign, design_polished, lambda: shipped_specs("polished"),
                lambda: TunedDesign("C1", budget=12, sigma=0.005, start="mu", popsize=6,
                                    integrator="exact", backend="serial", workers=1),
                CMA_ES_REPRODUCIBILITY,
                benchmark_only="it starts from the benchmark's shipped designs and tunes "
                               "the benchmark's cost V")
