"""Nichols loop shaping of the nominal open loop against QFT bounds.

The controller is a :class:`~robustdesign.design.qft.loop.LoopController`
(normalized s-plane factors, Tustin-discretized; its discrete response is
exact, see :mod:`robustdesign.design.qft.loop`).

:func:`automatic_loop_shaping` is the automatic shaper: it minimizes the *cost of
feedback* (Horowitz 1993, *Quantitative Feedback Design Theory*, ch. 1),
measured here as the noise amplification of the nominal loop, the discrete
H2 norm ``||C / (1 + L0)||_2`` (torque rms per rad rms of white measurement
noise, Parseval on a uniform grid to the Nyquist frequency), subject to
``L0`` meeting every bound at every design frequency (worst spec margin
``>= margin_db``) and to every family member's sampled closed loop being
stable with a decay rate of at least ``decay_rate`` (1/s).  It runs SLSQP
(Kraft 1988) from the given controller with fixed settings: deterministic.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from ...sampled import closed_loop_matrices
from ...analysis.family import PlantFamily
from ...controller import DiscreteController
from ..result import Check, DesignBound, DesignResult, Verification, stability_checks
from .bounds import BoundSet
from .loop import LoopController

__all__ = ["LoopController", "LoopShape", "QFTResult", "automatic_loop_shaping",
           "loop_against_bounds"]


# -- the loop against the bounds ----------------------------------------------
@dataclass(frozen=True, eq=False)
class LoopShape:
    """A controller's nominal loop against a set of bounds (what the Nichols plot draws).

    Attributes
    ----------
    loop : LoopController
    bounds : BoundSet
    L0 : ndarray of complex
        Nominal open loop at the design frequencies.
    margins : ndarray, shape (n_bounds, n_freq)
        Worst spec margin (dB) of each bound at each frequency (``>= 0``: met).
    omega_dense, L0_dense : ndarray
        The loop on a dense grid (for the Nichols curve).
    noise_gain : float
        ``||C / (1 + L0)||_2``, Nm rms per rad rms of white measurement noise.
    hf_gain : float
        ``max |C|`` above the highest design frequency (Nm/rad).

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.qft import Templates, compute_bounds, RobustStability
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> bs = compute_bounds([RobustStability(1.5)], Templates.from_family(fam, [10.0, 100.0]))
    >>> ls = loop_against_bounds(LoopController(300.0, 0.0005, zeros=((5.0,),)), bs, fam[0])
    >>> ls.met, [(name, w) for name, w, _ in ls.violations()]  # |L| near 1 at -180 deg
    (False, [('|T| <= mu', 100.0)])
    >>> ph, db, pk, dbk = ls.nichols()
    >>> bool(-360 <= ph[0] < 0), pk.shape
    (True, (2,))
    """

    loop: LoopController
    bounds: BoundSet
    L0: np.ndarray
    margins: np.ndarray
    omega_dense: np.ndarray
    L0_dense: np.ndarray
    noise_gain: float
    hf_gain: float

    def nichols(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(phase, dB)`` of the dense loop (phase unwrapped, starting in [-360, 0)) and
        of the design points (each wrapped into [-360, 0), the bounds' phase range)."""
        ph = np.degrees(np.unwrap(np.angle(self.L0_dense)))
        ph += 360.0 * (-np.floor(ph[0] / 360.0) - 1)
        pk = np.degrees(np.angle(self.L0)) % -360.0
        return ph, 20 * np.log10(np.abs(self.L0_dense)), pk, 20 * np.log10(np.abs(self.L0))

    @property
    def met(self) -> bool:
        """Every bound met at every design frequency."""
        return bool(np.all(self.margins >= 0))

    @property
    def worst_margin(self) -> float:
        """Smallest spec margin (dB) over every bound and design frequency."""
        return float(self.margins.min())

    def violations(self) -> list[tuple[str, float, float]]:
        """``(spec name, omega, margin dB)`` of every violated bound."""
        return [(self.bounds.bounds[i].spec.name, float(self.bounds.omega[k]),
                 float(self.margins[i, k])) for i, k in zip(*np.nonzero(self.margins < 0))]


