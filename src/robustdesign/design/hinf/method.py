"""The registered method ``hinf``: its spec, the box rounds, the shipped designs' weights.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from ..box import BoxDesignError, BoxRequirement, BoxRound, as_requirement, design_for_box
from ..method import BOX_RADIUS, Method, promised_members, target_members
from ..reproduce import Reproducibility
from ..shipped import shipped_specs, shipped_value
from ..weights import WeightError
from .mixsyn import HinfResult, MixedSensitivitySpec, hinf_mixsyn
from .synthesis import HinfError

__all__ = ["BoxRound", "HinfDesign", "design_hinf", "WEIGHT_PARAMETERS", "weights_from",
           "METHOD"]


@dataclass(frozen=True)
class HinfDesign:
    """Spec of the registered method ``hinf``.

    Attributes
    ----------
    target : {"C1", "C2"}
    member : str
        The design member (the synthesis is single-model).
    weights : MixedSensitivitySpec
    reduce : bool
        Reduce to the lowest order that meets every requirement on the
        evaluator and keeps the worst Ms within 10 %
        (:func:`robustdesign.design.reduction.reduce_to_requirements`).
    box : BoxRequirement, str, box or None
        The uncertainty box the controller must hold on, and how
        (:class:`~robustdesign.design.box.BoxRequirement`): see
        :func:`design_hinf`.  A name (``"M1"``, ``"M2"``) or a box object is
        made a requirement with the three ``box_*`` fields below.
    box_radius, box_samples, box_rounds : float, int, int
        Deprecated spellings of the requirement's ``radius``, ``samples`` and
        ``rounds`` (read only when ``box`` is not a :class:`BoxRequirement`).
    cost_slack : float or None
        With a number, a reduced order must also keep the target's share of
        the benchmark cost (``V_nom`` for C1, ``beta_1 V1 + beta_2 V2`` for
        C2: ``design.reduction.cost_acceptance``) within ``cost_slack`` of the full order's:
        the reduction may not give more than that of the cost away.  None:
        the lowest order that keeps every other promise.
    """

    target: str
    member: str
    weights: MixedSensitivitySpec
    reduce: bool = True
    box: BoxRequirement | str | None = None
    box_radius: float = BOX_RADIUS
    box_samples: int = 256
    box_rounds: int = 4
    cost_slack: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "box", as_requirement(self.box, self.box_radius,
                                                       self.box_samples, self.box_rounds))


def design_hinf(family, spec: HinfDesign, *, partner=None, bench=None,
                progress=None) -> HinfResult:
    """Mixed-sensitivity design of ``spec.target`` on ``family[spec.member]``.

    The registered entry point (:mod:`robustdesign.design.method`).  The
    loop is promised stable on the design member, and with ``reduce`` on
    every member of the target's set.  With ``spec.box``, the controller
    must also hold on that uncertainty box: :func:`_design_for_box`.
    """
    from ..reduction import reduce_to_requirements

    member = family[spec.member]

    def make(order=None):
        return hinf_mixsyn(member, spec.weights, order=order, name=f"hinf {spec.target}")

    if spec.box is not None:
        res = _design_for_box(make, family, spec, partner, bench, progress)
        members = tuple(m.name for m in target_members(family, spec.target))
    elif spec.reduce:
        res = reduce_to_requirements(make, family, spec.target, partner, bench, progress,
                                     cost_slack=spec.cost_slack)
        members = tuple(m.name for m in target_members(family, spec.target))
    else:
        res, members = make(), promised_members(family, member)
    return replace(res, designed_for=members)


def _design_for_box(make, family, spec: HinfDesign, partner, bench, progress) -> HinfResult:
    """The lowest order that meets every requirement and holds on ``spec.box``.

    :func:`robustdesign.design.box.design_for_box` with this acceptance: on
    the benchmark's family, every requirement met on the evaluator (as
    :func:`reduce_to_requirements`; with ``spec.cost_slack`` the cost within
    that of the full order's, :func:`robustdesign.design.reduction.cost_acceptance`);
    on a family of one's own plant, the loops of the family stable (the
    reduction's own test).  Deterministic: fixed seeds, no clock.  Raises
    :class:`HinfError` when no order holds after the requirement's rounds.
    """
    from ...benchmark import load_benchmark
    from ...evaluation import Evaluator
    from ..reduction import cost_acceptance

    req = spec.box
    members = target_members(family, spec.target)
    full = make(None)
    if any(m.set == "own" for m in family):
        accept = (lambda ctrl: True)
    else:
        bench = bench if bench is not None else load_benchmark()
        chosen = {} if partner is None else {"C1": partner.controller}
        accept = cost_acceptance(Evaluator(bench, keep_signals=False), spec.target,
                                 full.controller, chosen, spec.cost_slack)
    if progress:
        progress(str(full))
    try:
        res, rounds = design_for_box(make, full, members, req, accept, reduce=spec.reduce,
                                     bench=bench, progress=progress, label=spec.target,
                                     remedy="change the weights")
    except BoxDesignError as exc:
        raise HinfError(str(exc)) from None
    return replace(res, box_rounds=rounds, box_target=float(req.radius))


#: The numbers :func:`weights_from` builds a :class:`MixedSensitivitySpec` from
#: (the coordinates of the weight search of ``designs/hinf_weights.py``).
WEIGHT_PARAMETERS = ("kp", "zero", "pole", "wu_dc", "wu_wc", "wu_hf", "shift", "stiffness_radius",
                     "wn", "wt_dc", "wt_wc", "wt_hf", "wv", "wk")


def weights_from(params: dict, integral_gap: float) -> MixedSensitivitySpec:
    """The weights of the shipped designs from their fourteen numbers.

    ``Wp = kp (s + zero)/(s + pole)`` on the tool position (a lag when
    ``zero > pole``: low-frequency gain ``kp zero / pole`` against the motor
    torque's steps); ``Wu = high_pass(wu_dc, wu_wc, wu_hf)`` on the torque
    (:func:`robustdesign.design.weights.high_pass`, S&P 2005 eq. 2.105
    inverted); the noise ``Wn = wn`` and the motor-angle weight
    ``Wt = high_pass(wt_dc, wt_wc, wt_hf) / wn`` (with the noise input it
    weighs T, S&P 2005 eq. 7.33); the tool torque and the spring channels'
    inputs through ``wv s/(s + 2 + shift)`` and ``wk s/(s + 2 + shift)``
    (:class:`MixedSensitivitySpec`'s default high-pass, scaled: how much the
    barely controllable tool torque and the stiffness channels count
    against the tool-position performance); the prescribed degree of
    stability ``shift``, the k1 channel ``stiffness_radius``, and
    ``integral = shift + integral_gap`` (WI only re-parametrizes the
    controller, ``C = -WI K0``, so the gap changes nothing but must not be 0).

    Examples
    --------
    >>> import control
    >>> p = dict(kp=2.0, zero=30.0, pole=3.0, wu_dc=0.1, wu_wc=50.0, wu_hf=5.0, shift=1.5,
    ...          stiffness_radius=40.0, wn=1e-4, wt_dc=0.1, wt_wc=60.0, wt_hf=50.0, wv=0.5, wk=2.0)
    >>> w = weights_from(p, 1.0)
    >>> float(control.dcgain(w.Wp)), w.integral, round(float(control.dcgain(w.Wt)), 6)
    (20.0, 2.5, 1000.0)
    >>> round(float(abs(control.evalfr(w.Wv, 1e6j))), 4), round(float(abs(control.evalfr(w.Wk, 1e6j))), 4)
    (0.5, 2.0)
    """
    import control
    from control import series

    from ..weights import constant, high_pass

    missing = [k for k in WEIGHT_PARAMETERS if k not in params]
    if missing:
        raise WeightError(f"weights_from needs {', '.join(missing)}")
    p = {k: float(params[k]) for k in WEIGHT_PARAMETERS}
    s = p["shift"]
    hp = control.ss(control.tf([1.0, 0.0], [1.0, 2.0 + s]))
    return MixedSensitivitySpec(
        Wp=control.ss(control.tf([p["kp"], p["kp"] * p["zero"]], [1.0, p["pole"]])),
        Wu=high_pass(p["wu_dc"], p["wu_wc"], p["wu_hf"]), integral=s + float(integral_gap),
        shift=s, stiffness_radius=p["stiffness_radius"], Wn=p["wn"], Wv=hp * p["wv"],
        Wk=hp * p["wk"],
        Wt=series(constant(1 / p["wn"]), high_pass(p["wt_dc"], p["wt_wc"], p["wt_hf"])))


def __getattr__(name):
    if name == "BOX_PARAMS":            # deprecated: the numbers live in designs/specs/hinf.py
        import warnings

        warnings.warn("hinf.BOX_PARAMS is deprecated: shipped_value('hinf', 'PARAMS') "
                      "(designs/specs/hinf.py)", DeprecationWarning, stacklevel=2)
        return shipped_value("hinf", "PARAMS")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


METHOD = Method("hinf", "mixed-sensitivity H-infinity (SB10AD in the w-plane), reduced order",
                HinfDesign, design_hinf, lambda: shipped_specs("hinf"),
                lambda: replace(shipped_specs("hinf")["C1"], reduce=False),
                Reproducibility(freqresp_rtol=1e-4))
