"""The registered method ``tuned``: CMA-ES stages from the reference PID.

Part of :mod:`robustdesign.design.tune` (the problem and the penalty: its docstring).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from ...benchmark import load_benchmark
from ...parallel import get_backend
from ..method import Method, target_members
from ..reproduce import Reproducibility
from ..shipped import shipped_specs
from ..structures import PID, Biquad, Structure, pid_structure
from .family import FamilyTuneResult, FamilyTuning, tune_family
from .rounds import tune_robust
from .search import TuneResult, tune

if TYPE_CHECKING:
    from ...controller import DiscreteController


@dataclass(frozen=True)
class TunedDesign:
    """Spec of the registered method ``tuned``: CMA-ES stages from the reference PID.

    C1: (1) the four PID gains from the reference PID on V_nom (``pid_budget``
    evaluations, step ``pid_sigma``), (2) that PID followed by biquads that start
    as the identity at ``start_freqs`` (Hz; near the arm's first two resonances
    of the soft and the stiff gear segment) with damping ``start_zeta``, on
    V_nom.  C2: (3) the same structure started at the C1 partner's values, on
    beta_1 V_1 + beta_2 V_2.  ``budget`` and ``sigma`` are those of the last
    stage; ``seed`` makes a run reproducible on any number of workers.
    ``divergence`` is the objective's penalty of diverged runs (the shipped C1
    was tuned with ``"order"``).  ``margin`` is the relative room asked of the
    settling and TNOISE limits on the listed models (0.05: at most 95 % of
    each limit).  ``integrator`` is the candidates' plant
    integrator: the shipped C1 was
    tuned on the RK4 reference, so that is the default that reproduces it
    (the exact maps are about 3x faster, but CMA-ES then takes another path).

    ``box`` makes stage 3 robust (:func:`tune_robust`): up to ``rounds``
    tunings, each adding the box points its check finds breaking the margins
    of ``box`` as scenarios: a tuple of
    :class:`~robustdesign.design.box.BoxRequirement` (the boxes searched, with
    one radius and ratio, each with its budget: ``samples`` linear points,
    ``runs`` nonlinear ones, the ``corners`` run and the stability ``margin``),
    or, the older spelling, a
    :class:`~robustdesign.evaluation.boxcheck.BoxSettings` for every box of
    the definition; ``add`` per box and round (the first round starts with what the
    check finds at C1, the later ones with ``round_budget`` evaluations each,
    then ``polish = (budget, sigma)`` from the first that holds);
    None tunes on the listed models only.  ``extra_freqs`` (Hz) appends
    biquads to C2 that start as the identity, more freedom for the box.

    ``start`` tunes from another design instead of the reference PID: a
    shipped method's name (``"mu"``: ``designs/controllers/mu_<target>.json``),
    a controller file or a controller, made a structure of pole/zero sections
    of its own order (:func:`~robustdesign.design.pole_zero.pole_zero_structure`), with
    ``extra_freqs`` biquads appended; C1 is then one stage on V_nom, C2 one
    (robust) stage on beta_1 V_1 + beta_2 V_2 with the C1 partner it is
    given (any method's result).

    ``then`` is a further stage on the same target, started from this stage's
    result: its pole/zero structure, with ``then.extra_freqs`` biquads
    appended, tuned with ``then``'s own budget, step, seed and margins (its
    ``start`` stays None; its ``backend`` and ``workers`` are this spec's).
    The result reports the stages' evaluations, runs and time summed.
    """

    target: str
    budget: int
    sigma: float
    pid_budget: int = 400
    pid_sigma: float = 0.2
    start_freqs: tuple[float, ...] = (9.0, 15.0)
    start_zeta: float = 0.3
    seed: int = 2005
    backend: str = "local"
    workers: int = 2
    popsize: int | None = None
    report_every: int = 10
    integrator: str = "rk4"
    box: Any = None
    rounds: int = 5
    add: int = 4
    round_budget: int | None = None
    polish: tuple | None = None
    divergence: str = "graded"
    extra_freqs: tuple[float, ...] = ()
    start: str | DiscreteController | None = None
    margin: float = 0.0
    then: TunedDesign | None = None

    def __post_init__(self):
        from ...evaluation.boxcheck import BoxSettings
        from ..box import BoxRequirement

        if self.then is not None and not (isinstance(self.then, TunedDesign)
                                          and self.then.target == self.target
                                          and self.then.start is None):
            raise ValueError(f"tuned: then must be a TunedDesign of the same target "
                             f"({self.target}) with no start of its own (it starts from "
                             f"this stage's result), got {self.then!r}")

        if not 0.0 <= self.margin < 1.0:
            raise ValueError(f"tuned: margin must be in [0, 1) (a fraction of each limit), "
                             f"got {self.margin!r}")
        box = (self.box,) if isinstance(self.box, BoxRequirement) else self.box
        if isinstance(box, tuple) and box and all(isinstance(b, BoxRequirement) for b in box):
            if len({(b.radius, b.ratio) for b in box}) > 1:
                raise ValueError("tuned: the boxes of a spec share one radius and one ratio "
                                 "(the objective's limits)")
            object.__setattr__(self, "box", box)
        elif box is not None and not isinstance(box, BoxSettings):
            raise TypeError(f"tuned: box must be BoxRequirement(s) or a BoxSettings, got "
                            f"{type(box).__name__}")

    def box_check(self):
        """``(settings, boxes)`` of the robust stage: the ``BoxSettings`` (one per box
        name, or one for all) and the boxes searched (None: every box of the definition)."""
        if isinstance(self.box, tuple):
            return {b.name: b.settings() for b in self.box}, tuple(b.box for b in self.box)
        return self.box, None


def _every(n: int, progress):
    if progress is None:
        return None

    def callback(g):
        if g.generation % n == 0:
            progress(f"gen {g.generation:4d}  evals {g.evaluations:6d}  best f "
                     f"{g.best_f:10.2f}  best V "
                     + (f"{g.best_cost:8.3f}" if g.best_cost is not None else "       -")
                     + f"  sigma {g.sigma:.3g}")
    return callback


def start_controller(start, target: str):
    """The controller ``TunedDesign.start`` names: a shipped design's ``<target>`` file,
    a controller file, or a controller itself.

    Raises
    ------
    ValueError
        Neither a shipped design nor a readable controller file.
    """
    from pathlib import Path

    from ...controller import DiscreteController, load_controller
    from ..shipped import controllers_dir

    if isinstance(start, DiscreteController):
        return start
    shipped = controllers_dir() / f"{start}_{target}.json"
    path = shipped if shipped.is_file() else Path(start)
    if not path.is_file():
        raise ValueError(f"tuned: start {start!r} is neither a shipped design (no {shipped}) "
                         "nor a controller file")
    return load_controller(path)


def _from_start(spec: TunedDesign, bench, partner, common, progress, say):
    """One tuning of ``spec.target`` from the pole/zero structure of ``spec.start``."""
    from ..pole_zero import pole_zero_structure

    ctrl = start_controller(spec.start, spec.target)
    structure = pole_zero_structure(ctrl, f"tuned from {ctrl.name}").with_parts(
        *(Biquad(f, spec.start_zeta, f, spec.start_zeta) for f in spec.extra_freqs))
    say(f"{spec.target} from {ctrl.name} (order {ctrl.order}) as {structure.n_params} "
        f"pole/zero coordinates, {spec.budget} evaluations")
    options = dict(budget=spec.budget, sigma0=spec.sigma,
                   callback=_every(spec.report_every, progress), **common)
    if spec.target == "C1":
        return tune(structure, "C1", **options)
    if partner is None:
        raise ValueError("tuned C2 is judged with a C1: pass it as partner")
    return _tune_c2(spec, structure, dict(options, partner=partner.controller), say)


def _tune_c2(spec: TunedDesign, structure, options: dict, say):
    """C2 from ``structure``: on the listed models, or robust over ``spec.box``."""
    if spec.box is None:
        return tune(structure, "C2", **options)
    say(f"robust over the boxes: up to {spec.rounds} rounds, +{spec.add} scenarios per box "
        "and round")
    settings, boxes = spec.box_check()
    options = dict(options)
    seed, bench = options.pop("seed"), options.pop("bench")
    return tune_robust(structure, bench, rounds=spec.rounds, settings=settings, boxes=boxes,
                       add=spec.add, seed=seed, prime=True, round_budget=spec.round_budget,
                       polish=spec.polish, progress=say, **options)


def _common(spec: TunedDesign, bench, pool) -> dict:
    """The tuner's options that every stage of ``spec`` takes from it."""
    return dict(bench=bench, backend=pool, seed=spec.seed, popsize=spec.popsize,
                integrator=spec.integrator, divergence=spec.divergence, margin=spec.margin)


def _chained(first: TuneResult, then: TuneResult) -> TuneResult:
    """``then`` (a stage started from ``first``'s result) with both stages' work summed."""
    return replace(then, history=first.history + then.history,
                   evaluations=first.evaluations + then.evaluations,
                   runs=first.runs + then.runs, wall_time=first.wall_time + then.wall_time)


def design_tuned(family, spec: TunedDesign | FamilyTuning, *, partner=None, bench=None,
                 progress=None) -> TuneResult | FamilyTuneResult:
    """Direct tuning of ``spec.target`` (stages in :class:`TunedDesign`).

    The registered entry point (:mod:`robustdesign.design.method`); C2 needs
    the tuned C1 as ``partner``.  ``family`` names the members the loops are
    promised stable on (the objective screens every gear slope itself).  A
    :class:`.family.FamilyTuning` spec tunes on its own cost over ``family``
    instead (:func:`.family.tune_family`: any plant, no benchmark).
    """
    if isinstance(spec, FamilyTuning):
        return tune_family(family, spec)
    bench = bench if bench is not None else load_benchmark()
    say = progress or (lambda text: None)
    with get_backend(spec.backend, spec.workers) as pool:
        common = _common(spec, bench, pool)
        if spec.start is not None:
            res = _from_start(spec, bench, partner, common, progress, say)
        elif spec.target == "C1":
            ref = bench.reference_controller
            say(f"stage 1: PID gains from the reference PID, {spec.pid_budget} evaluations")
            pid = tune(pid_structure(ref.Kp, ref.Ki, ref.Kd, ref.Tf, h=bench.h), "C1",
                       budget=spec.pid_budget, sigma0=spec.pid_sigma,
                       callback=_every(spec.report_every, progress), **common)
            say(str(pid))
            say(f"stage 2: C1 = PID + {len(spec.start_freqs)} biquads, {spec.budget} "
                f"evaluations")
            start = Structure((PID(*pid.structure.values(pid.x)[0]),)
                              + tuple(Biquad(f, spec.start_zeta, f, spec.start_zeta)
                                      for f in spec.start_freqs), bench.h, "PID + biquads")
            res = tune(start, "C1", budget=spec.budget, sigma0=spec.sigma,
                       callback=_every(2 * spec.report_every, progress), **common)
        else:
            if not isinstance(partner, TuneResult):
                raise ValueError("tuned C2 starts from the tuned C1: pass it as partner")
            say(f"stage 3: C2 from C1 on M1 and M2, {spec.budget} evaluations")
            values = partner.structure.values(partner.x)
            start = Structure((PID(*values[0]),) + tuple(Biquad(*v) for v in values[1:])
                              + tuple(Biquad(f, spec.start_zeta, f, spec.start_zeta)
                                      for f in spec.extra_freqs), bench.h, "PID + biquads")
            options = dict(budget=spec.budget, sigma0=spec.sigma, partner=partner.controller,
                           callback=_every(spec.report_every // 2 or 1, progress), **common)
            res = _tune_c2(spec, start, options, say)
        stage, n = spec, 1
        while stage.then is not None:
            stage = stage.then
            say(str(res))
            start = res.controller.with_name(f"stage {n}'s {spec.target}")
            res = _chained(res, _from_start(replace(stage, start=start), bench, partner,
                                            _common(stage, bench, pool), progress, say))
            n += 1
    say(str(res))
    members = tuple(m.name for m in target_members(family, spec.target))
    return replace(res, method="tuned",
                   controller=res.controller.with_name(f"tuned {spec.target}"),
                   designed_for=members)


#: How a CMA-ES redesign reproduces on another machine: V within 1 %, the response not compared.
CMA_ES_REPRODUCIBILITY = Reproducibility(freqresp_rtol=None, cost_rtol=1e-2, chaotic=(
    "CMA-ES ranks candidates by V; a last digit that reorders two of them sends the search "
    "on another path"))

METHOD = Method("tuned", "direct tuning of a PID + biquads on the benchmark cost (CMA-ES)",
                (TunedDesign, FamilyTuning), design_tuned, lambda: shipped_specs("tuned"),
                lambda: TunedDesign("C1", budget=12, sigma=0.15, pid_budget=12, popsize=6,
                                    backend="serial", workers=1),
                CMA_ES_REPRODUCIBILITY,
                benchmark_only="its default specs tune the benchmark's cost V on its nonlinear "
                               "models; give FamilyTuning specs (design.tune.family: a cost of "
                               "your own) to tune on a family of your plant",
                own_specs=(FamilyTuning,))