def _nominal_p0(bounds: BoundSet) -> np.ndarray:
    return bounds.bounds[0].templates.p0


def _noise_grid(h: float, n: int = 2048) -> np.ndarray:
    """Midpoint grid on (0, pi/h): the Parseval sum for the H2 norm."""
    return (np.arange(n) + 0.5) * (math.pi / h) / n


def loop_against_bounds(loop: LoopController, bounds: BoundSet, nominal) -> LoopShape:
    """Evaluate ``loop`` against ``bounds``; ``nominal`` is the nominal FamilyMember.

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.qft import Templates, compute_bounds, RobustStability
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> t = Templates.from_family(fam, [10.0, 100.0])
    >>> c = LoopController(100.0, 0.0005, zeros=((5.0,), (60.0,)), poles=((2000.0,),))
    >>> ls = loop_against_bounds(c, compute_bounds([RobustStability(1.5)], t), fam[0])
    >>> ls.margins.shape, round(ls.noise_gain)
    ((1, 2), 546)
    """
    omega = bounds.omega
    L0 = loop.freqresp(omega) * _nominal_p0(bounds)
    wn = _noise_grid(loop.h)
    Cn = loop.freqresp(wn)
    Ln = Cn * nominal.freqresp(wn)
    noise = float(np.sqrt(np.mean(np.abs(Cn / (1 + Ln)) ** 2)))
    dense = np.logspace(np.log10(omega[0]) - 0.5, np.log10(0.999 * math.pi / loop.h), 600)
    Ld = loop.freqresp(dense) * nominal.freqresp(dense)
    hf = float(np.abs(Cn[wn > omega[-1]]).max()) if np.any(wn > omega[-1]) else float("nan")
    return LoopShape(loop, bounds, L0, bounds.margins(L0), dense, Ld, noise, hf)


# -- stability of the family ----------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Loops:
    """ZOH models of the loops whose closed-loop poles the shaper watches.

    The closed-loop matrices are those of
    :func:`robustdesign.sampled.closed_loop_matrix` (state
    ``[x; s; xc]``), built for all loops of one delay at once so that one
    batched eigenvalue call serves them (tested against that function).
    """

    groups: tuple  # per delay: (delay, Ad (k,n,n), Bd (k,n,1), Cy (k,1,n), gain (k,), index (k,))
    labels: tuple
    own: np.ndarray  # True for the family's own loops (gain 1, own delay)
    sets: tuple  # model set of each loop

    def decay(self, rate) -> np.ndarray:
        """Required decay rate per loop from a number or a dict by model set."""
        if isinstance(rate, dict):
            return np.array([float(rate.get(s, 0.0)) for s in self.sets])
        return np.full(len(self.sets), float(rate))

    @classmethod
    def of(cls, family: PlantFamily, checks=()):
        rows, labels, own, sets = [], [], [], []
        for m in family:
            Ad, Bd, Cy = m.zoh()
            rows.append((Ad, Bd, Cy, 1.0, m.delay))
            labels.append(m.name)
            own.append(True)
            sets.append(m.set)
            for gain, delay in checks if m.model == "nom" else ():
                rows.append((Ad, Bd, Cy, float(gain), int(delay)))
                labels.append(f"{m.name} gain {gain:g} delay {delay}")
                own.append(False)
                sets.append(m.set)
        groups = []
        for d in sorted({r[4] for r in rows}):
            idx = np.array([i for i, r in enumerate(rows) if r[4] == d])
            groups.append((d, *(np.array([rows[i][j] for i in idx]) for j in range(4)), idx))
        return cls(tuple(groups), tuple(labels), np.array(own), tuple(sets))

    def radius(self, ctrl: DiscreteController) -> np.ndarray:
        """Closed-loop spectral radius of every watched loop."""
        out = np.empty(self.own.size)
        for d, Ad, Bd, Cy, g, idx in self.groups:
            out[idx] = np.abs(np.linalg.eigvals(
                closed_loop_matrices(Ad, Bd, Cy, ctrl, g, d))).max(-1)
        return out


