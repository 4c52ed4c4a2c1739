"""The registered method ``qft``: templates, bounds and automatic loop shaping, C1 and C2.

Each controller is shaped (:func:`~robustdesign.design.qft.shaping.automatic_loop_shaping`)
in two stages: against the bounds at the coarse frequencies
:data:`OMEGA_COARSE`, then from there against those at the dense
:data:`OMEGA` (half the budget).  The bounds (:func:`closed_loop_specs`):

* robust stability ``|T| <= mu`` at every template point;
* output sensitivity ``|S| <= 2.5`` (8 dB);
* disturbance rejection at the tool, weights from the reference PID
  (:func:`reference_weight`): ``|z / w|`` at most ``stiff`` and ``|z / v|``
  at most ``stiff_v`` times what the PID gives below ``low`` rad/s (worst
  over the same family: as stiff as the PID), rising to the flat caps
  ``cap_w`` (to 300 rad/s) and ``cap_v`` (to 100 rad/s) m/Nm, well below
  the PID's resonance peaks (1.97 and 6.8 mm/Nm on Mnom);
* noise: ``|C / (1 + L)| <= noise`` Nm/rad above 500 rad/s;
* the benchmark's checks as stability bounds: the nominal model's
  templates with the loop gain x2.5 and with 3 more samples of delay,
  ``|T| <= check_mu``.

C2's specs are looser than C1's: the same levels are infeasible over M2 for
a controller of order <= 7 with the decay rates asked; the decay rates keep
settling inside the requirements.  The start is :func:`initial_loop` (a
filtered PID), :func:`arm_mode_loop` (the arm's first mode phase-stabilized
by a right half-plane pole pair) or, with ``start_lead``, the partner C1's
loop with a lead/lag added.

Templates over an uncertainty box (``QFTDesign.box``).  The listed
models are a sample of their box (BENCHMARK.md, "Uncertainty boxes"); C2 must
hold on the whole of it.  With ``box = "M2"`` (which contains M1) the
templates of the robust stability bound ``|T| <= box_mu`` are those of box
points (:func:`box_points`): the corners of the box's least damped faces
(every damping factor at its lower end, the gear at either end of its range;
Jm, the arm inertias together, k2 and k3 at their corners) and seeded Sobol'
points, each at every gear slope; their closed loops are watched by the
shaper as well, with the decay rate ``decay_rate["<box> box"]``.  The
performance bounds stay on the listed models, which the cost is computed on.
With ``box_rounds`` the design is adversarial: the shaped C2 is searched over
the whole box (:func:`~robustdesign.analysis.robust.robust_stability`:
corners, Sobol' points, local search); a worst point outside the promised
radius ``exp(-decay_rate["<box> box"] h)`` joins the box's templates and
watched loops and the dense stage is shaped again from the loop found.
This is QFT's own adversarial loop, not the shared one of
:mod:`robustdesign.design.box`: in QFT the box enters the design itself,
as templates whose bounds the loop is shaped against.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...analysis.family import PlantFamily
from ...analysis.uncertainty import UncertaintyBox
from ...controller import reference_pid
from ..method import Method, target_members
from ..box import BoxRequirement, as_requirement
from ..reproduce import Reproducibility
from ..shipped import shipped_specs
from .bounds import (ControlEffort, InputDisturbance, RobustStability, Sensitivity,
                     ToolDisturbance, compute_bounds)
from .family import QFTFamilyDesign, design_qft_family
from .loop import LoopController
from .shaping import QFTResult, automatic_loop_shaping
from .templates import Templates

__all__ = ["OMEGA_COARSE", "OMEGA", "NOMINAL", "QFTDesign", "design_qft", "initial_loop",
           "arm_mode_loop",
           "reference_weight", "closed_loop_specs", "qft_problem", "box_points", "box_family",
           "METHOD"]

#: Coarse design frequencies (rad/s) of the first shaping stage.
OMEGA_COARSE = np.array([0.5, 1, 2, 4, 7, 10, 13, 16, 18, 20, 22, 25, 28, 31, 34, 38, 45,
                         55, 65, 78, 90, 100, 120, 150, 200, 300, 400, 500, 650, 800, 1200,
                         2000, 3500])

#: Design frequencies (rad/s) of the final stage: 3 % apart from 7 to 130 rad/s,
#: where the arm's lightly damped antiresonances and resonances of the family
#: lie (first pair 11-40 and 45-100 rad/s over M2 and the gear slopes), 5 %
#: apart to 1300 rad/s (crossover, delay), sparse elsewhere.
OMEGA = np.unique(np.concatenate([
    [0.5, 1, 2, 3, 4, 5, 6], np.geomspace(7.0, 130.0, 100), np.geomspace(130.0, 1300.0, 45),
    [1600, 2000, 2700, 3500]]))

#: The nominal plant of the templates: Mnom at rest (softest gear segment).
NOMINAL = "nom / k1=16.7"


@dataclass(frozen=True)
class QFTDesign:
    """Spec of the registered method ``qft`` (module docstring for the levels).

    Attributes
    ----------
    target : {"C1", "C2"}
    mu, stiff, stiff_v, cap_w, cap_v, noise, low : float
        Spec levels of :func:`closed_loop_specs`.
    decay_rate : float or dict
        Least decay rate (1/s) of the closed loops, per model set if a dict.
    max_evals : int
        Budget of the coarse stage (the dense stage gets half).
    start_lead : (float, float) or None
        C2 only: start from the partner's loop with a lead ``(omega, ratio)``
        added (``LoopController.add_lead``); None starts from :func:`initial_loop`.
    omega_coarse, omega : tuple of float
        The two stages' design frequencies (rad/s).
    box : BoxRequirement, str or None
        C2: an uncertainty box of the definition whose points' templates
        join the robust stability bound (module docstring); None: none.  As a
        :class:`~robustdesign.design.box.BoxRequirement`, its ``samples`` are
        each search's Sobol' points and its ``rounds`` the searches at most;
        a name is made one with ``box_search``, ``box_rounds`` and radius 1.
        The radius the box's loops are held to is ``exp(-decay_rate["<box>
        box"] h)`` when the decay rates name the box, else the requirement's.
    box_mu : float
        The ``|T|`` bound at the box's template points.
    box_samples : int
        Sobol' points (seed 0) of the box on top of its face corners.
    check_mu : float
        The ``|T|`` bound of the nominal model's templates with the loop gain
        x2.5 and with 3 more samples of delay (the benchmark's checks).
    start : {"pid", "arm"}
        The starting loop without ``start_lead``: :func:`initial_loop` or
        :func:`arm_mode_loop`.
    box_rounds : int
        Deprecated spelling of the requirement's ``rounds`` (for a name).
        Adversarial rounds over ``box``: search the designed C2's worst
        closed-loop radius over the box (:func:`_box_search`); if it exceeds
        the radius the box's watched loops are held to (decay rate
        ``decay_rate["<box> box"]``), add that point to the box's templates and
        watched loops and shape again from the loop found (dense stage).  At
        most this many searches.
    box_search : int
        Deprecated spelling of the requirement's ``samples`` (for a name): Sobol'
        points of each search, on top of the box's corners.
    """

    target: str
    mu: float = 1.6
    stiff: float = 1.0
    stiff_v: float = 1.05
    cap_w: float = 0.8e-3
    cap_v: float = 4e-3
    noise: float = 4000.0
    low: float = 8.0
    decay_rate: object = 0.0
    max_evals: int = 3000
    start_lead: tuple | None = None
    omega_coarse: tuple = field(default=tuple(OMEGA_COARSE))
    omega: tuple = field(default=tuple(OMEGA))
    box: BoxRequirement | str | None = None
    box_mu: float = 3.0
    box_samples: int = 16
    check_mu: float = 8.0
    start: str = "pid"
    box_rounds: int = 0
    box_search: int = 256

    def __post_init__(self):
        if self.start not in ("pid", "arm"):
            raise ValueError(f"qft: start must be 'pid' or 'arm', got {self.start!r}")
        object.__setattr__(self, "box", as_requirement(self.box, 1.0, self.box_search,
                                                       self.box_rounds))
        if self.box is not None:
            self.box.refuse_margin("qft")

    @property
    def sets(self) -> tuple[str, ...]:
        """The model sets of the templates: Mnom (C1) or Mnom, M1, M2 (C2)."""
        return ("nom",) if self.target == "C1" else ("nom", "M1", "M2")


def initial_loop(h: float) -> LoopController:
    """A filtered PID (Kp 60, Ki 300, Kd 4, Tf 2 ms) with a neutral filter at 90 rad/s.

    Examples
    --------
    >>> initial_loop(0.0005).order
    5
    """
    c = LoopController(_PID_GAIN, h, zeros=(_PID_ZERO,), poles=((500.0,), (3000.0,)))
    return c.add_notch(90.0, 0.3, 0.3)


#: The gain and the complex zero pair of :func:`initial_loop`'s PID, which
#: :func:`arm_mode_loop` starts from as well.
_PID_GAIN, _PID_ZERO = 300.0, (8.53, 0.86)


def arm_mode_loop(h: float, nominal) -> LoopController:
    """The PID of :func:`initial_loop` with the arm's first mode phase-stabilized.

    The collocated loop ``y/u`` of the nominal model has its first
    antiresonance ``wa`` and resonance ``wr`` close together (18 and 55
    rad/s at rest): the template swings by +180 deg and back between them,
    and a stable controller pole pair there drags the loop's phase round the
    -180 deg line.  This start puts an *unstable* pole pair (``zeta = -0.5``)
    at ``sqrt(wa wr)``, whose phase rises by 180 deg where a stable pair's
    falls, and a zero pair at ``wr`` (``zeta = 0.5``); a roll-off pair at
    1330 rad/s (``zeta = 0.7``) keeps the order at 5.  A controller with
    right half-plane poles is admissible in QFT (Horowitz 1992, *Quantitative
    Feedback Design Theory*, sec. 6: the bounds hold for any ``L0``; the
    Nyquist condition is checked here by the closed-loop poles the shaper
    watches).  The shaper keeps the pair's sign and moves every factor.

    Parameters
    ----------
    h : float
        Sample time (s).
    nominal : FamilyMember
        The nominal plant (its ``antiresonances()`` and ``resonances()``).

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> c = arm_mode_loop(0.0005, PlantFamily.from_benchmark(sets=("nom",))[0])
    >>> c.order, c.poles[0][1], round(c.poles[0][0], 1)
    (5, -0.5, 31.8)
    """
    wa, wr = float(nominal.antiresonances()[0]), float(nominal.resonances()[0])
    return LoopController(_PID_GAIN, h, zeros=(_PID_ZERO, (wr, 0.5)),
                          poles=((math.sqrt(wa * wr), -0.5), (1330.0, 0.7)))


def reference_weight(family: PlantFamily, spec, bench, factor: float, cap: float, low: float):
    """``W = min(cap, factor * max_i |H_i| * max(1, omega / low)^2)``, ``H`` the spec's
    transfer under the reference PID, worst over the family: PID-like stiffness
    below ``low`` rad/s, rising continuously to the flat ``cap`` above."""
    pid = reference_pid(bench)

    def weight(omega):
        t = Templates.from_family(family, np.asarray(omega, float), nominal=NOMINAL)
        worst = spec.transfer(t, pid.freqresp(t.omega) * t.p0).max(axis=0)
        return np.minimum(cap, factor * worst * np.maximum(1.0, t.omega / low) ** 2)

    return weight


def closed_loop_specs(family: PlantFamily, nominal: Templates, bench, spec: QFTDesign) -> list:
    """The closed-loop specs of a design and the templates they use (module docstring)."""
    zw, zv = InputDisturbance(output="z"), ToolDisturbance()
    w_w = reference_weight(family, zw, bench, spec.stiff, spec.cap_w, spec.low)
    w_v = reference_weight(family, zv, bench, spec.stiff_v, spec.cap_v, spec.low)
    return [RobustStability(spec.mu), Sensitivity(2.5),
            InputDisturbance(w_w, omega_range=(0, 300.0), output="z"),
            ToolDisturbance(w_v, omega_range=(0, 100.0)),
            ControlEffort(spec.noise, omega_range=(500.0, np.inf)),
            (RobustStability(spec.check_mu, name=f"|T| <= {spec.check_mu:g}, gain x2.5"),
             nominal.scaled(2.5)),
            (RobustStability(spec.check_mu, name=f"|T| <= {spec.check_mu:g}, delay +3"),
             nominal.delayed(3))]


def box_points(box: UncertaintyBox, samples: int = 16) -> np.ndarray:
    """Normalized points of a box's templates (module docstring).

    The corners with every damping factor (``d1 d2 d3 fm fa``) at its lower
    end, ``k1`` at either end, ``Jm``, the arm inertias ``Ja1 = Ja2 = Ja3``,
    ``k2`` and ``k3`` at their corners (factors not in the box are skipped),
    then ``samples`` Sobol' points of the whole box (seed 0).

    Examples
    --------
    >>> box = UncertaintyBox.from_benchmark(set="M2")
    >>> pts = box_points(box, 16)
    >>> pts.shape, np.unique(pts[:32, box.names.index("d2")]).tolist()
    ((48, 12), [-1.0])
    """
    names = list(box.names)
    groups = [[n for n in g if n in names]
              for g in (["k1"], ["Jm"], ["Ja1", "Ja2", "Ja3"], ["k2"], ["k3"])]
    groups = [g for g in groups if g]
    corners = np.zeros((2 ** len(groups), box.dim))
    for n in ("d1", "d2", "d3", "fm", "fa"):
        if n in names:
            corners[:, names.index(n)] = -1.0
    for k, g in enumerate(groups):
        sign = np.where((np.arange(len(corners)) >> k) & 1, 1.0, -1.0)
        for n in g:
            corners[:, names.index(n)] = sign
    return np.vstack([corners, box.sample(samples, 0)]) if samples else corners


def box_family(box: UncertaintyBox, samples: int = 16, extra=()) -> PlantFamily:
    """The members (every gear slope) of :func:`box_points` and of the normalized
    points ``extra`` (the worst points of the adversarial rounds, appended in
    order), models named ``"<box> box:<i>"`` (their set: ``"<box> box"``).

    Examples
    --------
    >>> fam = box_family(UncertaintyBox.from_benchmark(set="M1"), 0)
    >>> len(fam), fam[0].set
    (160, 'M1 box')
    >>> len(box_family(UncertaintyBox.from_benchmark(set="M1"), 0, [np.ones(12)]))
    165
    """
    pts = list(box_points(box, samples)) + [np.asarray(p, float) for p in extra]
    return PlantFamily([m for i, p in enumerate(pts)
                        for m in box.members(p, name=f"{box.name} box:{i + 1}")])


def qft_problem(family: PlantFamily, spec: QFTDesign, bench, omega, phases=None, extra=()):
    """``(family, bounds)``: the spec's members of ``family`` and the intersected
    bounds at ``omega`` (on the phase grid ``phases``, default 2 deg steps); with
    ``spec.box``, the box's templates (:func:`box_family`, with the points
    ``extra``) in a robust stability bound."""
    fam = family.select(set=spec.sets)
    t = Templates.from_family(fam, omega, nominal=NOMINAL)
    tnom = t if spec.target == "C1" else Templates.from_family(fam.nominal(), omega,
                                                               nominal=NOMINAL)
    specs = closed_loop_specs(fam, tnom, bench, spec)
    if spec.box is not None:
        members = box_family(spec.box.resolve(bench), spec.box_samples, extra)
        tbox = Templates.from_family(PlantFamily(list(fam.nominal()) + list(members)), omega,
                                     nominal=NOMINAL)
        specs.append((RobustStability(spec.box_mu, name=f"|T| <= mu, box {spec.box.name}"), tbox))
    return fam, compute_bounds(specs, t, phases)


def design_qft(family: PlantFamily, spec: QFTDesign, *, partner=None, bench=None,
               progress=None) -> QFTResult:
    """QFT design of ``spec.target``: bounds and automatic shaping, coarse to fine.

    The registered entry point (:mod:`robustdesign.design.method`).  C2 with
    ``start_lead`` starts from ``partner.loop`` (the C1 design's).  With
    ``spec.box`` the shaper also watches the loops of :func:`box_family`.  A
    :class:`.family.QFTFamilyDesign` spec designs on a family of any plant
    (:func:`.family.design_qft_family`).
    """
    if isinstance(spec, QFTFamilyDesign):
        return design_qft_family(family, spec)
    import time

    from ...benchmark import load_benchmark

    bench = bench if bench is not None else load_benchmark()
    req = bench.requirements
    if spec.start_lead is not None:
        if partner is None or getattr(partner, "loop", None) is None:
            raise ValueError("qft: start_lead needs the C1 QFT design as partner")
        loop = partner.loop.add_lead(*spec.start_lead)
    elif spec.start == "arm":
        loop = arm_mode_loop(bench.h, family[NOMINAL])
    else:
        loop = initial_loop(bench.h)
    ubox = None if spec.box is None else spec.box.resolve(bench)
    stages = [(np.array(spec.omega_coarse), spec.max_evals, ()),
              (np.array(spec.omega), spec.max_evals // 2, ())]
    rounds, t_bounds, t_shape, k = [], 0.0, 0.0, 0
    while k < len(stages):
        omega, evals, extra = stages[k]
        t0 = time.perf_counter()
        fam, bounds = qft_problem(family, spec, bench, omega, extra=extra)
        t_bounds += time.perf_counter() - t0
        watched = fam if ubox is None else PlantFamily(
            list(fam) + list(box_family(ubox, spec.box_samples, extra)))
        res = automatic_loop_shaping(loop, bounds, watched,
                         checks=[(req.gain_factor, bench.control.delay_samples),
                                 (1.0, req.delay_test_samples)],
                         decay_rate=spec.decay_rate, max_evals=evals,
                         name=f"QFT {spec.target}")
        t_shape += res.info["shaper time [s]"]
        loop = res.loop
        if progress:
            progress(f"qft {spec.target}: {len(omega)} frequencies, {len(extra)} searched box "
                     f"points, worst bound margin {res.shape.worst_margin:.3g} dB")
        k += 1
        if k == len(stages) and ubox is not None and len(rounds) < spec.box.rounds:
            worst = _box_search(res.controller, ubox, spec, bench.h)
            rounds.append((res.controller, worst))
            if progress:
                progress(f"qft {spec.target}: box round {len(rounds)}: worst radius "
                         f"{worst.value:.6f} at {worst.k1:.4g} Nm/rad")
            if worst.value > _box_target(spec, bench.h):
                stages.append((np.array(spec.omega), spec.max_evals // 2,
                               tuple(extra) + (worst.point,)))
    if progress:
        progress(f"qft {spec.target}: bounds computed in {t_bounds:.1f} s, shaper (all "
                 f"stages) {t_shape:.1f} s")
    info = dict(res.info)
    if rounds:
        info["box rounds"] = len(rounds)
        info["box worst radius per round"] = tuple(round(float(w.value), 7)
                                                   for _, w in rounds)
        info["box points added"] = len(stages[-1][2])
    return replace(res, info=info, box_rounds=tuple(rounds),
                   designed_for=tuple(m.name for m in target_members(fam, spec.target)))


def _box_target(spec: QFTDesign, h: float) -> float:
    """The radius the box's watched loops are held to: ``exp(-rate h)``, ``rate`` the
    spec's decay rate of the set ``"<box> box"``, or the requirement's radius when the
    decay rates do not name the box."""
    rate = spec.decay_rate
    key = f"{spec.box.name} box"
    if isinstance(rate, dict) and key not in rate:
        return float(spec.box.radius)
    return math.exp(-(float(rate[key]) if isinstance(rate, dict) else float(rate)) * h)


def _box_search(ctrl, box: UncertaintyBox, spec: QFTDesign, h: float):
    """The worst closed-loop radius over the box found by
    :func:`~robustdesign.analysis.robust.robust_stability` (its corners and
    ``spec.box_search`` Sobol' points, seed 0, then local search), a
    :class:`~robustdesign.analysis.robust.WorstCase`."""
    from ...analysis.robust import robust_stability

    return robust_stability(ctrl, box, samples=spec.box.samples, seed=0, margins=False,
                            certify=False, upper=False).worst["radius"]


def _quick() -> QFTDesign:
    return QFTDesign("C1", decay_rate=1.5, max_evals=120,
                     omega_coarse=(1.0, 10.0, 30.0, 100.0, 300.0, 1000.0),
                     omega=(1.0, 4.0, 10.0, 20.0, 30.0, 60.0, 100.0, 300.0, 1000.0))


METHOD = Method("qft", "quantitative feedback theory: templates, bounds, automatic Nichols "
                "loop shaping", (QFTDesign, QFTFamilyDesign), design_qft,
                lambda: shipped_specs("qft"), _quick,
                Reproducibility(freqresp_rtol=None, cost_rtol=1e-2, chaotic=(
                    "the automatic loop shaping (CMA-ES, then SLSQP) follows another path "
                    "once a last digit differs, to another loop meeting the same bounds")))
