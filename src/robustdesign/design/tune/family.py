"""Direct tuning on a cost of the user's own, over a family of the user's plant.

Where there is no benchmark cost, the problem is::

    minimize  J(C_x, family)   subject to   rho(A_cl(C_x, m)) < radius_limit  for every member m

for a fixed structure ``x -> C_x`` (:mod:`..structures`), ``J`` any function
of the controller and the family (:func:`step_iae` is one: the worst integral
of the absolute tracking error of a unit step), ``rho`` the closed-loop
spectral radius of each member's sampled loop (``FamilyMember.closed_loop_matrix``).
CMA-ES (the ``cma`` package, as :func:`.search.tune`) searches the log10
coordinates; a candidate unstable on some member scores
``F_LINEAR + excess radius``, so that the search ranks infeasible points by
how far they are off and never takes one for a solution.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..._tolerances import DT_RTOL
from ...analysis.family import worst_radius
from ...controller import DiscreteController
from ..result import Check, DesignBound, DesignError, DesignResult, Verification, stability_checks
from ..structures import Structure
from .objective import F_LINEAR
from .search import cma_strategy, run_generations

__all__ = ["FamilyTuning", "FamilyTuneResult", "tune_family", "step_iae"]

#: ``verify``: the cost recomputed on the family agrees with the claimed one to this
#: (relative to ``max(1, |cost|)``; the same computation, so rounding only).
COST_RTOL = 1e-9


def _step_response(ctrl: DiscreteController, member, steps: int) -> np.ndarray:
    """Measured-angle response ``y_k`` of ``member``'s sampled loop to a unit reference step
    (``e = r - y`` delayed, ``u = C(z) e``), ``k = 0 .. steps - 1``."""
    Acl = member.closed_loop_matrix(ctrl)
    Ad, Bd, Cy = member.zoh()
    n, N = Ad.shape[0], Acl.shape[0]
    nd = N - ctrl.order
    b = np.zeros(N)
    b[:n] = Bd[:, 0] * ctrl.D[0, 0]
    b[nd:] = ctrl.B[:, 0]
    row = np.zeros(N)
    row[:n] = Cy[0]
    x, y = np.zeros(N), np.empty(steps)
    for k in range(steps):
        y[k] = row @ x
        x = Acl @ x + b
    return y


def step_iae(t_end: float) -> Callable[[DiscreteController, object], float]:
    """The cost ``max_m h sum_k |1 - y_k|`` over ``t_end`` seconds of a unit reference
    step: the worst member's integral of the absolute error (IAE; Astrom & Hagglund,
    *Advanced PID Control*, 2006, section 4.3).

    Examples
    --------
    A pure gain ``g`` on an integrator ``y+ = y + h u`` (no delay) tracks with the
    error ``(1 - g h)^k``: the IAE is ``h / (g h)`` for a long enough window.

    >>> from robustdesign.analysis.models import as_family
    >>> h = 0.01
    >>> fam = as_family([([[0.0]], [[1.0]], [[1.0]], [[0.0]])], h, delay=0)
    >>> C = DiscreteController.from_tf([20.0], [1.0], h)
    >>> round(step_iae(5.0)(C, fam), 6)      # h / (g h) = 1 / 20
    0.05
    """
    t_end = float(t_end)
    if not t_end > 0:
        raise ValueError(f"t_end must be positive, got {t_end!r}")

    def cost(ctrl: DiscreteController, family) -> float:
        worst = 0.0
        for m in family:
            y = _step_response(ctrl, m, int(math.ceil(t_end / m.h)))
            worst = max(worst, float(m.h * np.abs(1.0 - y).sum()))
        return worst

    cost.__name__ = f"step IAE over {t_end:g} s"
    return cost


@dataclass(frozen=True)
class FamilyTuning:
    """Spec of the method ``tuned`` on a family of the user's own (:func:`tune_family`).

    Attributes
    ----------
    target : {"C1", "C2"}
    structure : Structure
        The controller structure and its start (``structure.x0``).
    cost : callable
        ``cost(controller, family) -> float``, lower is better (e.g. :func:`step_iae`).
    budget, sigma0, seed, popsize
        CMA-ES: evaluations, initial step (decades), seed, population.
    radius_limit : float
        Every member's closed-loop spectral radius must stay below it.
    """

    target: str
    structure: Structure
    cost: Callable
    budget: int = 300
    sigma0: float = 0.3
    seed: int = 1
    popsize: int | None = None
    radius_limit: float = 1.0

    def __post_init__(self):
        if self.target not in ("C1", "C2"):
            raise ValueError(f"target must be 'C1' or 'C2', got {self.target!r}")
        if not callable(self.cost):
            raise ValueError(f"cost must be a function (controller, family) -> float, got "
                             f"{self.cost!r}")
        if not 0.0 < self.radius_limit <= 1.0:
            raise ValueError(f"radius_limit must lie in (0, 1], got {self.radius_limit!r}")
        if int(self.budget) < 1:
            raise ValueError(f"budget must be at least 1, got {self.budget!r}")


@dataclass(frozen=True, eq=False, kw_only=True)
class FamilyTuneResult(DesignResult):
    """A controller tuned on a user's cost: the cost, the worst radius, the search."""

    target: str = "C1"
    cost_value: float = math.nan
    start_cost: float = math.nan
    worst_radius: float = math.nan
    radius_limit: float = 1.0
    evaluations: int = 0
    seconds: float = 0.0
    cost: Callable | None = field(default=None, repr=False)

    @property
    def bound(self) -> DesignBound:
        """The cost reached (lower is better)."""
        return DesignBound("cost", float(self.cost_value),
                           getattr(self.cost, "__name__", "the user's cost"), upper=True)

    def verify(self, family) -> Verification:
        """The cost recomputed on ``family`` (to 1e-9 relative) and every member's loop
        stable by its closed-loop poles, below the radius limit."""
        again = float(self.cost(self.controller, family))
        checks = [Check("cost recomputed", again, self.cost_value,
                        bool(abs(again - self.cost_value) <= COST_RTOL * max(1.0, abs(again))))]
        checks += stability_checks(self.controller, family, self.designed_for)
        if self.radius_limit < 1:
            radius = worst_radius(self.controller, family)
            checks.append(Check("worst closed-loop radius", radius, self.radius_limit,
                                bool(radius < self.radius_limit)))
        return Verification("tuned", tuple(checks))

    def table(self) -> str:
        """The cost from the start to the end, the radius and the search's size."""
        return (f"tuned {self.target} on the user's cost ({self.bound.bounds}): "
                f"{self.start_cost:.6g} -> {self.cost_value:.6g}; worst closed-loop radius "
                f"{self.worst_radius:.6f} (limit {self.radius_limit:g}); "
                f"{self.evaluations} evaluations in {self.seconds:.1f} s")