# -- the result ----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class QFTResult(DesignResult):
    """A QFT design: the controller, its factors, and the loop against the bounds.

    Attributes
    ----------
    loop : LoopController
    shape : LoopShape
        The designed nominal loop against the bounds (``.margins``, ``.met``).
    initial : LoopShape
        The starting loop of the automatic shaper.
    radius : ndarray
        Closed-loop spectral radius of every watched loop (family, checks).
    radius_labels : tuple of str
    box_rounds : tuple of (DiscreteController, WorstCase)
        With a box: each adversarial round's searched controller and the worst
        radius point the search found for it (:func:`.design.design_qft`).

    Examples
    --------
    See :func:`automatic_loop_shaping`, which returns one; ``.templates`` and ``.bounds``
    are those of ``.shape``, ``.table()`` prints the design, the factors and
    the margin of every bound at every design frequency.
    """

    loop: LoopController | None = None
    shape: LoopShape | None = None
    initial: LoopShape | None = None
    radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    radius_labels: tuple = ()
    box_rounds: tuple = ()

    @property
    def templates(self):
        """The templates of the first bound (the family's)."""
        return self.shape.bounds.bounds[0].templates

    @property
    def bounds(self) -> BoundSet:
        """The bounds the loop was shaped against."""
        return self.shape.bounds

    @property
    def bound(self) -> DesignBound:
        """The worst spec margin of the nominal loop over every bound and design frequency."""
        return DesignBound("worst bound margin [dB]", float(self.shape.worst_margin),
                     "the distance of the nominal loop L0 from every QFT bound on the "
                     "Nichols chart, at every design frequency", upper=False)

    def verify(self, family) -> Verification:
        """The bounds re-checked with the *discrete* controller's own response
        (``DiscreteController.freqresp``, not the factors' s-plane formula) times
        the nominal plant at every design frequency, against the claimed worst
        margin (within 1e-6 dB) and 0 dB; the loops stable on ``designed_for``.
        """
        bs = self.bounds
        L0 = self.controller.freqresp(bs.omega) * _nominal_p0(bs)
        worst = float(bs.margins(L0).min())
        checks = [Check("worst bound margin with the discrete controller [dB]", worst,
                        self.shape.worst_margin, abs(worst - self.shape.worst_margin) <= 1e-6),
                  Check("every bound met [dB]", worst, 0.0, worst >= 0.0)]
        checks += stability_checks(self.controller, family, self.designed_for)
        return Verification(self.method, tuple(checks))

    def plot(self, fig=None):
        """Nominal loop against the bounds (:func:`robustdesign.plotting.qft.plot_qft_nichols`)."""
        from ...plotting.qft import plot_qft_nichols

        return plot_qft_nichols(self, fig=fig)

    def table(self, bounds: bool = False) -> str:
        """Figures of the design and its factors; with ``bounds`` also every bound's
        margin at every design frequency."""
        parts = [super().table(), str(self.loop)]
        return "\n".join(parts + ([self.bounds.table(self.shape.L0)] if bounds else []))


#: Merit offset of infeasible points (above any log noise cost).
_INFEASIBLE = 1e3


