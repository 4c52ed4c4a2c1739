"""What a controller designed for an uncertainty box must keep there, and the loop that gets it.

:class:`BoxRequirement` is the one type every spec that designs for a box
carries: the box (a box of the definition by name, ``"M1"``/``"M2"``, or any
box object: :meth:`UncertaintyBox.from_ranges`, :meth:`UncertaintyBox.from_model`
for a plant of one's own), the largest closed-loop spectral radius allowed
over it, the largest requirement ratio (the nonlinear check), and the budget
of the search.

:func:`design_for_box` is the shared adversarial loop (Calafiore & Campi's
scenario approach with the scenarios found by a worst-case search, *IEEE
TAC* 51(5), 2006, in its simplest form):

1. the scenarios are the box's corners and ``samples`` Sobol' points (seed 0);
2. the design is accepted at the lowest order that meets the method's own
   acceptance and keeps the radius at or below ``radius`` on the scenarios,
   at every gear slope (or every model of a box of one's own);
3. the box search (:func:`robustdesign.analysis.robust_stability`, its own
   Sobol' sample, seed 1, and local optimization from the worst points)
   looks for a worse point; if it finds one above the limit, that point joins
   the scenarios and the order is chosen again, for ``rounds`` rounds at most.

Methods whose synthesis takes the scenarios itself keep their own loop and
read the same requirement: QFT's points join its templates, the LMI design's
its vertices, sliding mode screens the corners in its weight search, and the
direct tuner's scenarios are nonlinear runs (its module docstrings).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from .method import BOX_RADIUS
from .result import Check, DesignError

__all__ = ["BoxRequirement", "BoxRound", "BoxDesignError", "design_for_box", "as_requirement"]


class BoxDesignError(DesignError):
    """No order of the design holds on the box within the rounds."""


@dataclass(frozen=True)
class BoxRequirement:
    """What a controller must keep over an uncertainty box (module docstring).

    Attributes
    ----------
    box : str or box
        ``"M1"``, ``"M2"`` (a box of the definition), or a box object
        (``UncertaintyBox.from_ranges``, ``UncertaintyBox.from_model``).
    radius : float
        The largest closed-loop spectral radius allowed over the box (below 1:
        a margin for the points no search has seen).
    ratio : float
        The largest ratio of a requirement to its limit over the box
        (nonlinear runs; 1: the requirements themselves).
    samples : int
        Sobol' points of the box on top of its corners: the acceptance
        scenarios (seed 0) and each round's search (seed 1).
    rounds : int
        Rounds of the adversarial loop at most (0: no search).
    runs : int
        Nonlinear runs of a box check on top of the linear worst points (the
        tuner's scenarios, :meth:`settings`); 0: the linear search only.
    margin : float
        The loop stays stable (spectral radius below 1) on the box grown about
        its nominal by this factor (:meth:`grown_box`): a robust stability
        margin in robstab's sense of at least ``margin``.  The radius bound and
        the ratio are judged on the box itself.  Taken by the shared loop
        (:func:`design_for_box`), loop shaping and the direct tuner; the other
        methods refuse a margin above 1.
    corners : bool
        The nonlinear check also runs every corner of the box (the settling
        times are often worst there, where the linear search does not look).

    Examples
    --------
    >>> req = BoxRequirement("M2")
    >>> req.radius, req.samples, req.name
    (0.9997, 256, 'M2')
    >>> BoxRequirement("M2", radius=1.2)
    Traceback (most recent call last):
    ...
    ValueError: box requirement: radius must lie in (0, 1], got 1.2
    """

    box: object
    radius: float = BOX_RADIUS
    ratio: float = 1.0
    samples: int = 256
    rounds: int = 4
    runs: int = 0
    margin: float = 1.0
    corners: bool = False

    def __post_init__(self):
        if not (isinstance(self.box, str) or hasattr(self.box, "corners")):
            raise TypeError(f"box requirement: box must be a box's name ('M1', 'M2') or a box "
                            f"object, got {type(self.box).__name__}")
        for name, lo in (("radius", 0.0), ("ratio", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo < v <= 1):
                raise ValueError(f"box requirement: {name} must lie in (0, 1], got {v!r}")
        for name, lo in (("samples", 0), ("rounds", 0), ("runs", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"box requirement: {name} must be an integer >= {lo}, "
                                 f"got {v!r}")
        m = self.margin
        if not (isinstance(m, (int, float)) and not isinstance(m, bool) and math.isfinite(m)
                and m >= 1):
            raise ValueError(f"box requirement: margin must be a finite number >= 1, got {m!r}")
        if not isinstance(self.corners, bool):
            raise TypeError(f"box requirement: corners must be True or False, got "
                            f"{self.corners!r}")

    @property
    def name(self) -> str:
        """The box's name."""
        return self.box if isinstance(self.box, str) else self.box.name

    def settings(self):
        """The :class:`~robustdesign.evaluation.boxcheck.BoxSettings` of a box check with
        this requirement's budget and limits (no certificate, no margins).

        Examples
        --------
        >>> s = BoxRequirement("M2", radius=0.9998, ratio=0.95, samples=1024, runs=16).settings()
        >>> s.radius_limit, s.ratio_limit, s.samples, s.runs
        (0.9998, 0.95, 1024, 16)
        """
        from ..evaluation.boxcheck import BoxSettings

        return BoxSettings(samples=self.samples, runs=self.runs, certify=False, margins=False,
                           radius_limit=self.radius, ratio_limit=self.ratio,
                           stability_scale=float(self.margin),
                           nonlinear_corners=self.corners)

    def resolve(self, bench=None):
        """The box object (a name is looked up in the definition ``bench``)."""
        if not isinstance(self.box, str):
            return self.box
        from ..analysis.uncertainty import UncertaintyBox

        return UncertaintyBox.from_benchmark(bench, self.box)

    def grown_box(self, bench=None):
        """The box the loop must stay stable on: :meth:`resolve` grown by :attr:`margin`
        about its nominal; None when the margin is 1.

        Raises
        ------
        UncertaintyError
            The grown box makes a parameter non-positive.

        Examples
        --------
        >>> round(BoxRequirement("M2", margin=1.1).grown_box()["k1"].upper, 12)
        1.33
        """
        return None if self.margin == 1 else self.resolve(bench).scaled(self.margin)

    def refuse_margin(self, method: str) -> None:
        """Raise ``ValueError`` if :attr:`margin` is above 1 (for a method that does not
        take it)."""
        if self.margin != 1:
            raise ValueError(f"{method}: a box requirement with a stability margin "
                             f"({self.margin:g}) is taken by loopshape, the shared box loop "
                             "(hinf) and tuned; this method's box search takes the box itself")

    def scenarios(self, box) -> list[np.ndarray]:
        """The acceptance scenarios: the corners and ``samples`` Sobol' points (seed 0)."""
        return [box.corners()] + ([box.sample(self.samples, seed=0)] if self.samples else [])

    def holds_on(self, ctrl, box, scenarios, strict: bool = False) -> bool:
        """Radius at most :attr:`radius` (below it: ``strict``) at every scenario (every
        gear slope or model)."""
        from ..analysis.model_robust import box_radii

        r = float(np.nan_to_num(box_radii(ctrl, box, np.vstack(scenarios)), nan=np.inf).max())
        return r < self.radius if strict else r <= self.radius

    def search(self, ctrl, box):
        """The worst radius the box search finds (a ``WorstCase``; its own sample, seed 1)."""
        from ..analysis.model_robust import robust_stability

        return robust_stability(ctrl, box, samples=self.samples, seed=1, margins=False,
                                certify=False, upper=False).worst["radius"]


def as_requirement(box, radius: float = BOX_RADIUS, samples: int = 256, rounds: int = 4,
                   ratio: float = 1.0) -> BoxRequirement | None:
    """A spec's ``box`` field as a :class:`BoxRequirement` (None stays None; a name or
    box object gets the spec's older ``box_*`` fields)."""
    if box is None or isinstance(box, BoxRequirement):
        return box
    return BoxRequirement(box, radius=radius, ratio=ratio, samples=samples, rounds=rounds)


@dataclass(frozen=True)
class BoxRound:
    """One round of :func:`design_for_box`.

    Attributes
    ----------
    order : int
        Order of the controller the round chose.
    radius : float
        The largest closed-loop spectral radius the box search found for it.
    k1 : float
        Gear slope (Nm/rad) of that worst loop (NaN on a box of one's own).
    factors : dict
        The worst point's factors (parameters).
    box : str
        The box's name.
    source : box, optional
        The box object itself (for :meth:`check` on a box of one's own).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> b = BoxRound(2, 0.99, 100.0, {"k1": 1.0}, "M1")    # the nominal point of M1
    >>> c = b.check(reference_pid(), 1.0)                  # stable, lightly damped
    >>> c.ok, bool(0.999 < c.value < 1)
    (True, True)
    """

    order: int
    radius: float
    k1: float
    factors: dict
    box: str
    source: object = field(default=None, repr=False, compare=False)

    def __str__(self) -> str:
        where = " ".join(f"{k}={v:.3f}" for k, v in self.factors.items())
        slope = f" at k1 = {self.k1:.4g} Nm/rad" if math.isfinite(self.k1) else ""
        return (f"order {self.order}: worst radius {self.radius:.6f} over box {self.box}"
                f"{slope} ({where})")

    def check(self, ctrl, target: float, bench=None) -> Check:
        """The worst point's loops re-checked: poles of every gear slope (or model),
        computed afresh by :meth:`FamilyMember.closed_loop_poles` from the box's members
        (not the batched path of the box search)."""
        from ..analysis.family import worst_radius

        from ..analysis.uncertainty import UncertaintyBox

        box = self.source if self.source is not None else \
            UncertaintyBox.from_benchmark(bench, self.box)
        r = worst_radius(ctrl, box.members(box.coordinates(self.factors)))
        return Check(f"closed-loop radius at the worst point found in box {self.box}", r,
                     target, r <= target)


def design_for_box(make: Callable, full, members, requirement: BoxRequirement,
                   accept: Callable, *, reduce: bool = True, bench=None, progress=None,
                   label: str = "", remedy: str = "change the design's spec"):
    """The lowest order that passes ``accept`` and holds on the box (module docstring).

    Parameters
    ----------
    make : callable
        ``make(order)`` designs again, truncated to ``order``.
    full : DesignResult
        The full-order design.
    members : PlantFamily
        The loops every candidate order must stabilize.
    requirement : BoxRequirement
    accept : callable
        ``accept(controller)``: the method's own test (e.g. every benchmark
        requirement met on the evaluator).
    reduce : bool
        False: only the full order is tried.
    bench : Benchmark, optional
        The definition a box named by the requirement comes from.
    progress : callable, optional
    label : str
        Prefix of the progress lines (e.g. ``"C2"``).
    remedy : str
        What the error advises when no order holds.

    Returns
    -------
    (DesignResult, tuple of BoxRound)

    Raises
    ------
    BoxDesignError
        When no order, the full one included, holds after ``requirement.rounds``.
    """
    from .reduction import lowest_order

    box = requirement.resolve(bench)
    grown = requirement.grown_box(bench)
    scenarios = requirement.scenarios(box)
    grown_scenarios = requirement.scenarios(grown) if grown is not None else []
    stable = replace(requirement, radius=1.0)

    def ok(ctrl):
        return (accept(ctrl) and requirement.holds_on(ctrl, box, scenarios)
                and (grown is None or stable.holds_on(ctrl, grown, grown_scenarios, strict=True)))

    rounds = []
    for _ in range(requirement.rounds):
        res = lowest_order(make, full, members, ok) if reduce else full
        if res is full and not ok(full.controller):
            break
        found = requirement.search(res.controller, box)
        rounds.append(BoxRound(res.controller.order, float(found.value), float(found.k1),
                               dict(found.factors), box.name, None if isinstance(
                                   requirement.box, str) else box))
        if progress:
            progress(f"{label}: box round {len(rounds)}: {rounds[-1]}")
        beyond = requirement.search(res.controller, grown) if grown is not None else None
        if beyond is not None:
            rounds.append(BoxRound(res.controller.order, float(beyond.value),
                                   float(beyond.k1), dict(beyond.factors), grown.name, grown))
            if progress:
                progress(f"{label}: box round {len(rounds)}: {rounds[-1]}")
            if not beyond.value < 1:
                grown_scenarios.append(np.atleast_2d(beyond.point))
        if found.value <= requirement.radius and (beyond is None or beyond.value < 1):
            info = dict(res.info, **{f"box {box.name} round {i + 1}": str(b)
                                     for i, b in enumerate(rounds)})
            return replace(res, info=info), tuple(rounds)
        if found.value > requirement.radius:
            scenarios.append(np.atleast_2d(found.point))
    raise BoxDesignError(
        f"no order of the design holds on box {box.name} with radius <= {requirement.radius} "
        + (f"(and stays stable on {grown.name}) " if grown is not None else "")
        + f"and passes its acceptance after {len(rounds)} round(s) "
        f"({'; '.join(map(str, rounds)) or 'the full order fails'}): {remedy}")
