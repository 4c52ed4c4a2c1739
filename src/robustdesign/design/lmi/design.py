"""The registered method ``lmi``: fixed-order robust design from a stabilizing start.

The start is the sliding-mode controller of :mod:`robustdesign.design.sliding`
truncated to the design order (integrator included), or any discrete
controller with one integrator (on a plant of one's own, e.g. a PID that
stabilizes every member); its order is the design order.  :func:`fixed_order`
then puts the closed-loop poles of every vertex in ``|z - c| < r`` and
minimizes their common H2 bound.  The vertices are the listed models at
their softest and stiffest gear slope (plus, by ``fixed_order``'s
``stability_checks``, the nominal model with the benchmark's gain and delay
tests as stability-only vertices, on the benchmark's family); the region is
verified on every member of the target's set, violators added as vertices.
For C2 the region is also screened on the corners of the M1 and M2
uncertainty boxes (BENCHMARK.md, "Uncertainty boxes": the ``2^12`` extreme
members, at every gear slope), or of any box given as an
:class:`~robustdesign.analysis.UncertaintyBox`: the worst violating corners
become box vertices (the region, no H2 bound) and the problem is solved
again, so the poles of every box corner end in the region.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from ...analysis.family import PlantFamily
from ...analysis._ranges import RangeBox
from ...benchmark import load_benchmark
from ...controller import DiscreteController
from ..box import BoxRequirement, as_requirement
from ..method import BOX_RADIUS, Method, target_members
from ..reproduce import Reproducibility
from ..shipped import shipped_specs
from ..sliding import SlidingDesign, design_sliding
from .fixed_order import FixedOrderResult, fixed_order
from .region import Region

__all__ = ["LMIDesign", "design_lmi", "METHOD"]


@dataclass(frozen=True)
class LMIDesign:
    """Spec of the registered method ``lmi``.

    Attributes
    ----------
    target : {"C1", "C2"}
    start : SlidingDesign or DiscreteController
        The starting controller (a sliding-mode spec, designed on the family
        first, or a controller with one integrator); its order is the design
        order.
    radius, center : float
        The region ``|z - center| < radius``.
    models : tuple of str or None
        Models whose extreme gear slopes are the optimization's vertices
        (None: every model of the family).
    iters : int
        Iterations per phase of :func:`fixed_order`.
    center : float
    boxes : tuple of BoxRequirement, str or box
        Uncertainty boxes whose corners are screened and added as vertices
        (:func:`fixed_order`'s ``boxes``): requirements
        (:class:`~robustdesign.design.box.BoxRequirement`, their radius the
        region's), the definition's boxes by name (``"M1"``, ``"M2"``) or any box
        object (``UncertaintyBox.from_model``), each made a requirement at
        ``radius``.  Its own way, not the shared scenario loop of
        :mod:`robustdesign.design.box`: the screen's worst points become
        vertices of the LMI, which then proves the region on them.
    rounds : int
        Cutting-plane rounds of :func:`fixed_order`.
    """

    target: str
    start: SlidingDesign | DiscreteController
    radius: float
    models: tuple[str, ...] | None = None
    iters: int = 8
    center: float = 0.0
    boxes: tuple = ()
    rounds: int = 3

    def __post_init__(self):
        if not isinstance(self.start, (SlidingDesign, DiscreteController)):
            raise TypeError(f"LMIDesign.start must be a SlidingDesign or a DiscreteController "
                            f"(with one integrator), got {type(self.start).__name__}")
        bad = [b for b in self.boxes if not isinstance(b, (str, RangeBox, BoxRequirement))]
        if bad:
            raise TypeError(f"LMIDesign.boxes holds box requirements, box names ('M1', 'M2') "
                            f"or UncertaintyBox objects, got {type(bad[0]).__name__}")
        reqs = tuple(as_requirement(b, self.radius, samples=0, rounds=1) for b in self.boxes)
        off = [r for r in reqs if r.radius != self.radius]
        if off:
            raise ValueError(f"LMIDesign: box {off[0].name}'s radius {off[0].radius:g} is not "
                             f"the region's {self.radius:g} (the LMI proves one region)")
        for r in reqs:
            r.refuse_margin("lmi")
        object.__setattr__(self, "boxes", reqs)


def design_lmi(family: PlantFamily, spec: LMIDesign, *, partner=None, bench=None,
               progress=None) -> FixedOrderResult:
    """Fixed-order LMI design of ``spec.target`` (module docstring).

    Raises :class:`~robustdesign.design.result.DesignError` when the region
    cannot be reached.
    """
    bench = bench if bench is not None else load_benchmark()
    start = (spec.start if isinstance(spec.start, DiscreteController)
             else design_sliding(family, spec.start, bench=bench).controller)
    members = target_members(family, spec.target)
    boxes = [(b, b.corners()) for b in (req.resolve(bench) for req in spec.boxes)]
    # the benchmark's gain and delay tests belong to the arm's nominal model
    res = fixed_order(members, start, Region(spec.center, spec.radius),
                      vertices=_vertex_names(family, spec.models), iters=spec.iters,
                      bench=bench, stability_checks=len(family.nominal()) > 0,
                      rounds=spec.rounds, boxes=boxes, name=f"LMI fixed order {spec.target}",
                      verbose=progress or False)
    return replace(res, designed_for=tuple(m.name for m in members))


def _vertex_names(family: PlantFamily, models) -> list[str]:
    """The members of ``models`` (None: all) at their extreme gear slopes."""
    extremes = family.k1_extremes()
    if models is None:
        return extremes.names
    unknown = [m for m in models if m not in family.models]
    if unknown:
        raise ValueError(f"LMIDesign.models: no model {', '.join(map(repr, unknown))} in "
                         f"the family; its models are {', '.join(family.models)}")
    return [m.name for m in extremes if m.model in models]


METHOD = Method("lmi", "fixed-order robust design by dilated LMIs (pole region + H2 bound)",
                LMIDesign, design_lmi, lambda: shipped_specs("lmi"),
                lambda: replace(shipped_specs("lmi")["C1"], iters=1, radius=0.9999),
                Reproducibility(freqresp_rtol=None, cost_rtol=5e-3, chaotic=(
                    "the interior-point iterates of each LMI step (cvxpy + Clarabel) move "
                    "with the BLAS's last digits, and the alternating steps amplify it")))