class _Problem:
    """Cost, constraints and penalty of the automatic shaper on the parameter vector."""

    def __init__(self, initial, bounds, nominal, watched, decay_rate, margin_db):
        self.initial, self.bounds, self.watched, self.nominal = initial, bounds, watched, nominal
        self.decay = watched.decay(decay_rate)  # per watched loop (1/s)
        self.margin_db = margin_db
        self.slack = 0.0  # what the search asks beyond the requirement
        self.p0, self.wn = _nominal_p0(bounds), _noise_grid(initial.h)
        self.Pn = nominal.freqresp(self.wn)

    def cost(self, x) -> float:
        """``log ||C / (1 + L0)||_2^2`` (Parseval on the midpoint grid)."""
        Cn = self.initial.from_parameters(x).freqresp(self.wn)
        return math.log(np.mean(np.abs(Cn / (1 + Cn * self.Pn)) ** 2))

    def margins(self, x) -> np.ndarray:
        """Worst spec margin minus the required one (dB), per bound and frequency."""
        L0 = self.initial.from_parameters(x).freqresp(self.bounds.omega) * self.p0
        return self.bounds.margins(L0).ravel() - self.margin_db

    def stability(self, x) -> np.ndarray:
        """Decay slack of the family's loops and stability slack of all, in 1/s."""
        r = self.watched.radius(self.initial.from_parameters(x).to_controller(fast=True))
        rate = -np.log(r) / self.initial.h
        own = self.watched.own
        return np.array([(rate[own] - self.decay[own]).min(), rate.min() - 2e-3])

    def penalty(self, x) -> float:
        """Squared constraint violation (dB^2, (1/s)^2)."""
        v = np.concatenate([self.margins(x), self.stability(x)])
        return float(np.sum(np.minimum(v, 0.0) ** 2))

    def merit(self, x) -> float:
        """Lexicographic: any infeasible point ranks after every feasible one."""
        p = self.penalty(x)
        return self.cost(x) if p == 0.0 else _INFEASIBLE + p


def automatic_loop_shaping(initial: LoopController, bounds: BoundSet, family: PlantFamily,
               nominal=None, checks=(), decay_rate: float = 0.0, margin_db: float = 0.0,
               slack_db: float = 0.2, min_damping: float = 0.15, max_evals: int = 3000,
               seed: int = 1, sigma0: float = 0.05, name: str = "QFT controller") -> QFTResult:
    """Automatic loop shaping: least noise amplification meeting every bound.

    A seeded CMA-ES search (Hansen 2016, arXiv:1604.00772) on the log10
    parameters minimizes the lexicographic merit "squared constraint
    violation if any, else ``log ||C/(1+L0)||_2^2``" (every infeasible point
    ranks after every feasible one); SLSQP (Kraft 1988) then polishes the best
    point with the constraints as such, and the polished point is kept only
    if it meets them and costs less.
    Both are deterministic for a given ``seed``.

    Parameters
    ----------
    initial : LoopController
        Structure and starting point; every gain, frequency and damping is free
        (within two decades of its start).
    bounds : BoundSet
        The bounds the nominal loop must meet at every design frequency.
    family : PlantFamily
        Members whose closed loops must be stable (decay ``>= decay_rate``).
    nominal : FamilyMember, optional
        The nominal plant (default: the member named like the templates' nominal).
    checks : iterable of (gain, delay)
        Extra loops of the nominal model's members that must be stable (the
        benchmark's loop-gain and delay tests).
    decay_rate : float or dict
        Least decay rate (1/s) of every family member's closed-loop poles,
        ``|p| <= exp(-decay_rate h)``; a dict gives one per model set
        (``{"nom": 1.0, "M1": 1.0, "M2": 0.3}``, missing sets: 0).
    margin_db : float
        Required worst spec margin (dB) at every bound and frequency.
    slack_db : float
        The search asks for ``margin_db + slack_db`` (dB) and a decay rate
        ``decay_rate + slack_db`` (1/s) so that its (penalized) optimum still
        meets ``margin_db`` and ``decay_rate``.
    min_damping : float
        Least damping of the controller's complex poles and zeros (a lightly
        damped controller pole that the loop barely moves is a slow closed-loop
        pole, which no bound at the design frequencies sees).
    max_evals : int
        CMA-ES budget of candidate evaluations.
    seed, sigma0 : int, float
        CMA-ES seed and initial step (decades).
    name : str
        Name of the discrete controller.

    Returns
    -------
    QFTResult
        ``info`` has the noise gain, high-frequency gain, worst bound margin,
        decay rate, evaluations and the shaper's wall time.

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.qft import Templates, compute_bounds, RobustStability
    >>> fam = PlantFamily.from_benchmark(sets=("nom",)).select(segment=0)
    >>> t = Templates.from_family(fam, [30.0, 300.0])
    >>> c0 = LoopController(100.0, 0.0005, zeros=((3.0,), (30.0,)), poles=((1000.0,),))
    >>> r = automatic_loop_shaping(c0, compute_bounds([RobustStability(1.6)], t), fam, max_evals=60)
    >>> r.shape.met, r.info["noise gain [Nm/rad]"] < r.initial.noise_gain
    (True, True)
    >>> print(r.table().splitlines()[0])
    qft design: QFT controller (order 2)
    """
    import cma

    t0 = time.perf_counter()
    tpl = bounds.bounds[0].templates
    nominal = family[tpl.names[tpl.nominal]] if nominal is None else nominal
    watched = _Loops.of(family, checks)
    rates = ({k: v + slack_db for k, v in decay_rate.items()} if isinstance(decay_rate, dict)
             else decay_rate + slack_db)
    prob = _Problem(initial, bounds, nominal, watched, rates, margin_db + slack_db)
    prob.slack = slack_db
    x0 = initial.parameters()
    lo, hi = x0 - 2.0, x0 + 2.0
    damp = initial.damping_mask()
    lo[damp] = np.maximum(lo[damp], math.log10(min_damping))
    hi[damp] = np.minimum(hi[damp], math.log10(2.0))
    x0 = np.clip(x0, lo, hi)
    es = cma.CMAEvolutionStrategy(x0.tolist(), sigma0, {
        "seed": seed, "bounds": [lo.tolist(), hi.tolist()], "verbose": -9,
        "maxfevals": max_evals})
    best_x, best_f = x0, prob.merit(x0)
    while not es.stop():
        X = es.ask()
        f = [prob.merit(np.asarray(x)) for x in X]
        es.tell(X, f)
        i = int(np.argmin(f))
        if f[i] < best_f:
            best_x, best_f = np.asarray(X[i]), f[i]
    x = _polish(prob, best_x, lo, hi)
    return _result(prob, initial, x, es.result.evaluations, name, time.perf_counter() - t0)


