"""Mu-synthesis by D-K iteration on a generalized plant with structured uncertainty.

The interconnection (:class:`UncertainPlant`)::

             +-----------+
             |  Delta    |<-------------------+
             +-----------+                    |
          w_D |                               | z_D
              v                               |
    d ----> +-------------------------------------+ ----> e
            |               P                     |
    u ----> +-------------------------------------+ ----> y
              ^                               |
              +------------ K <---------------+

``P`` has inputs ``(w_D, d, u)`` and outputs ``(z_D, e, y)``; ``Delta`` is
block diagonal (:class:`.structure.BlockStructure`), ``||Delta||_oo <= 1``;
robust performance is ``||F_u(F_l(P, K), Delta)||_oo < 1`` for every such
``Delta``, i.e. ``sup_omega mu(F_l(P, K)) < 1`` with a full complex
performance block ``d <- e`` appended to the structure (S&P 2005, section
8.10, Theorem 8.7).

D-K iteration (Doyle 1985; S&P 2005, section 8.12.1; Zhou, Doyle & Glover
1996, section 11.4): starting from ``D = I``,

1. K-step: ``K = argmin ||D F_l(P, K) D^-1||_oo`` by the two-Riccati
   H-infinity synthesis (:func:`robustdesign.design.hinf.hinfsyn`, SLICOT
   SB10AD) on the scaled plant ``diag(D, I) P diag(D^-1, I)``;
2. mu-step: the upper bound of ``F_l(P, K)`` on the frequency grid
   (:func:`.analysis.mu_analysis`, AB13MD) with its frequency-wise scales;
3. D-step: every block's scale fitted by a stable minimum-phase ``d_i(s)``
   of the chosen order (:func:`.scales.fit_scale`), the performance block's
   scale normalized to 1.

What is monotone.  The previous controller is a feasible point of each
K-step's problem, so the K-step's optimal gamma is at most the previous
controller's norm on the newly scaled plant (recorded per step as
``incumbent_peak``, checked by :attr:`DKResult.k_step_monotone`).  The mu
upper bound of the loop would be non-increasing too if each step were exact
(the K-step minimizing the scaled norm that the previous D-step bounds); it
is not guaranteed here, for reasons each result names
(:attr:`DKResult.monotone_note`): the fitted ``d_i(s)`` only approximates the
optimal scales (so the scaled norm the next K-step minimizes is not the
previous bound); with a prescribed degree of stability the K-step minimizes
the norm of the shifted plant, not the unshifted loop's that mu measures;
the K-step is the central controller at ``factor x gamma_opt``, not the
optimum; and started from another loop's scales, the first step is no
``D = I`` H-infinity design.  The result keeps the iteration with the lowest
bound, so the bound of the kept controller
(:attr:`DKResult.bound_per_iteration`) is non-increasing by construction.  Real blocks are treated as
complex in the iteration (D-K, not D-G-K: the G scales of real parameters
are not absorbed), so its bound is the complex mu's, larger than or equal to
the mixed real mu reported beside it (:attr:`DKResult.mixed`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .analysis import MuAnalysis, mu_analysis
from .scales import ScaleFit, ScaleFitError, fit_scale
from .structure import Block, BlockStructure, StructureError

__all__ = ["UncertainPlant", "DKStep", "DKResult", "dk_iteration", "scaled_plant", "as_generalized"]

#: ``DKResult.monotone``: an iteration's mu may exceed the previous one by this (relative,
#: rounding) and still count as not increasing.
MONOTONE_RTOL = 1e-9


@dataclass(frozen=True)
class UncertainPlant:
    """A generalized plant with its uncertainty channels named.

    Attributes
    ----------
    P : control.StateSpace
        Inputs ``(w_D, d, u)``, outputs ``(z_D, e, y)`` (module docstring).
    uncertainty : BlockStructure
        The blocks of ``Delta`` (``w_D = Delta z_D``).
    n_exogenous, n_errors, nmeas, ncon : int
        Sizes of ``d``, ``e``, ``y``, ``u``.

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)))
    >>> up = UncertainPlant(P, BlockStructure([Block.complex()]), 1, 1, 1, 1)
    >>> up.structure.m_shape
    (2, 2)
    """

    P: object
    uncertainty: BlockStructure
    n_exogenous: int
    n_errors: int
    nmeas: int = 1
    ncon: int = 1

    def __post_init__(self):
        s = self.uncertainty
        if not isinstance(s, BlockStructure):
            object.__setattr__(self, "uncertainty", s := BlockStructure(s))
        nz, nw = s.m_shape
        want_in = nw + self.n_exogenous + self.ncon
        want_out = nz + self.n_errors + self.nmeas
        if (self.P.ninputs, self.P.noutputs) != (want_in, want_out):
            raise StructureError(f"P has {self.P.ninputs} inputs and {self.P.noutputs} "
                                 f"outputs; the partition needs {want_in} and {want_out}")
        if min(self.n_exogenous, self.n_errors, self.nmeas, self.ncon) < 1:
            raise StructureError("exogenous, error, measurement and control channels "
                                 "must each have at least one signal")

    @property
    def structure(self) -> BlockStructure:
        """The uncertainty blocks followed by the performance block (``d <- e``).

        Examples
        --------
        >>> import control
        >>> P = control.ss([[-1.0]], [[1.0, 1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)))
        >>> UncertainPlant(P, [Block.real("k")], 1, 1).structure.blocks[-1].name
        'performance'
        """
        return BlockStructure(list(self.uncertainty.blocks)
                              + [Block.complex(self.n_exogenous, self.n_errors,
                                               "performance")])

    def closed_loop(self, K):
        """``N = F_l(P, K)`` (positive feedback ``u = K y``).

        Examples
        --------
        >>> import control
        >>> P = control.ss([[-1.0]], [[1.0, 1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)))
        >>> up = UncertainPlant(P, [Block.complex()], 1, 1)
        >>> up.closed_loop(control.ss([], [], [], [[-1.0]])).nstates
        1
        """
        return self.P.lft(K, nu=self.ncon, ny=self.nmeas)


def _scale_system(fits: list[ScaleFit], blocks, side: str):
    """Block diagonal ``diag(d_i(s) I)`` over the uncertainty channels.

    ``side = "out"`` scales the z_D outputs (``cols`` of each block),
    ``"in"`` applies ``d_i(s)^-1`` to the w_D inputs (``rows``)."""
    import control

    parts = []
    for f, b in zip(fits, blocks):
        di = control.tf(f.num, f.den) if side == "out" else control.tf(f.den, f.num)
        n = b.cols if side == "out" else b.rows
        for _ in range(n):
            parts.append(control.ss(di))
    return control.append(*parts)


def scaled_plant(up: UncertainPlant, fits: list[ScaleFit]):
    """``diag(D, I) P diag(D^-1, I)`` for fitted scales ``fits`` (one per uncertainty block).

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)))
    >>> up = UncertainPlant(P, [Block.complex()], 1, 1)
    >>> f = fit_scale([1.0, 2.0], [2.0, 2.0], 0)
    >>> Ps = scaled_plant(up, [f])
    >>> float(Ps.C[0, 0] * Ps.B[0, 0]), float(Ps.C[1, 0] * Ps.B[0, 1])   # d * 1/d, 1 * 1
    (1.0, 1.0)
    """
    import control

    nz, nw = up.uncertainty.m_shape
    rest_in = up.n_exogenous + up.ncon
    rest_out = up.n_errors + up.nmeas
    left = control.append(_scale_system(fits, up.uncertainty.blocks, "out"),
                          control.ss([], [], [], np.eye(rest_out)))
    right = control.append(_scale_system(fits, up.uncertainty.blocks, "in"),
                           control.ss([], [], [], np.eye(rest_in)))
    return control.series(right, up.P, left)


@dataclass(frozen=True, eq=False)
class DKStep:
    """One D-K iteration: the K-step's gammas, the mu bound of its loop, the scales used.

    Attributes
    ----------
    gamma_opt, gamma : float
        SB10AD's optimal gamma of the scaled plant and the gamma of the central controller.
    scaled_peak : float
        ``||D F_l(P, K) D^-1||`` on the grid (checked, not SB10AD's figure).
    mu : MuAnalysis
        Upper bound of ``F_l(P, K)`` with the full structure (real blocks as complex).
    K : control.StateSpace
    scale_orders : tuple of int
        Orders of the scales the K-step used.
    fit_errors : tuple of float
        RMS log errors of the scale fits the K-step used (0 for the unit start).
    incumbent_peak : float
        The previous step's controller on the problem this K-step solves (its
        scaled, shifted plant), peak over the grid: a feasible point of this
        K-step, so ``gamma_opt <= incumbent_peak`` up to the grid and SB10AD's
        bisection (the part of the iteration that is monotone by
        construction); nan for the first step.
    """

    gamma_opt: float
    gamma: float
    scaled_peak: float
    mu: MuAnalysis
    K: object = field(repr=False)
    scale_orders: tuple = ()
    fit_errors: tuple = ()
    incumbent_peak: float = math.nan


@dataclass(frozen=True, eq=False)
class DKResult:
    """A D-K iteration's history and its best controller.

    Attributes
    ----------
    plant : UncertainPlant
    steps : list of DKStep
    best : int
        Index of the step with the lowest mu upper bound.
    mixed : MuAnalysis or None
        The best loop's mixed real/complex bound (real blocks real, G scales).
    omega : ndarray
    shift, factor : float
        The K-steps' prescribed degree of stability and gamma factor.
    initial : bool
        Whether the first step's scales came from another controller's loop.
    """

    plant: UncertainPlant
    steps: list
    best: int
    mixed: MuAnalysis | None
    omega: np.ndarray = field(repr=False)
    shift: float = 0.0
    factor: float = 1.0
    initial: bool = False

    @property
    def K(self):
        """The best step's controller (``u = K y``).

        Examples
        --------
        >>> r = _example_result()
        >>> r.K.ninputs
        1
        """
        return self.steps[self.best].K

    @property
    def mu_per_iteration(self) -> list[float]:
        """Peak mu upper bound of each iteration.

        Examples
        --------
        >>> len(_example_result().mu_per_iteration)
        2
        """
        return [s.mu.peak for s in self.steps]

    @property
    def bound(self) -> float:
        """The robust performance level: the best iteration's peak mu upper bound.

        Examples
        --------
        >>> r = _example_result()
        >>> r.bound == min(r.mu_per_iteration)
        True
        """
        return self.steps[self.best].mu.peak

    @property
    def monotone(self) -> bool:
        """Whether the bound never increased from one iteration to the next.

        Examples
        --------
        >>> isinstance(_example_result().monotone, bool)
        True
        """
        m = self.mu_per_iteration
        return all(b <= a * (1 + MONOTONE_RTOL) for a, b in zip(m, m[1:]))

    @property
    def bound_per_iteration(self) -> list[float]:
        """The bound of the controller kept after each iteration (the best so far).

        Non-increasing by construction: an iteration whose loop has a larger
        mu upper bound than an earlier one does not replace it (the result's
        controller is :attr:`K`, the best step's).

        Examples
        --------
        >>> b = _example_result().bound_per_iteration
        >>> all(y <= x for x, y in zip(b, b[1:]))
        True
        """
        return [float(v) for v in np.minimum.accumulate(self.mu_per_iteration)]

    @property
    def k_step_monotone(self) -> bool:
        """Whether every K-step did at least as well as the controller it replaced.

        ``gamma_opt <= incumbent_peak`` (1 % slack for the grid, on which
        the incumbent's peak is a lower estimate of its norm, and SB10AD's
        gamma bisection): what the method guarantees (:attr:`monotone_note`).

        Examples
        --------
        >>> _example_result().k_step_monotone
        True
        """
        return all(s.gamma_opt <= 1.01 * s.incumbent_peak for s in self.steps[1:])

    @property
    def monotone_note(self) -> str:
        """Why the mu bound per iteration is or is not non-increasing, for this run.

        The D-K iteration guarantees only that each K-step's optimal gamma is
        at most the previous controller's norm on the same scaled problem
        (:attr:`k_step_monotone`).  The mu upper bound of the unshifted loop
        would follow if the D-step were exact and the K-step optimal on the
        problem mu measures; the reasons that fails in this run are named.

        Examples
        --------
        >>> print(_example_result().monotone_note.split(";")[0])
        mu upper bound non-increasing over the iterations
        """
        m = self.mu_per_iteration
        head = ("mu upper bound non-increasing over the iterations" if self.monotone
                else "mu upper bound not monotone (" + ", ".join(f"{v:.4g}" for v in m)
                + "); the best so far is kept (" + ", ".join(
                    f"{v:.4g}" for v in self.bound_per_iteration) + ")")
        reasons = []
        fe = max((max(s.fit_errors, default=0.0) for s in self.steps[1:]), default=0.0)
        if len(self.steps) > 1 and fe > 0:
            reasons.append(f"the K-steps minimize the norm with fitted rational scales "
                           f"(largest rms log error {fe:.3g}), not with the previous "
                           f"mu-step's optimal ones")
        if self.shift:
            reasons.append(f"each K-step minimizes the scaled norm of the plant shifted by "
                           f"sigma = {self.shift:g} rad/s (the loop along Re s = -sigma), "
                           f"while mu is of the unshifted loop")
        if self.factor > 1:
            reasons.append(f"the controller is the central one at {self.factor:g} x gamma_opt")
        if self.initial:
            reasons.append("the first step's scales are another controller's loop's")
        guarantee = ("each K-step's gamma_opt is at most the previous controller's norm on "
                     "its scaled problem" + ("" if self.k_step_monotone
                                            else " [VIOLATED on the grid]"))
        return "; ".join([head] + (["not guaranteed: " + "; ".join(reasons)] if reasons else [])
                         + ["guaranteed: " + guarantee])

    def verify(self, omega=None) -> bool:
        """Recompute the best loop ``F_l(P, K)`` and its mu upper bound on a grid.

        Independent of the iteration's own figures: the loop is closed again,
        its stability checked by its poles, the bound computed at every grid
        point (default: the iteration's grid refined at the loop's pole
        frequencies) and each point's (D, G) certificate checked by the
        eigenvalues of the Fan-Tits-Doyle matrix; True when the loop is
        stable, every certificate holds and the peak is within 1 % of
        :attr:`bound` or below it.

        Examples
        --------
        >>> _example_result().verify()
        True
        """
        peak, certified, stable = self.recheck(omega)
        return bool(stable and certified and peak <= 1.01 * self.bound)

    def recheck(self, omega=None) -> tuple[float, bool, bool]:
        """(recomputed peak, every certificate holds, loop stable) of :meth:`verify`.

        Examples
        --------
        >>> peak, cert, stable = _example_result().recheck()
        >>> cert, stable
        (True, True)
        """
        N = self.plant.closed_loop(self.K)
        if N.nstates and np.linalg.eigvals(np.asarray(N.A)).real.max() >= 0:
            return float("inf"), False, False
        grid = self.omega if omega is None else np.asarray(omega, dtype=float)
        s = self.plant.structure.as_complex()
        check = mu_analysis(N, s, grid, lower=False, refine=True, name="verify",
                             peak_only=True)
        return check.peak, bool(check.certified(N)), True

    def table(self) -> str:
        """One line per iteration, then the best.

        Examples
        --------
        >>> print(_example_result().table().splitlines()[0])
        D-K iteration: 2 steps
        """
        lines = [f"D-K iteration: {len(self.steps)} steps",
                 "  it  incumbent  gamma_opt   gamma  scaled peak  mu upper  best so far"
                 "  scale orders  fit rms(log)"]
        for i, (s, b) in enumerate(zip(self.steps, self.bound_per_iteration), 1):
            fe = max(s.fit_errors, default=0.0)
            lines.append(f"  {i:2d}  {s.incumbent_peak:9.4g}  {s.gamma_opt:9.4g}  {s.gamma:6.4g}"
                         f"  {s.scaled_peak:11.4g}  {s.mu.peak:8.4g}  {b:11.4g}"
                         f"  {_orders(s.scale_orders):>12}  {fe:12.3g}")
        lines.append(f"  best: iteration {self.best + 1}, mu upper bound {self.bound:.4g}"
                     f" (monotone: {self.monotone})")
        lines.append("  " + self.monotone_note)
        if self.mixed is not None:
            lines.append(f"  mixed real/complex mu upper bound of the best loop: "
                         f"{self.mixed.peak:.4g}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def plot(self, fig=None):
        """Bound over frequency per iteration (:func:`robustdesign.plotting.mu.plot_dk`)."""
        from ...plotting.mu import plot_dk

        return plot_dk(self, fig)


def _orders(orders) -> str:
    """Scale orders, compressed when all equal: ``13 x 0``."""
    o = tuple(orders)
    return f"{len(o)} x {o[0]}" if len(o) > 1 and len(set(o)) == 1 else str(o)


def as_generalized(P, nmeas: int, ncon: int):
    """``P`` (last ``ncon`` inputs controls, last ``nmeas`` outputs measurements) as a
    :class:`robustdesign.design.generalized.GeneralizedPlant`.

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> G = as_generalized(P, 1, 1)
    >>> G.u, G.y
    (('u0',), ('y0',))
    """
    import control

    from ..generalized import GeneralizedPlant

    nin, nout = P.ninputs, P.noutputs
    ins = [f"w{i}" for i in range(nin - ncon)] + [f"u{i}" for i in range(ncon)]
    outs = [f"z{i}" for i in range(nout - nmeas)] + [f"y{i}" for i in range(nmeas)]
    sys = control.ss(P.A, P.B, P.C, P.D, inputs=ins, outputs=outs)
    return GeneralizedPlant(sys, u=tuple(ins[-ncon:]), y=tuple(outs[-nmeas:]))


def _k_step(Ps, factor: float, up: UncertainPlant):
    """``hinfsyn`` at ``factor``; when SB10AD fails at the central controller's gamma
    (ill-conditioned Riccati equations close to the optimum), at 1.05, 1.1, 1.25
    times that factor."""
    from ..hinf import HinfError, hinfsyn

    G = as_generalized(Ps, up.nmeas, up.ncon)
    for f in (factor, 1.05 * factor, 1.1 * factor, 1.25 * factor):
        try:
            return hinfsyn(G, f)
        except HinfError as exc:
            err = exc
    raise err


def _shifted(sys, sigma: float):
    import control

    if not sigma or not sys.nstates:
        return sys
    return control.ss(np.asarray(sys.A) + sigma * np.eye(sys.nstates), sys.B, sys.C, sys.D)


def _sigma_peak(sys, omega) -> float:
    from .analysis import frequency_response

    G = frequency_response(sys, omega)
    return float(np.linalg.svd(G, compute_uv=False)[:, 0].max())


def dk_iteration(up: UncertainPlant, omega, iterations: int = 4, order=2,
                 factor: float = 1.02, fit_range: tuple | None = None,
                 mixed: bool = True, weight_power: float = 2.0,
                 shift: float = 0.0, initial=None) -> DKResult:
    """Mu-synthesis by D-K iteration (module docstring).

    Parameters
    ----------
    up : UncertainPlant
    omega : array_like
        Frequency grid of the mu-step and the D-fit (rad/s, > 0).
    iterations : int
        Number of K-steps (the first with ``D = I``).
    order : int or sequence of int
        Order of each uncertainty block's fitted scale.
    factor : float
        Central controller at ``factor * gamma_opt`` in every K-step.
    fit_range : (float, float), optional
        Frequencies (rad/s) outside which the scale data are not fitted.
    mixed : bool
        Also compute the best loop's mixed real/complex bound.
    shift : float
        Prescribed degree of stability sigma (rad/s) of every K-step, as in
        :func:`robustdesign.design.hinf.hinf_mixsyn`: the scaled plant is
        solved shifted (``A + sigma I``) and the controller shifted back, so the
        closed loop's poles lie left of ``-sigma`` (needed when P has poles on
        the imaginary axis); gamma is then the shifted problem's, and the
        fitted scales keep their poles and zeros left of ``-1.1 sigma``.
    initial : control.StateSpace, optional
        A stabilizing controller (``u = K y``) whose loop's scales (order 0)
        start the iteration instead of ``D = I`` (when the channels differ
        by orders of magnitude, the unit-scale K-step can be too
        ill-conditioned for SB10AD).
    weight_power : float
        The D-fit weighs the log-magnitude error at each frequency by
        ``(mu(omega) / max mu) ** weight_power`` (0: unweighted).

    Returns
    -------
    DKResult

    Examples
    --------
    >>> r = _example_result()
    >>> r.steps[0].scale_orders, r.steps[1].scale_orders
    ((0,), (1,))
    """
    omega = np.asarray(omega, dtype=float)
    nb = len(up.uncertainty)
    orders = [int(order)] * nb if np.isscalar(order) else [int(o) for o in order]
    if len(orders) != nb:
        raise ScaleFitError(f"{len(orders)} scale orders for {nb} uncertainty blocks")
    for o in orders:
        if o < 0:
            raise ScaleFitError(f"scale order must be a non-negative integer, got {o}")
    if not (isinstance(iterations, (int, np.integer)) and iterations >= 1):
        raise ValueError(f"iterations must be a positive integer, got {iterations!r}")
    s_complex = up.structure.as_complex()
    mask = np.ones(omega.size, bool) if fit_range is None else (
        (omega >= fit_range[0]) & (omega <= fit_range[1]))
    fits = [fit_scale(omega[:2], np.ones(2), 0) for _ in range(nb)]
    if initial is not None:
        mu0 = mu_analysis(up.closed_loop(initial), s_complex, omega, lower=False)
        d0, w0 = mu0.scales(), (mu0.upper / mu0.peak) ** weight_power
        fits = [fit_scale(omega[mask], d0[mask, i], 0, weight=w0[mask]) for i in range(nb)]
    steps = []
    for it in range(iterations):
        Ps = scaled_plant(up, fits)
        incumbent = math.nan
        if steps:                       # the previous controller on this K-step's problem
            incumbent = _sigma_peak(_shifted(Ps, shift).lft(_shifted(steps[-1].K, shift),
                                                             up.ncon, up.nmeas), omega)
        K, g_opt, g = _k_step(_shifted(Ps, shift), factor, up)
        K = _shifted(K, -shift)
        N = up.closed_loop(K)
        if N.nstates and np.linalg.eigvals(np.asarray(N.A)).real.max() >= 0:
            raise RuntimeError(f"D-K iteration {it + 1}: the K-step's closed loop is unstable "
                               f"(SB10AD's controller on an ill-conditioned scaled plant)")
        mu = mu_analysis(N, s_complex, omega, lower=False, name=f"iteration {it + 1}")
        steps.append(DKStep(g_opt, g, _sigma_peak(Ps.lft(K, up.ncon, up.nmeas), omega), mu, K,
                            tuple(f.order for f in fits),
                            tuple(f.rms_log_error for f in fits), incumbent))
        if it + 1 < iterations:
            d = mu.scales()
            wgt = (mu.upper / mu.peak) ** weight_power
            fits = [fit_scale(omega[mask], d[mask, i], orders[i], weight=wgt[mask],
                              shift=1.1 * shift) for i in range(nb)]
    best = int(np.argmin([s.mu.peak for s in steps]))
    mixed_res = None
    if mixed and up.uncertainty.n_real:
        mixed_res = mu_analysis(up.closed_loop(steps[best].K), up.structure, omega,
                                lower=True, name="best loop, mixed")
    return DKResult(up, steps, best, mixed_res, omega, float(shift), float(factor),
                    initial is not None)


def _example_plant() -> UncertainPlant:
    """A first-order plant with a multiplicative input uncertainty (doctests)."""
    import control

    s = control.tf("s")
    G = control.ss(1 / (s + 1))
    wp = control.ss(0.5 * (s / 2 + 1) / (s + 0.02))
    wi = control.ss((s + 0.2) / (0.5 * s + 1))
    # inputs (w_D, d, u), outputs (z_D = wi u, e = wp (G (u + w_D) + d), y = -(G (u + w_D) + d))
    Gs = control.ss(G.A, np.hstack([G.B, np.zeros((1, 1)), G.B]),
                    np.vstack([np.zeros((1, 1)), G.C, -G.C]),
                    np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]))
    W = control.append(wi, wp, control.ss([], [], [], [[1.0]]))
    return UncertainPlant(control.series(Gs, W), [Block.complex(name="input")], 1, 1)


def _example_result() -> DKResult:
    """A two-iteration D-K run on :func:`_example_plant` (doctests)."""
    return dk_iteration(_example_plant(), np.logspace(-3, 3, 41), iterations=2, order=1)
