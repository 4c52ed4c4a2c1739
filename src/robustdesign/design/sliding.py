"""Linear discrete sliding-mode design (observer + sliding surface + reaching law).

The design in the style of Zhu, Pagilla and Tomizuka (the benchmark's
winning solution; Zhu, Tomizuka & Pagilla, *Sliding mode control of
flexible arms*, 1992 and 2001) for the sampled plant of one family member::

    x_a = [x; s; xi],  x_a+ = A x_a + B u           (design model, n_a = 10)
    x+  = Ad x + Bd u                               8 arm states, ZOH at h
    s+  = Cy x                                      1-sample measurement delay
    xi+ = xi + h e = xi - h s                       integral of the error

1. **Sliding surface** ``sigma = S x_a`` by the LQ-optimal method of Utkin
   and Young (1978, "Methods for constructing discontinuity planes in
   multidimensional variable structure systems", *Automation and Remote
   Control* 39): an orthogonal ``T`` brings ``(A, B)`` to regular form
   ``T B = [0; b2]``; the reduced system ``x1+ = A11 x1 + A12 x2`` (``x2``
   acting as its input) gets the discrete LQ gain ``x2 = -K1 x1`` for the
   state weight ``Q`` (its ``x2`` block acting as the input weight and the
   off-diagonal block as the cross weight), and ``S = [K1, 1] T``.  On the
   surface the motion obeys ``x1+ = (A11 - A12 K1) x1``: the *sliding poles*.
2. **Equivalent control plus linear reaching law** (Gao, Wang & Homaifa 1995,
   "Discrete-time variable structure control systems", *IEEE Trans. Ind.
   Electron.* 42(2), with the switching term dropped)::

       sigma+ = lam sigma   =>   u = -(S B)^-1 (S A - lam S) x_a

   so the closed loop has the sliding poles plus ``lam`` (the reaching pole).
3. **Observer** for ``[x; s]`` from ``s`` (the measurement the controller sees,
   ``e = -s``): a steady-state Kalman filter in the current-estimate form
   (Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, sec.
   8.2.2, eq. 8.33) with process noise on the torques ``w`` and ``v`` and the
   measurement noise of the benchmark.  Its poles are ``eig(A_o - M C_o A_o)``.

By the separation principle the loop on the design member has exactly the
sliding poles, ``lam`` and the observer poles (:attr:`SlidingResult.claimed_poles`).
Everything combines into one discrete linear controller ``e -> u`` of order
10 (observer 9 + integrator 1), which :func:`sliding_mode` returns.

API
---
``SlidingSpec`` (the weights), ``sliding_mode(member, spec, bench)`` ->
``SlidingResult`` (a :class:`~robustdesign.design.result.DesignResult` with
the surface, gains and poles), ``sliding_surface(A, B, Q)`` (step 1 alone),
``BoundaryLayerController(result, eta, phi)``: the same observer and
surface with the switching term of the reaching law kept, smoothed by a
boundary layer (``sigma+ = lam sigma - eta sat(sigma / phi)``, Gao et al.
1995 with the saturation of Slotine & Li, *Applied Nonlinear Control*,
1991, sec. 7.2), as a controller object (``reset()`` / ``step(e)``) for the
evaluator's general path.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg

from ..analysis.convert import balanced_truncation
from ..analysis.family import FamilyMember, PlantFamily
from ..benchmark import Benchmark, load_benchmark
from ..controller import DiscreteController
from .box import as_requirement
from .shipped import shipped_specs, shipped_value

#: Relative regularization of the observer's process noise covariance (keeps the DARE
#: solvable when the noise reaches only some states).
NOISE_REGULARIZATION = 1e-12
from .method import BOX_RADIUS, Method, target_members
from .result import (Check, DesignBound, DesignResult, Verification, reduction_check,
                     stability_checks)

__all__ = ["SlidingSpec", "SlidingResult", "sliding_surface", "sliding_mode",
           "augmented_model", "BoundaryLayerController", "SlidingDesign", "design_sliding",
           "spec_from_log10", "box_corner_worst", "METHOD"]


@dataclass(frozen=True)
class SlidingSpec:
    """Weights of the sliding-mode design.

    Attributes
    ----------
    tool : float
        Weight on the performance output ``z`` in the surface's cost: the tool
        position on the arm (m^-2), the measurement on a plant of one's own.
    tool_rate : float
        Weight on the rate of ``z`` (on the arm s^2 m^-2).
    integral : float
        Weight on the error integral ``xi`` (rad^-2 s^-2).
    motor_rate : float
        Weight on the direction the input drives, ``B_u`` scaled to a largest
        entry of 1: on the arm the motor velocity (s^2 rad^-2).  It plays the
        role of the input weight.
    reaching : float
        Reaching-law pole ``lam`` in ``sigma+ = lam sigma``, ``0 <= lam < 1``.
    process_noise : tuple of float
        Variances (Nm^2 per sample) of the torques ``w`` and ``v`` assumed by
        the Kalman filter; larger values give a faster, noisier observer.
    measurement_noise : float, optional
        Measurement standard deviation (rad); default the benchmark's sigma.
    """

    tool: float = 1.0
    tool_rate: float = 1e-2
    integral: float = 1.0
    motor_rate: float = 1e-6
    reaching: float = 0.5
    process_noise: tuple[float, float] = (1.0, 1.0)
    measurement_noise: float | None = None

    def __post_init__(self):
        for k in ("tool", "tool_rate", "integral", "motor_rate"):
            if not (np.isfinite(getattr(self, k)) and getattr(self, k) >= 0):
                raise ValueError(f"SlidingSpec.{k} must be a finite weight >= 0, "
                                 f"got {getattr(self, k)!r}")
        if not 0 <= self.reaching < 1:
            raise ValueError(f"SlidingSpec.reaching is the reaching pole lam, 0 <= lam < 1; "
                             f"got {self.reaching!r}")
        if len(self.process_noise) != 2 or min(self.process_noise) <= 0:
            raise ValueError("SlidingSpec.process_noise needs two positive variances "
                             f"(w, v), got {self.process_noise!r}")


@dataclass(frozen=True, eq=False)
class SlidingResult(DesignResult):
    """A sliding-mode design: the controller and what placed its poles.

    Attributes
    ----------
    member : str
        Name of the family member designed for.
    surface : ndarray
        ``S`` (1 x 10): ``sigma = S x_a``, ``x_a = [x; s; xi]``.
    state_gain : ndarray
        ``K`` (1 x 10): ``u = K x_a`` (equivalent control + reaching law).
    observer_gain : ndarray
        ``M`` (9 x 1): current-estimator gain.
    sliding_poles, observer_poles : ndarray
        ``eig(A11 - A12 K1)`` (9) and ``eig(A_o - M C_o A_o)`` (9).
    reaching : float
        ``lam``.
    full : DiscreteController or None
        The order-10 controller when ``controller`` is its balanced
        truncation (:func:`design_sliding`), else None.
    reduction : convert.Reduction or None
    box_worst : dict
        Per uncertainty box of the spec (:class:`SlidingDesign`): its name -> the
        worst corner ``(spectral radius, point, gear segment)`` of the shipped
        controller's loop.
    boxes : tuple
        Those boxes (:class:`~robustdesign.analysis.uncertainty.UncertaintyBox`).
    box_radius : float
        The spectral radius promised on every corner of every box.
    """

    member: str = ""
    surface: np.ndarray = field(default_factory=lambda: np.zeros((1, 0)))
    state_gain: np.ndarray = field(default_factory=lambda: np.zeros((1, 0)))
    observer_gain: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    sliding_poles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    observer_poles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    reaching: float = 0.0
    full: DiscreteController | None = None
    reduction: object = None
    box_worst: dict = field(default_factory=dict)
    boxes: tuple = field(default=(), repr=False)
    box_radius: float = 1.0

    @property
    def claimed_poles(self) -> np.ndarray:
        """Poles of the loop on the design member: sliding, ``lam``, observer."""
        return np.concatenate([self.sliding_poles, [self.reaching], self.observer_poles])

    @property
    def bound(self) -> DesignBound:
        """The largest claimed pole modulus: the full-order loop's spectral radius."""
        return DesignBound("max |claimed pole|", float(np.abs(self.claimed_poles).max()),
                     f"the spectral radius of the full-order loop on {self.member}")

    def verify(self, family) -> Verification:
        """The full-order loop's poles on the design member, computed afresh from the
        controller and the member's sampled model, against the claimed ones (sorted,
        within 1e-6); the shipped controller's stability on ``designed_for``; the
        truncation's error bound on a grid; for each box of the spec, the spectral
        radius at its worst corner, the member rebuilt by ``UncertaintyBox.members``
        and its poles by ``FamilyMember.closed_loop_poles`` (not the batched screen),
        below the promised ``box_radius``.
        """
        full = self.full if self.full is not None else self.controller
        actual = np.sort_complex(family[self.member].closed_loop_poles(full))
        claimed = np.sort_complex(self.claimed_poles)
        gap = float(np.abs(actual - claimed).max()) if actual.size == claimed.size else np.inf
        checks = [Check(f"claimed vs actual poles on {self.member}", gap, 1e-6, gap <= 1e-6)]
        checks += stability_checks(self.controller, family, self.designed_for)
        if self.reduction is not None:
            checks.append(reduction_check(self.reduction))
        for box in self.boxes:
            _, point, seg = self.box_worst[box.name]
            r = float(np.abs(box.members(point)[seg].closed_loop_poles(self.controller)).max())
            checks.append(Check(f"spectral radius at the worst corner of box {box.name}", r,
                                self.box_radius, r < self.box_radius))
        return Verification(self.method, tuple(checks))

    def plot(self, fig=None):
        """Claimed poles against the loop's actual ones (:func:`robustdesign.plotting.design.plot_poles`)."""
        from ..plotting.design import plot_poles

        return plot_poles({"claimed": self.claimed_poles}, fig,
                          title=f"{self.controller.name}: claimed closed-loop poles")