def _polish(prob: _Problem, x, lo, hi) -> np.ndarray:
    """SLSQP from ``x`` with the constraints as such; ``x`` back if that fails them."""
    cons = [{"type": "ineq", "fun": prob.margins}, {"type": "ineq", "fun": prob.stability}]
    with np.errstate(all="ignore"):
        res = scipy.optimize.minimize(prob.cost, x, method="SLSQP", constraints=cons,
                                      bounds=list(zip(lo, hi)),
                                      options={"maxiter": 100, "ftol": 1e-10})
    ok = (np.all(np.isfinite(res.x)) and prob.penalty(res.x) == 0.0
          and prob.cost(res.x) <= prob.cost(x))
    return np.asarray(res.x) if ok else x


def _result(prob: _Problem, initial, x, evaluations, name, seconds) -> QFTResult:
    final = initial.from_parameters(x)
    ctrl = final.to_controller(name)
    shape = loop_against_bounds(final, prob.bounds, prob.nominal)
    radius = prob.watched.radius(ctrl)
    info = {"noise gain [Nm/rad]": shape.noise_gain, "HF gain [Nm/rad]": shape.hf_gain,
            "worst bound margin [dB]": shape.worst_margin, "bounds met": shape.met,
            "decay rate [1/s]": float(-math.log(radius[prob.watched.own].max()) / initial.h),
            "decay rate above required [1/s]": float(prob.stability(x)[0] + prob.slack),
            "checks stable": bool(radius.max() < 1), "evaluations": int(evaluations),
            "shaper time [s]": seconds}
    return QFTResult("qft", ctrl, info, final, shape,
                     loop_against_bounds(initial, prob.bounds, prob.nominal), radius,
                     prob.watched.labels)