def tune_family(family, spec: FamilyTuning) -> FamilyTuneResult:
    """CMA-ES on ``spec.cost`` with every member of ``family`` stable (module docstring).

    Deterministic: the same spec and family give the same controller, bit for bit.

    Examples
    --------
    A PI on a first-order lag with a one-sample delay, on two gains:

    >>> from robustdesign.analysis.models import as_family
    >>> from robustdesign.design.structures import PID, Structure
    >>> h = 0.01
    >>> fam = as_family([([[-1.0]], [[g]], [[1.0]], [[0.0]]) for g in (1.0, 2.0)], h, delay=1)
    >>> s = Structure((PID(1.0, 1.0, 1e-3, 0.05),), h, "PI")
    >>> res = tune_family(fam, FamilyTuning("C1", s, step_iae(3.0), budget=60))
    >>> res.cost_value < res.start_cost, res.worst_radius < 1, res.verify(fam).ok
    (True, True, True)
    """
    t0 = time.perf_counter()
    structure = spec.structure
    members = list(family)
    if not members:
        raise DesignError("tuned: the family has no members")
    if any(abs(m.h - structure.h) > DT_RTOL * m.h for m in members):
        raise DesignError(f"tuned: the structure's sample time {structure.h:g} s differs from "
                          f"the family's {members[0].h:g} s")

    def score(x) -> tuple[float, float]:
        c = structure.controller(np.asarray(x, dtype=float))
        r = worst_radius(c, members)
        if not r < spec.radius_limit:
            return F_LINEAR + (r - spec.radius_limit), r
        value = float(spec.cost(c, family))
        if not math.isfinite(value):
            raise DesignError(f"tuned: the cost gave {value} for the stable controller at "
                              f"{structure.describe(np.asarray(x, dtype=float))}; a cost must "
                              "be finite on every stabilizing controller")
        return value, r

    es = cma_strategy(structure, spec.sigma0, spec.seed, spec.budget, spec.popsize)
    f0, r0 = score(structure.x0)
    best = [(f0, r0, structure.x0)]

    def keep_best(X, scored):
        for (f, r), x in zip(scored, X):
            if f < best[0][0]:
                best[0] = (f, r, np.asarray(x, dtype=float))

    evaluations = run_generations(es, spec.budget, 1, lambda X: [score(x) for x in X],
                                  lambda s: s[0], keep_best)
    f, r, x = best[0]
    if not f < F_LINEAR:
        raise DesignError(f"tuned: no candidate keeps every member's loop below radius "
                          f"{spec.radius_limit:g} (the best: {r:.6f}); start from a "
                          "stabilizing structure")
    ctrl = structure.controller(x, f"tuned {spec.target}")
    return FamilyTuneResult(method="tuned", controller=ctrl, target=spec.target,
                            cost_value=f, start_cost=f0, worst_radius=r,
                            radius_limit=spec.radius_limit, evaluations=evaluations,
                            seconds=time.perf_counter() - t0, cost=spec.cost,
                            designed_for=tuple(m.name for m in members),
                            info={"cost": f, "start cost": f0, "worst radius": r,
                                  "evaluations": evaluations})