def augmented_model(member: FamilyMember) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of ``x_a = [x; s; xi]`` (module docstring), torque input only.

    Examples
    --------
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> A, B = augmented_model(m)
    >>> A.shape, B.shape, float(A[9, 9]), float(A[9, 8]) == -m.h
    ((10, 10), (10, 1), 1.0, True)
    """
    Ad, Bd, Cy = member.zoh()
    n = Ad.shape[0]
    A = np.zeros((n + 2, n + 2))
    A[:n, :n], A[n, :n] = Ad, Cy[0]
    A[n + 1, n], A[n + 1, n + 1] = -member.h, 1.0
    B = np.zeros((n + 2, 1))
    B[:n] = Bd
    return A, B


def sliding_surface(A: np.ndarray, B: np.ndarray, Q: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """LQ-optimal sliding surface of Utkin & Young (1978), discrete time.

    Parameters
    ----------
    A, B : ndarray
        Discrete single-input system, shapes (n, n), (n, 1).
    Q : ndarray
        Symmetric positive semidefinite state weight (n, n); its block along
        ``B`` must be positive (it is the reduced problem's input weight).

    Returns
    -------
    S : ndarray
        Row (1, n) of the surface ``sigma = S x``, scaled so that ``S B > 0``.
    poles : ndarray
        The ``n - 1`` sliding poles ``eig(A11 - A12 K1)``.

    Examples
    --------
    Double integrator: the surface is ``x2 = -k x1`` with one sliding pole.

    >>> A = np.array([[1.0, 0.1], [0.0, 1.0]]); B = np.array([[0.005], [0.1]])
    >>> S, p = sliding_surface(A, B, np.eye(2))
    >>> S.shape, bool(0 < p[0].real < 1), bool((S @ B)[0, 0] > 0)
    ((1, 2), True, True)
    """
    n = A.shape[0]
    U, _ = np.linalg.qr(B, mode="complete")
    T = np.vstack([U[:, 1:].T, U[:, :1].T])          # T B = [0; b2]
    At, Qt = T @ A @ T.T, T @ Q @ T.T
    A11, A12 = At[:n - 1, :n - 1], At[:n - 1, n - 1:]
    Q11, Q12, Q22 = Qt[:n - 1, :n - 1], Qt[:n - 1, n - 1:], Qt[n - 1:, n - 1:]
    if Q22[0, 0] <= 0:
        raise ValueError("the state weight along B must be positive: it is the input "
                         "weight of the reduced LQ problem (Utkin & Young 1978)")
    P = scipy.linalg.solve_discrete_are(A11, A12, Q11, Q22, s=Q12)
    K1 = np.linalg.solve(Q22 + A12.T @ P @ A12, A12.T @ P @ A11 + Q12.T)
    S = np.hstack([K1, np.eye(1)]) @ T
    if (S @ B)[0, 0] < 0:
        S = -S
    return S, np.linalg.eigvals(A11 - A12 @ K1)


def _weight(member: FamilyMember, spec: SlidingSpec) -> np.ndarray:
    """State weight ``Q`` of ``[x; s; xi]`` (SlidingSpec): rows ``E``, ``E A``, ``b``, ``xi``.

    ``z = E x`` is the performance output (the arm's tool position; the
    measurement on a plant of one's own), ``E A x`` its rate (``E B = 0``), and
    ``b`` the direction the input drives, ``B_u`` scaled to a largest entry of
    1 (on the arm, the motor velocity).  On the arm these are the rows of
    BENCHMARK.md's states exactly (``A``'s top half is ``[0 I]``).
    """
    E = np.asarray(member.plant.E[0], dtype=float)
    A, Bu = np.asarray(member.plant.A, dtype=float), np.asarray(member.plant.B, dtype=float)[:, 0]
    n = E.size
    cz, cv, cm, ci = (np.zeros(n + 2) for _ in range(4))
    cz[:n] = E
    cv[:n] = E @ A                        # the rate of z
    cm[:n] = Bu / np.abs(Bu).max()        # the input's direction
    ci[n + 1] = 1.0
    return (spec.tool * np.outer(cz, cz) + spec.tool_rate * np.outer(cv, cv)
            + spec.motor_rate * np.outer(cm, cm) + spec.integral * np.outer(ci, ci))


def _kalman_current(member: FamilyMember, spec: SlidingSpec, sigma: float):
    """Current-estimator gain ``M`` of the delayed model (FPW eq. 8.33)."""
    disc = member.discrete
    Ao, Bw = np.array(disc.A), np.array(disc.B[:, 1:3])
    Co = np.array(disc.C[:1])
    W = Bw @ np.diag(spec.process_noise) @ Bw.T
    W = W + NOISE_REGULARIZATION * np.trace(W) * np.eye(W.shape[0])
    P = scipy.linalg.solve_discrete_are(Ao.T, Co.T, W, np.array([[sigma ** 2]]))
    M = P @ Co.T / (Co @ P @ Co.T + sigma ** 2)[0, 0]
    return M, np.linalg.eigvals(Ao - M @ Co @ Ao)


def _combine(member: FamilyMember, K: np.ndarray, M: np.ndarray, name: str):
    """One controller ``e -> u``: states ``[x_hat (9), xi]`` (module docstring)."""
    disc = member.discrete
    Ao, Bo, Co = np.array(disc.A), np.array(disc.B[:, :1]), np.array(disc.C[:1])
    no = Ao.shape[0]
    Kx, Ki = K[:, :no], K[:, no:]
    IMC = np.eye(no) - M @ Co                        # x_bar = IMC x_hat - M e
    Ac = np.zeros((no + 1, no + 1))
    Ac[:no, :no] = (Ao + Bo @ Kx) @ IMC
    Ac[:no, no:] = Bo @ Ki
    Ac[no, no] = 1.0
    Bc = np.vstack([-(Ao + Bo @ Kx) @ M, [[member.h]]])
    Cc = np.hstack([Kx @ IMC, Ki])
    return DiscreteController(Ac, Bc, Cc, -Kx @ M, member.h, name)


def sliding_mode(member: FamilyMember | PlantFamily | None = None,
                 spec: SlidingSpec | None = None, bench: Benchmark | None = None,
                 name: str = "sliding mode") -> SlidingResult:
    """Design the linear sliding-mode controller for one family member.

    Parameters
    ----------
    member : FamilyMember or PlantFamily, optional
        The design model; a family means its middle member (by gear slope of
        the nominal model when it has one).  Default: the nominal model at
        the middle gear slope.
    spec : SlidingSpec, optional
        Weights (default ``SlidingSpec()``).
    bench : Benchmark, optional
        Only for the measurement noise level (default: the shipped one).
    name : str
        Name of the controller.

    Returns
    -------
    SlidingResult

    Examples
    --------
    >>> r = sliding_mode()
    >>> r.controller.order, r.member
    (10, 'nom / k1=58.35')
    >>> bool(np.abs(r.claimed_poles).max() < 1)
    True
    """
    bench = bench if bench is not None else load_benchmark()
    spec = spec if spec is not None else SlidingSpec()
    member = _design_member(member, bench)
    sigma = spec.measurement_noise if spec.measurement_noise is not None else bench.noise.sigma
    A, B = augmented_model(member)
    S, slide = sliding_surface(A, B, _weight(member, spec))
    K = -(S @ A - spec.reaching * S) / (S @ B)[0, 0]
    M, obs = _kalman_current(member, spec, sigma)
    ctrl = _combine(member, K, M, name)
    info = {"design member": member.name, "order": ctrl.order,
            "reaching pole": spec.reaching,
            "slowest sliding pole |z|": float(np.abs(slide).max()),
            "slowest observer pole |z|": float(np.abs(obs).max())}
    return SlidingResult("sliding", ctrl, info, member.name, S, K, M, slide, obs,
                         spec.reaching)


def _design_member(member, bench) -> FamilyMember:
    if member is None:
        member = PlantFamily.from_benchmark(bench, sets=("nom",))
    if isinstance(member, PlantFamily):
        if len(member) == 0:
            raise ValueError("sliding_mode needs a non-empty family")
        pool = member.nominal() if len(member.nominal()) else member
        pool = sorted(pool, key=lambda m: m.k1)
        member = pool[len(pool) // 2]
    if not isinstance(member, FamilyMember):
        raise TypeError(f"sliding_mode designs for a FamilyMember or PlantFamily, got "
                        f"{type(member).__name__}")
    return member


class BoundaryLayerController:
    """Sliding-mode controller with a boundary-layer switching term (module docstring).

    ``u = K x_a - eta sat(sigma / phi) / (S B)`` on the current estimate
    ``x_a = [x_bar; xi]``, ``sigma = S x_a``: inside the layer ``|sigma| <
    phi`` the reaching pole is ``lam - eta / phi``, outside ``sigma`` moves
    towards the surface by at least ``eta`` per sample.  ``eta = 0`` is the
    linear controller of the design, sample for sample.

    Parameters
    ----------
    result : SlidingResult
        The linear design (surface, gains, observer).
    eta : float
        Switching gain (units of ``sigma`` per sample), >= 0.
    phi : float
        Boundary-layer width, > 0.
    member : FamilyMember, optional
        The design member (default: rebuilt from ``result.member``).

    Examples
    --------
    >>> r = sliding_mode()
    >>> c = BoundaryLayerController(r, eta=0.0, phi=1.0)
    >>> c.reset(); u = [c.step(e) for e in (1e-4, 0.0, 0.0)]
    >>> lin = r.controller
    >>> x = np.zeros((lin.order, 1)); v = []
    >>> for e in (1e-4, 0.0, 0.0):
    ...     v.append(float((lin.C @ x + lin.D * e)[0, 0])); x = lin.A @ x + lin.B * e
    >>> bool(np.allclose(u, v, rtol=1e-9, atol=1e-12))
    True
    """

    def __init__(self, result: SlidingResult, eta: float, phi: float,
                 member: FamilyMember | None = None):
        if not (np.isfinite(eta) and eta >= 0):
            raise ValueError(f"eta must be a finite switching gain >= 0, got {eta!r}")
        if not (np.isfinite(phi) and phi > 0):
            raise ValueError(f"phi must be a positive boundary-layer width, got {phi!r}")
        if member is None:
            model = result.member.partition(" / ")[0]
            member = PlantFamily.from_benchmark(sets=(model.partition(":")[0],))[result.member]
        d = member.discrete
        self.Ao, self.Bo, self.Co = (np.array(d.A), np.array(d.B[:, 0]), np.array(d.C[0]))
        self.M = np.array(result.observer_gain[:, 0])
        self.S, self.K = np.array(result.surface[0]), np.array(result.state_gain[0])
        self.SB = float(self.S[:-1] @ self.Bo)
        self.eta, self.phi, self.h = float(eta), float(phi), member.h
        self.name = f"{result.controller.name} (boundary layer eta={eta:g}, phi={phi:g})"
        self.reset()

    def reset(self) -> None:
        """Zero the estimate and the integral (the benchmark starts at rest)."""
        self.x_hat = np.zeros(self.Ao.shape[0])
        self.xi = 0.0

    def step(self, e: float) -> float:
        """One sample: error ``e_k`` in, torque ``u_k`` out (before saturation)."""
        x_bar = self.x_hat + self.M * (-e - self.Co @ self.x_hat)
        xa = np.append(x_bar, self.xi)
        sigma = float(self.S @ xa)
        u = float(self.K @ xa) - self.eta * float(np.clip(sigma / self.phi, -1, 1)) / self.SB
        self.x_hat = self.Ao @ x_bar + self.Bo * u
        self.xi += self.h * e
        return u


# -- the registered method --------------------------------------------------------------
def spec_from_log10(x) -> SlidingSpec:
    """The :class:`SlidingSpec` of a search vector: log10 (tool_rate, integral,
    motor_rate) weights, the reaching pole (clipped to [0, 0.95]) and log10 (w, v)
    process-noise variances; the tool weight is 1.

    Examples
    --------
    >>> spec_from_log10([0, 0, 0, 2.0, 0, 0]).reaching
    0.95
    """
    return SlidingSpec(tool=1.0, tool_rate=10 ** x[0], integral=10 ** x[1],
                       motor_rate=10 ** x[2], reaching=float(np.clip(x[3], 0.0, 0.95)),
                       process_noise=(10 ** x[4], 10 ** x[5]))


@dataclass(frozen=True)
class SlidingDesign:
    """Spec of the registered method ``sliding``.

    Attributes
    ----------
    target : {"C1", "C2"}
    weights : SlidingSpec
    member : str
        The design member (one model: the method is single-model).
    order : int or None
        Balanced truncation of the order-10 controller to this order.
    boxes : tuple of BoxRequirement (or of box names)
        Uncertainty boxes (:class:`~robustdesign.design.box.BoxRequirement`;
        a name ``"M1"``, ``"M2"`` is made one with ``box_radius``) on whose
        corners (the ``2^12`` extreme members, at every gear slope) the loop
        is promised a spectral radius below the requirement's ``radius``,
        one radius for every box: checked at design time and by ``verify``.
        Its own way, not the shared scenario loop of :mod:`robustdesign.design.box`:
        the design has no order to choose against scenarios (its order is the
        spec's), so the corners are a screen of the weights' search.
    box_radius : float
        Deprecated spelling of the requirements' ``radius`` (for names).
    """

    target: str
    weights: SlidingSpec
    member: str = "nom / k1=58.35"
    order: int | None = None
    boxes: tuple = ()
    box_radius: float = BOX_RADIUS

    def __post_init__(self):
        reqs = tuple(as_requirement(b, self.box_radius, samples=0, rounds=1)
                     for b in self.boxes)
        if len({r.radius for r in reqs}) > 1:
            raise ValueError("sliding: every box of a spec is promised one radius, got "
                             + ", ".join(f"{r.name}: {r.radius:g}" for r in reqs))
        for r in reqs:
            r.refuse_margin("sliding")
        object.__setattr__(self, "boxes", reqs)


def design_sliding(family: PlantFamily, spec: SlidingDesign, *, partner=None, bench=None,
                   progress=None) -> SlidingResult:
    """Sliding-mode design on ``family[spec.member]``, truncated to ``spec.order``.

    The registered entry point (:mod:`robustdesign.design.method`); the loop
    is promised stable on the target's members of ``family`` (Mnom's for C1).

    Examples
    --------
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> r = design_sliding(fam, METHOD.quick())
    >>> r.controller.order, r.verify(fam).ok
    (10, True)
    """
    res = sliding_mode(family[spec.member], spec.weights, bench, name=f"sliding {spec.target}")
    ctrl, reduction = res.controller, None
    if spec.order is not None and spec.order < ctrl.order:
        reduction = balanced_truncation(ctrl, spec.order, name=ctrl.name)
        ctrl = reduction.controller
    members = tuple(m.name for m in target_members(family, spec.target))
    boxes = tuple(r.resolve(bench) for r in spec.boxes)
    worst = {b.name: box_corner_worst(ctrl, b) for b in boxes}
    info = {**res.info, **{f"box {k} worst corner |z|": v[0] for k, v in worst.items()}}
    return replace(res, controller=ctrl, info=info, full=res.controller, reduction=reduction,
                   designed_for=members, box_worst=worst, boxes=boxes,
                   box_radius=spec.boxes[0].radius if spec.boxes else spec.box_radius)


def box_corner_worst(ctrl: DiscreteController, box) -> tuple[float, np.ndarray, int]:
    """The corner of ``box`` (every gear slope) where the loop's spectral radius is
    largest: ``(radius, point, gear segment)``; batched eigenvalues
    (:class:`~robustdesign.analysis.robust.BoxLoop`).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> r, point, seg = box_corner_worst(reference_pid(), UncertaintyBox.from_ranges({"k1": 0.3}))
    >>> bool(r < 1), point.shape, 0 <= seg < 5
    (True, (1,), True)
    """
    from ..analysis.robust import BoxLoop

    corners = box.corners()
    r = BoxLoop(ctrl, box).radii(corners)[0]
    i, seg = np.unravel_index(int(np.argmax(r)), r.shape)
    return float(r[i, seg]), corners[i], int(seg)


def __getattr__(name):
    if name == "DEFAULT_WEIGHTS":       # deprecated: designs/specs/sliding.py LOG10_WEIGHTS
        import warnings

        warnings.warn("sliding.DEFAULT_WEIGHTS is deprecated: shipped_value('sliding', "
                      "'LOG10_WEIGHTS') (designs/specs/sliding.py)", DeprecationWarning,
                      stacklevel=2)
        return shipped_value("sliding", "LOG10_WEIGHTS")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


METHOD = Method("sliding", "linear discrete sliding mode (observer, LQ surface, reaching law)",
                SlidingDesign, design_sliding, lambda: shipped_specs("sliding"),
                lambda: replace(shipped_specs("sliding")["C1"], order=None))
