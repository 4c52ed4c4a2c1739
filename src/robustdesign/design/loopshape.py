"""Glover-McFarlane H-infinity loop shaping (normalized coprime factor design).

The two steps of McFarlane & Glover (1990), as in Skogestad & Postlethwaite,
*Multivariable Feedback Control* (2nd ed. 2005), section 9.4::

          +------+   +-----+   +------+
    e --->|  W1  |-->| K_oo|<--|  W2  |<--- (the shaped plant Gs = W2 G W1)
          +------+   +-----+   +------+
    1. shape the loop:  Gs = W2 G W1 (W1: integral action, a lead; W2 = 1 here)
    2. robustly stabilize Gs against normalized coprime factor perturbations:
       K_oo from two Riccati equations (:func:`ncfsyn`), C = W1 K_oo W2

``ncfsyn`` implements S&P eq. (9.66)-(9.70) (the general, D != 0 form; in the
book the controller is for positive feedback, ``u = K_oo y``):

* (9.66)  gamma_min = (1 + rho(X Z))^(1/2),  epsilon_max = 1 / gamma_min
* (9.67)  Z: (A - B S^-1 D' C) Z + Z (A - B S^-1 D' C)' - Z C' R^-1 C Z + B S^-1 B' = 0
* (9.68)  X: (A - B S^-1 D' C)' X + X (A - B S^-1 D' C) - X B S^-1 B' X + C' R^-1 C = 0
* (9.69)-(9.70)  with F = -S^-1 (D' C + B' X), L = (1 - gamma^2) I + X Z:
  K_oo = [A + B F + gamma^2 L'^-1 Z C' (C + D F) | gamma^2 L'^-1 Z C' ; B' X | -D']

with ``R = I + D D'``, ``S = I + D' D``.  The achieved robustness is the
coprime factor stability margin ``b(Gs, K_oo) = 1 / ||[I; K_oo] (I - Gs K_oo)^-1
[I, Gs]||_oo`` (S&P eq. 9.64 with 9.65), which equals ``1 / gamma``.

Sampled design through the bilinear transform.  The benchmark's plant is the
ZOH model with the one-sample measurement delay (``FamilyMember.discrete``).
It is mapped *exactly* to the w-plane by ``w = (2/h)(z - 1)/(z + 1)``
(:func:`robustdesign.analysis.convert.d2c`, Tustin), the synthesis runs there
on continuous formulas, and the controller comes back by the inverse map
(``convert.c2d``, Tustin).  The bilinear map sends the unit circle onto the
imaginary axis, so the H-infinity norms and the coprime margin of the sampled
loop are those of the w-plane loop with no approximation: the delay and the
hold are in the model as they are, none of a Pade approximation's error.  The
shaping filters act at warped frequencies ``(2/h) tan(omega h / 2)``, within
1 % of ``omega`` below 350 rad/s.

Prescribed degree of stability.  A lightly damped zero of the plant (the arm's
modes with the motor locked, 18-33 rad/s over the gear's slopes) attracts a
lightly damped pole of K_oo; when the gear slope moves the zero, the loop
turns unstable.  With ``shift = sigma > 0`` the synthesis is run on
``Gs(s - sigma)`` and the controller shifted back, ``K_oo(s + sigma)``: every
closed-loop pole of the design model then has ``Re < -sigma`` (Anderson &
Moore, *Optimal Control: Linear Quadratic Methods*, 1990, section 3.5), the
zeros cannot be cancelled, and the design holds over the family.  The margin
``epsilon`` is the coprime margin of the shifted loop; the unshifted loop's
margin is reported beside it.

Designing for an uncertainty box.  The synthesis is single-model: the family
enters through the design member, the shaping weights and the choice of the
order.  With ``LoopShapeDesign.box`` set (C2: "M2", which contains M1), the
order is chosen as the lowest whose controller, besides meeting every
requirement on the evaluator, keeps the closed-loop spectral radius over the
box (every gear slope; the nominal point, the 2^12 corners, seeded Sobol'
samples and a local search: :func:`robustdesign.analysis.robust.robust_stability`)
at most the requirement's radius (a :class:`~robustdesign.design.box.BoxRequirement`).
Its own way, not the shared scenario loop of :mod:`robustdesign.design.box`:
the box search itself is the acceptance of every candidate order (cheap at
loop shaping's low orders), so no scenario set is left to grow.  The worst
point found is kept with the result and re-checked by :meth:`LoopShapeResult.verify` on its members' closed-loop poles
(an independent path: ``Plant.linear`` and ``FamilyMember``).  The box's
critical models are the stiff-gear corners with soft dampers: a heavy arm
(the branch between the arm's first resonance and the antiresonance above
it, near 72 rad/s) and a light arm (near 49 rad/s); the shipped weights
(``designs/specs/loopshape.py``) balance the two.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg

from ..analysis.convert import balanced_truncation, c2d, d2c
from ..analysis.family import FamilyMember, worst_radius
from ..controller import DiscreteController
from .box import BoxDesignError, BoxRequirement, as_requirement
from .shipped import shipped_specs
from .method import Method, promised_members, target_members
from .result import (Check, DesignBound, DesignResult, Verification, reduction_check,
                     stability_checks)
from .weights import check_weight

__all__ = ["NCFSynthesis", "ncfsyn", "coprime_margin", "LoopShapeResult", "glover_mcfarlane",
           "plant_w_plane", "LoopShapeDesign", "design_loopshape", "METHOD"]


@dataclass(frozen=True, eq=False)
class NCFSynthesis:
    """Result of :func:`ncfsyn`.

    Attributes
    ----------
    controller : control.StateSpace
        K_oo for positive feedback ``u = K_oo y`` (S&P convention).
    gamma_min, gamma : float
        The optimal ``||[I; K](I - G K)^-1 [I, G]||_oo`` and the bound the
        (central) controller is built for.
    X, Z : ndarray
        Stabilizing solutions of S&P eq. (9.68) and (9.67).
    achieved : float
        The controller's coprime margin :func:`coprime_margin` (>= 1 / gamma).
    """

    controller: object
    gamma_min: float
    gamma: float
    X: np.ndarray
    Z: np.ndarray
    achieved: float

    @property
    def epsilon_max(self) -> float:
        """The largest achievable coprime margin ``1 / gamma_min``."""
        return 1.0 / self.gamma_min

    @property
    def epsilon(self) -> float:
        """The coprime margin the controller achieves (>= ``1 / gamma``)."""
        return self.achieved


def _matrices(G):
    return [np.atleast_2d(np.asarray(M, dtype=float)) for M in (G.A, G.B, G.C, G.D)]


def ncfsyn(G, factor: float = 1.1) -> NCFSynthesis:
    """Normalized-coprime-factor robust stabilization of a continuous plant.

    Implements Skogestad & Postlethwaite (2005) eq. (9.66)-(9.70), after
    McFarlane & Glover (1990); see the module docstring.

    Parameters
    ----------
    G : control.StateSpace
        Continuous, stabilizable and detectable (poles on the imaginary axis
        are allowed).
    factor : float
        ``gamma = factor * gamma_min``, ``factor > 1`` (S&P suggest 1.1).

    Returns
    -------
    NCFSynthesis

    Examples
    --------
    For ``G = 1/s`` the optimum is ``gamma_min = sqrt(2)``
    (``X = Z = 1``, eq. 9.66):

    >>> import control
    >>> r = ncfsyn(control.ss(control.tf([1.0], [1.0, 0.0])))
    >>> round(r.gamma_min, 12), round(r.epsilon_max, 6)
    (1.414213562373, 0.707107)
    """
    import control

    if not factor > 1.0:
        raise ValueError(f"factor must exceed 1 (gamma > gamma_min), got {factor!r}")
    if not isinstance(G, control.StateSpace) or G.dt not in (0, None):
        raise ValueError("ncfsyn needs a continuous python-control StateSpace")
    A, B, C, D = _matrices(G)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    S, R = np.eye(m) + D.T @ D, np.eye(p) + D @ D.T
    Si, Ri = np.linalg.inv(S), np.linalg.inv(R)
    Ar = A - B @ Si @ D.T @ C
    try:
        Z = scipy.linalg.solve_continuous_are(Ar.T, C.T, B @ Si @ B.T, R)      # eq. (9.67)
        X = scipy.linalg.solve_continuous_are(Ar, B, C.T @ Ri @ C, S)          # eq. (9.68)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"ncfsyn: no stabilizing Riccati solution ({exc}); the shaped plant "
                         f"must be stabilizable and detectable") from exc
    gamma_min = float(np.sqrt(1.0 + np.max(np.linalg.eigvals(X @ Z).real)))  # eq. (9.66)
    gamma = factor * gamma_min
    F = -Si @ (D.T @ C + B.T @ X)
    L = (1.0 - gamma**2) * np.eye(n) + X @ Z
    LZC = gamma**2 * np.linalg.solve(L.T, Z @ C.T)                             # eq. (9.70)
    K = control.ss(A + B @ F + LZC @ (C + D @ F), LZC, B.T @ X, -D.T)          # eq. (9.69)
    return NCFSynthesis(K, gamma_min, float(gamma), X, Z, coprime_margin(G, K))


def _ncf_block(G, K):
    """``[I; K](I - G K)^-1 [I, G]`` of a SISO positive-feedback loop (2 x 2, state space).

    The loop ``y = G (u + d2) + d1``, ``u = K y`` with outputs ``(y, u)``,
    closed as a lower LFT, so that each of G and K appears once.
    """
    import control

    G, K = (control.ss([], [], [], [[float(x)]]) if np.isscalar(x) else control.ss(x)
            for x in (G, K))
    A, B, C, D = _matrices(G)
    if not G.nstates:
        A, B, C = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
    d = D[0, 0]
    P = control.ss(A, np.hstack([np.zeros_like(B), B, B]),
                   np.vstack([C, np.zeros_like(C), C]),
                   [[1.0, d, d], [0.0, 0.0, 1.0], [1.0, d, d]])
    return P.lft(K, nu=1, ny=1)


def coprime_margin(G, K) -> float:
    """``b(G, K) = 1 / ||[I; K](I - G K)^-1 [I, G]||_oo`` of a SISO loop, u = K y.

    The normalized coprime factor stability margin (S&P 2005 eq. 9.64-9.65;
    McFarlane & Glover 1990), computed on the state-space closed loop by
    python-control's ``norm(..., "inf")`` (SLICOT AB13DD); 0 if the loop is
    unstable.

    Examples
    --------
    For ``G = 1/s`` with the optimal gain ``K = -1`` the margin is the
    optimum ``1/sqrt(2)``:

    >>> import control
    >>> round(coprime_margin(control.tf([1.0], [1.0, 0.0]), -1.0), 6)
    0.707107
    """
    import control

    T = _ncf_block(G, K)
    if T.nstates and np.any(np.linalg.eigvals(T.A).real >= 0):
        return 0.0
    return float(1.0 / control.norm(T, p="inf"))


def _siso_response(sys, points) -> np.ndarray:
    from ..analysis._response import ss_response

    A, B, C, D = _matrices(sys)
    if sys.nstates == 0:
        return np.full(points.shape, D[0, 0], dtype=complex)
    return ss_response(A, B, C, D, points)[:, 0, 0]


def _shifted(sys, sigma: float):
    import control

    A, B, C, D = _matrices(sys)
    return control.ss(A + sigma * np.eye(A.shape[0]), B, C, D) if A.size else control.ss(sys)


def plant_w_plane(member: FamilyMember):
    """The exact w-plane image (Tustin d2c) of a member's ``u -> y`` channel.

    The sampled model with the measurement delay, mapped by
    ``w = (2/h)(z - 1)/(z + 1)`` (module docstring).

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> g = plant_w_plane(m)
    >>> g.nstates, bool(abs(_siso_response(g, np.array([10j]))[0]
    ...                      / m.freqresp([2 / m.h * np.arctan(10 * m.h / 2)])[0] - 1) < 1e-9)
    (9, True)
    """
    d = member.discrete
    return d2c(DiscreteController(d.A, d.B[:, :1], d.C[:1], d.D[:1, :1], d.dt,
                                  member.name), "tustin")


@dataclass(frozen=True, eq=False)
class LoopShapeResult(DesignResult):
    """A Glover-McFarlane design (see :func:`glover_mcfarlane`).

    Besides :class:`DesignResult`'s fields: ``full`` (the discrete controller
    before reduction), ``continuous`` (its w-plane form), ``shaped`` (the
    w-plane shaped plant ``W2 G W1``), ``synthesis`` (:class:`NCFSynthesis`
    of the shifted problem), ``shift`` (sigma, rad/s), ``reduction``
    (``convert.Reduction`` or None), ``design_member`` (its name), and on
    the grid ``omega`` (rad/s, true frequencies) the responses of the shaped
    plant ``Gs`` and of the loop ``C G`` of the design member (sampled, with
    the reduced controller), complex arrays.  A design for a box (``box``,
    its name) keeps ``box_worst`` (the ``WorstCase`` of the radius the search
    found), ``box_members`` (that point's models at every gear slope) and
    ``box_radius`` (the bound); with a stability margin, ``grown_box`` (the
    grown box's name) and ``grown_members`` (its worst point's models).
    """

    full: DiscreteController = None
    continuous: object = None
    shaped: object = None
    synthesis: NCFSynthesis = None
    shift: float = 0.0
    reduction: object = None
    design_member: str = ""
    omega: np.ndarray = field(default=None, repr=False)
    shaped_response: np.ndarray = field(default=None, repr=False)
    loop_response: np.ndarray = field(default=None, repr=False)
    box: str = ""
    box_worst: object = None
    box_members: tuple = ()
    box_radius: float | None = None
    grown_box: str = ""
    grown_members: tuple = ()

    @property
    def bound(self) -> DesignBound:
        """epsilon of the shifted loop: a lower bound of its coprime stability margin."""
        return DesignBound("epsilon", float(self.synthesis.epsilon),
                     "b(G_s, K_oo) = 1 / ||[I; K](I - G K)^-1 [I, G]||_oo of the shifted "
                     "shaped loop (normalized coprime factor margin)", upper=False)

    def verify(self, family, n_grid: int = 3000) -> Verification:
        """epsilon re-checked on a grid: the shifted shaped loop stable and
        ``1 / max |[1; K](1 - G K)^-1 [1, G]|`` (the rank-one 2 x 2 block's norm,
        ``sqrt(1 + |K|^2) sqrt(1 + |G|^2) / |1 - G K|``, from python-control's
        frequency responses of G and K) at least epsilon; the shipped controller
        stable on ``designed_for``; the truncation's error bound on a grid.
        """
        import control

        G, K = _shifted(self.shaped, self.shift), self.synthesis.controller
        cl = control.feedback(G, K, sign=1)
        stable = bool(np.all(np.real(cl.poles()) < 0))
        w = np.logspace(-3, np.log10(2 / self.controller.dt * 1e3), n_grid)
        g, k = (np.asarray(S(1j * w)).ravel() for S in (G, K))
        block = np.sqrt(1 + np.abs(k) ** 2) * np.sqrt(1 + np.abs(g) ** 2) / np.abs(1 - g * k)
        b = float(1.0 / block.max())
        eps = float(self.synthesis.epsilon)
        checks = [Check("shifted shaped loop stable", float(stable), 1.0, stable),
                  Check("coprime margin b(G_s, K) (grid) >= epsilon", b, eps,
                        b >= eps * (1 - 1e-6))]
        checks += stability_checks(self.controller, family, self.designed_for)
        if self.reduction is not None:
            checks.append(reduction_check(self.reduction))
        if self.box_worst is not None:
            r = worst_radius(self.controller, self.box_members)
            checks.append(Check(f"closed-loop spectral radius at the worst point found in box "
                                f"{self.box} (every gear slope) <= bound",
                                r, self.box_radius, r <= self.box_radius))
        if self.grown_members:
            r = worst_radius(self.controller, self.grown_members)
            checks.append(Check(f"closed-loop spectral radius at the worst point found in "
                                f"{self.grown_box} (every gear slope) < 1", r, 1.0, r < 1.0))
        return Verification(self.method, tuple(checks))

    def plot(self, fig=None):
        """Shaped plant and achieved loop (:func:`robustdesign.plotting.hinf.plot_loopshape`)."""
        from ..plotting.hinf import plot_loopshape

        return plot_loopshape(self, fig)

    @property
    def epsilon_max(self) -> float:
        return self.synthesis.epsilon_max

    @property
    def epsilon(self) -> float:
        return self.synthesis.epsilon


def glover_mcfarlane(member: FamilyMember, W1, W2=1.0, factor: float = 1.1, shift: float = 0.0,
              order: int | None = None, name: str = "loopshape") -> LoopShapeResult:
    """Glover-McFarlane design on one family member, discrete controller out.

    Parameters
    ----------
    member : FamilyMember
        The design model (its sampled ``u -> y`` channel, delay included).
    W1, W2 : control system or float
        Pre- and post-compensators (continuous; W1 may have poles at s = 0,
        no poles in Re s > 0).
    factor : float
        ``gamma / gamma_min`` of :func:`ncfsyn`.
    shift : float
        Prescribed degree of stability sigma >= 0 (rad/s, module docstring).
    order : int, optional
        Reduce the discrete controller to this order by balanced truncation
        (``convert.balanced_truncation``); None keeps the full order.
    name : str
        Name of the controller.

    Returns
    -------
    LoopShapeResult
        ``controller`` follows the benchmark's convention ``u = C(z) e``,
        ``e = -y``, i.e. ``C = -W1 K_oo W2``.

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.weights import shaping
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[2]
    >>> r = glover_mcfarlane(m, shaping(60.0, 5.0, 20.0, 200.0), shift=3.0)
    >>> r.controller.order, bool(abs(m.closed_loop_poles(r.controller)).max() < 1)
    (13, True)
    """
    import control

    if not (np.isfinite(shift) and shift >= 0):
        raise ValueError(f"shift must be >= 0 rad/s, got {shift!r}")
    W1 = check_weight(W1, "W1", allow_integrator=True)
    W2 = check_weight(W2, "W2", allow_integrator=True)
    G = plant_w_plane(member)
    Gs = control.series(W1, G, W2)
    syn = ncfsyn(_shifted(Gs, shift), factor)
    Kinf = _shifted(syn.controller, -shift)
    Kc = -control.series(W2, Kinf, W1)
    full = c2d(Kc, member.h, "tustin", name=name)
    reduction, ctrl = None, full
    if order is not None and order < full.order:
        reduction = balanced_truncation(full, order, name=name)
        ctrl = reduction.controller
    info = {"design model": member.name, "shift sigma [rad/s]": float(shift),
            "gamma_min": syn.gamma_min, "gamma": syn.gamma,
            "epsilon_max": syn.epsilon_max, "epsilon (shifted loop)": syn.epsilon,
            "epsilon (unshifted loop)": coprime_margin(Gs, Kinf),
            "order (full)": full.order, "order": ctrl.order}
    if reduction is not None:
        info["reduction error bound"] = reduction.bound
    omega = np.logspace(-1, np.log10(np.pi / member.h), 600)
    warped = 2.0 / member.h * np.tan(omega * member.h / 2)
    return LoopShapeResult("loopshape", ctrl, info, full=full, continuous=Kc, shaped=Gs,
                           synthesis=syn, shift=float(shift), reduction=reduction,
                           design_member=member.name, omega=omega,
                           shaped_response=_siso_response(Gs, 1j * warped),
                           loop_response=ctrl.freqresp(omega) * member.freqresp(omega))


# -- the registered method --------------------------------------------------------------
@dataclass(frozen=True)
class LoopShapeDesign:
    """Spec of the registered method ``loopshape``.

    Attributes
    ----------
    target : {"C1", "C2"}
    member : str
        The design member (the synthesis is single-model).
    W1, W2 : control system or float
        Pre- and post-compensator (:func:`robustdesign.design.weights.shaping`).
    factor, shift : float
        As in :func:`glover_mcfarlane`.
    reduce : bool
        Reduce to the lowest order that meets every requirement on the
        evaluator and keeps the worst Ms within 10 %.
    box : BoxRequirement, str, box or None
        The uncertainty box the chosen order must hold on
        (:class:`~robustdesign.design.box.BoxRequirement`: its ``radius`` bounds
        the box's worst radius found, ``samples`` the search's Sobol' points,
        seed 0, on top of the corners; module docstring); None: the listed
        models only.  A name or a box object is made a requirement with the
        two ``box_*`` fields below.
    box_radius, box_samples : float, int
        Deprecated spellings of the requirement's ``radius`` and ``samples``
        (read only when ``box`` is not a :class:`BoxRequirement`).
    """

    target: str
    member: str
    W1: object
    W2: object = 1.0
    factor: float = 1.1
    shift: float = 0.0
    reduce: bool = True
    box: BoxRequirement | str | None = None
    box_radius: float = 0.9999
    box_samples: int = 64

    def __post_init__(self):
        object.__setattr__(self, "box", as_requirement(self.box, self.box_radius,
                                                       self.box_samples, rounds=1))


def design_loopshape(family, spec: LoopShapeDesign, *, partner=None, bench=None,
                     progress=None) -> LoopShapeResult:
    """Glover-McFarlane design of ``spec.target`` on ``family[spec.member]``.

    The registered entry point (:mod:`robustdesign.design.method`); the loop
    is promised stable on the design member, and with ``reduce`` on every
    member of the target's set; with ``box``, the radius over the box is
    promised at most ``box_radius`` at the worst point the search finds.
    """
    from .reduction import reduce_to_requirements

    member = family[spec.member]

    def make(order=None):
        return glover_mcfarlane(member, spec.W1, spec.W2, spec.factor, spec.shift, order=order,
                         name=f"loopshape {spec.target}")

    if spec.box is not None and not spec.reduce:
        raise ValueError("loopshape: a box needs reduce=True (the order is chosen on the box)")
    if spec.box is not None:
        res = _reduce_on_box(make, family, spec, partner, bench, progress)
        members = tuple(m.name for m in target_members(family, spec.target))
    elif spec.reduce:
        res = reduce_to_requirements(make, family, spec.target, partner, bench, progress)
        members = tuple(m.name for m in target_members(family, spec.target))
    else:
        res, members = make(), promised_members(family, member)
    return replace(res, designed_for=members)


def box_worst_radius(ctrl: DiscreteController, box, samples: int = 64):
    """The worst closed-loop spectral radius found over ``box`` (a ``WorstCase``).

    :func:`robustdesign.analysis.robust.robust_stability` without the
    margins and the certificate: the nominal point, the corners, ``samples``
    Sobol' points (seed 0) and a local search, at every gear slope.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> w = box_worst_radius(reference_pid(), UncertaintyBox.from_ranges({"k1": 0.3}), 8)
    >>> w.quantity, bool(w.value < 1), w.confirmed
    ('radius', True, True)
    """
    from ..analysis.robust import robust_stability

    return robust_stability(ctrl, box, samples=samples, seed=0, margins=False,
                            certify=False, upper=False).worst["radius"]


def _reduce_on_box(make, family, spec: LoopShapeDesign, partner, bench, progress):
    """The lowest order meeting every requirement and the radius bound over the box."""
    from ..evaluation import Evaluator
    from .reduction import lowest_order, requirements_met

    req = spec.box
    box, grown = req.resolve(bench), req.grown_box(bench)
    evaluator = Evaluator(bench, keep_signals=False)
    chosen = {} if partner is None else {"C1": partner.controller}

    def searches(ctrl):
        """The worst radius found over the box and over the grown box (or None)."""
        return (box_worst_radius(ctrl, box, req.samples),
                None if grown is None else box_worst_radius(ctrl, grown, req.samples))

    def holds(worst, beyond) -> bool:
        return worst.value <= req.radius and (beyond is None or beyond.value < 1)

    def accept(ctrl):
        return requirements_met(evaluator, spec.target, ctrl, chosen) and holds(*searches(ctrl))

    full = make(None)
    if progress:
        progress(str(full))
    res = lowest_order(make, full, target_members(family, spec.target), accept)
    worst, beyond = searches(res.controller)
    if progress:
        progress(f"{spec.target}: order {res.controller.order} (full {full.controller.order}), "
                 f"worst radius over box {box.name} {worst.value:.6f} "
                 f"(bound {req.radius:g}) at k1 = {worst.k1:.4g} Nm/rad")
    if progress and beyond is not None:
        progress(f"{spec.target}: worst radius over {grown.name} {beyond.value:.6f} (below 1 "
                 f"for a stability margin of {req.margin:g})")
    # lowest_order returns the full order untested when no reduced one passes
    if res is full and not (holds(worst, beyond)
                            and requirements_met(evaluator, spec.target, full.controller, chosen)):
        raise BoxDesignError(
            f"loopshape {spec.target}: no order holds on box {box.name} with radius <= "
            f"{req.radius:g}" + (f", stays stable on {grown.name}" if grown else "")
            + f" and meets every requirement (the full order's worst radius found is "
            f"{worst.value:.6f}" + (f", {beyond.value:.6f} on {grown.name}" if grown else "")
            + "): change the shaping weights or the shift")
    info = dict(res.info, **{f"box {req.name} worst radius": worst.value,
                             f"box {req.name} radius bound": req.radius})
    if beyond is not None:
        info[f"box {grown.name} worst radius"] = beyond.value
    return replace(res, info=info, box=req.name, box_worst=worst,
                   box_members=tuple(box.members(worst.point)), box_radius=float(req.radius),
                   grown_box=grown.name if grown is not None else "",
                   grown_members=() if beyond is None else tuple(grown.members(beyond.point)))


METHOD = Method("loopshape", "Glover-McFarlane loop shaping (normalized coprime factors), "
                "reduced order", LoopShapeDesign, design_loopshape,
                lambda: shipped_specs("loopshape"),
                lambda: replace(shipped_specs("loopshape")["C1"], reduce=False))
