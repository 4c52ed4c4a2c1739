"""The registered method ``lmi``: fixed-order robust design from a sliding-mode start.

The start is the sliding-mode controller of :mod:`robustdesign.design.sliding`
truncated to the design order (integrator included); :func:`fixed_order`
then puts the closed-loop poles of every vertex in ``|z - c| < r`` and
minimizes their common H2 bound.  The vertices are the listed models at
their softest and stiffest gear slope (plus, by ``fixed_order``'s
``stability_checks``, the nominal model with the benchmark's gain and delay
tests as stability-only vertices); the region is verified on every member
of the target's set, violators added as vertices.  For C2 the region is also
screened on the corners of the M1 and M2 uncertainty boxes (BENCHMARK.md,
"Uncertainty boxes": the ``2^12`` extreme members, at every gear slope): the
worst violating corners become box vertices (the region, no H2 bound) and the
problem is solved again, so the poles of every box corner end in the region.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from ...analysis.family import PlantFamily
from ...analysis.uncertainty import UncertaintyBox
from ...benchmark import load_benchmark
from ..method import BOX_RADIUS, Method, target_members
from ..reproduce import Reproducibility
from ..sliding import DEFAULT_WEIGHTS, SlidingDesign, design_sliding, spec_from_log10
from .fixed_order import FixedOrderResult, fixed_order
from .region import Region

__all__ = ["LMIDesign", "design_lmi", "METHOD"]


@dataclass(frozen=True)
class LMIDesign:
    """Spec of the registered method ``lmi``.

    Attributes
    ----------
    target : {"C1", "C2"}
    start : SlidingDesign
        The starting controller; its ``order`` is the design order.
    radius, center : float
        The region ``|z - center| < radius``.
    models : tuple of str
        Models whose extreme gear slopes are the optimization's vertices.
    iters : int
        Iterations per phase of :func:`fixed_order`.
    center : float
    boxes : tuple of str
        Uncertainty boxes of the definition (``"M1"``, ``"M2"``) whose corners
        are screened and added as vertices (:func:`fixed_order`'s ``boxes``).
    rounds : int
        Cutting-plane rounds of :func:`fixed_order`.
    """

    target: str
    start: SlidingDesign
    radius: float
    models: tuple[str, ...] = ("nom",)
    iters: int = 8
    center: float = 0.0
    boxes: tuple[str, ...] = ()
    rounds: int = 3


def design_lmi(family: PlantFamily, spec: LMIDesign, *, partner=None, bench=None,
               progress=None) -> FixedOrderResult:
    """Fixed-order LMI design of ``spec.target`` (module docstring).

    Raises :class:`~robustdesign.design.result.DesignError` when the region
    cannot be reached.
    """
    bench = bench if bench is not None else load_benchmark()
    start = design_sliding(family, spec.start, bench=bench)
    members = target_members(family, spec.target)
    names = [m.name for m in family.k1_extremes() if m.model in spec.models]
    boxes = [(b, b.corners()) for b in (UncertaintyBox.from_benchmark(bench, s)
                                        for s in spec.boxes)]
    res = fixed_order(members, start.controller, Region(spec.center, spec.radius),
                      vertices=names, iters=spec.iters, bench=bench, rounds=spec.rounds,
                      boxes=boxes, name=f"LMI fixed order {spec.target}",
                      verbose=progress or False)
    return replace(res, designed_for=tuple(m.name for m in members))


#: Design order (integrator included), region radius (decay rate -ln(r)/h: 1.0 /s for
#: C1, 0.6 /s for C2), vertex models (C2: the corner models, soft/heavy/weakly damped
#: and stiff/light/well damped), iterations per phase (C2 has 14 vertices), the boxes
#: whose corners are screened (C2: both) and the cutting-plane rounds.
DEFAULTS = {"C1": dict(order=5, radius=0.9995, models=("nom",), iters=6, boxes=(), rounds=3),
            "C2": dict(order=6, radius=BOX_RADIUS, models=("nom", "M1:1", "M1:2", "M2:1", "M2:2"),
                       iters=3, boxes=("M1", "M2"), rounds=5)}


def _spec(key: str, iters: int | None = None, radius: float | None = None) -> LMIDesign:
    d = DEFAULTS[key]
    start = SlidingDesign(key, spec_from_log10(DEFAULT_WEIGHTS[key]), order=d["order"])
    return LMIDesign(key, start, d["radius"] if radius is None else radius, d["models"],
                     d["iters"] if iters is None else iters, boxes=d["boxes"],
                     rounds=d["rounds"])


METHOD = Method("lmi", "fixed-order robust design by dilated LMIs (pole region + H2 bound)",
                LMIDesign, design_lmi, lambda: {k: _spec(k) for k in ("C1", "C2")},
                lambda: _spec("C1", iters=1, radius=0.9999),
                Reproducibility(freqresp_rtol=None, cost_rtol=5e-3, chaotic=(
                    "the interior-point iterates of each LMI step (cvxpy + Clarabel) move "
                    "with the BLAS's last digits, and the alternating steps amplify it")))
