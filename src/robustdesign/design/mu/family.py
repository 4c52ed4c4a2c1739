"""Mu-synthesis over a box of the user's own plant: the cover, the uncertain plant, D-K.

The route of MATLAB's ``ucover`` + ``musyn`` (Skogestad & Postlethwaite,
*Multivariable Feedback Control*, 2nd ed. 2005, sec. 7.4.3 and 8.10-8.12):

1. the box (:meth:`UncertaintyBox.from_model`) is covered by a lumped
   multiplicative input uncertainty ``P = P0 (1 + W Delta)`` about the
   nominal sampled plant (:func:`.cover.multiplicative_cover`, S&P eq.
   7.25-7.26);
2. the generalized plant is ``hinf``'s mixed-sensitivity one on ``P0``
   (:func:`robustdesign.design.hinf.generalized_plant`: the same weights,
   the exact bilinear w-plane of the sampled plant with its delay, integral
   action ``WI`` in the controller), with the uncertainty channel added at
   the plant input::

       u_p = u + w_D + W_d d,      z_D = W u,      w_D = Delta z_D

   inputs ``(w_D, d, v, n, u0)``, outputs ``(z_D, e_z, e_u[, e_t], y_m)``, one
   full complex scalar block (S&P sec. 7.4.3's ``w_I = W`` at the input);
3. D-K iteration (:func:`.dk.dk_iteration`) minimizes the robust
   performance bound ``sup_omega mu(F_l(P, K))`` over ``diag(Delta,
   Delta_perf)`` (S&P sec. 8.10, Theorem 8.7); the controller is ``C = -WI
   K0`` mapped back by Tustin at ``h`` (the exact inverse of the w-plane),
   optionally reduced by balanced truncation.

Robust stability over the cover is ``|W T| < 1`` at every frequency, ``T``
the nominal complementary sensitivity at the plant input (S&P eq. 7.33, the
small-gain theorem); robust performance is the bound below 1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..._tolerances import DT_RTOL
from ..hinf import MixedSensitivitySpec, checked_weights, w_plane, weight_blocks
from ..result import (Check, DesignBound, DesignError, DesignResult, Verification,
                      reduction_check)
from .cover import MultiplicativeCover, multiplicative_cover
from .dk import DKResult, UncertainPlant, dk_iteration
from .structure import Block, BlockStructure

__all__ = ["MuFamilyDesign", "MuFamilyResult", "own_uncertain_plant", "design_mu_family",
           "discrete_loop", "MU_RTOL"]

#: The robust-performance bound recomputed by :meth:`MuFamilyResult.verify` must agree
#: with the claimed one to this relative tolerance.
MU_RTOL = 0.01


@dataclass(frozen=True)
class MuFamilyDesign:
    """Spec of the method ``mu`` on a box of the user's own plant (:func:`design_mu_family`).

    Attributes
    ----------
    target : {"C1", "C2"}
    box : ModelBox
        The uncertain plant (:meth:`UncertaintyBox.from_model`), at the family's ``h``.
    weights : MixedSensitivitySpec
        ``hinf``'s weights (``Wp`` on 1e3 times the undelayed output, as
        ``hinf`` weighs a plant of one's own; ``Wu``, ``Wn``, ``Wd``, ``Wv``,
        ``Wt``, ``integral`` or ``WI``, ``shift``, ``factor``); the arm's
        spring channels and ``gamma_max`` are not used.
    member : str, optional
        The family member to design on (``P0`` of the cover); default the
        box's nominal point.
    cover_order, cover_margin, cover_samples, cover_grid
        :func:`.cover.multiplicative_cover`'s ``order``, ``margin``,
        ``samples`` (Sobol' points beside the corners) and ``n_grid``.
    iterations, scale_order : int
        D-K iterations and the order of the fitted D scale.
    order : int or None
        Balanced truncation of the controller (None keeps the full order).
    n_grid : int
        Frequencies of the mu-step (log-spaced from the cover's first to
        0.99 x Nyquist, mapped to the w-plane).
    """

    target: str
    box: object
    weights: MixedSensitivitySpec
    member: str | None = None
    cover_order: int = 2
    cover_margin: float = 1.05
    cover_samples: int = 32
    cover_grid: int = 600
    iterations: int = 2
    scale_order: int = 1
    order: int | None = None
    n_grid: int = 60

    def __post_init__(self):
        from ...analysis.model_box import ModelBox

        if self.target not in ("C1", "C2"):
            raise ValueError(f"target must be 'C1' or 'C2', got {self.target!r}")
        if not isinstance(self.box, ModelBox):
            raise ValueError(f"box must be a ModelBox (UncertaintyBox.from_model), got "
                             f"{type(self.box).__name__}")
        if not isinstance(self.weights, MixedSensitivitySpec):
            raise ValueError(f"weights must be a MixedSensitivitySpec, got "
                             f"{type(self.weights).__name__}")
        for name, low in (("iterations", 1), ("scale_order", 0), ("n_grid", 10),
                          ("cover_samples", 0), ("cover_order", 0), ("cover_grid", 20)):
            v = getattr(self, name)
            if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= low):
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        m = self.cover_margin
        if not (isinstance(m, (int, float)) and math.isfinite(m) and m >= 1):
            raise ValueError(f"cover_margin must be a finite number >= 1, got {m!r}")
        if self.order is not None and not (isinstance(self.order, (int, np.integer))
                                           and self.order >= 1):
            raise ValueError(f"order must be a positive integer or None, got {self.order!r}")


def _interconnection(member, W: dict, cover: MultiplicativeCover, integral: bool = True):
    """The w-plane generalized plant of the module docstring (step 2).

    With ``integral=False`` the control input drives the plant directly
    (``WI`` left out): the plant a discrete controller ``u = C e`` closes as
    ``u = -C_w y_m``.
    """
    import control

    from ..hinf.mixsyn import channel_plant

    G = channel_plant(member, [0.0, 0.0, 0.0])            # (up, vp) -> (y, z [x 1e3]), w-plane
    blocks = weight_blocks(W)
    if not integral:
        blocks[0] = control.ss([], [], [], [[1.0]], inputs="u0", outputs="u", name="WI")
    blocks += [G, control.ss(cover.weight_w, inputs="u", outputs="zD", name="W_I"),
               control.summing_junction(["u", "wD", "dd"], "up", name="sum_u"),
               control.summing_junction(["y", "nn"], "y_m", name="sum_y")]
    errors = ["e_z", "e_u"]
    if "Wt" in W:
        blocks.append(control.ss(W["Wt"], inputs="y", outputs="e_t", name="Wt"))
        errors.append("e_t")
    inputs, outputs = ["wD", "d", "v", "n", "u0"], ["zD", *errors, "y_m"]
    return control.interconnect(blocks, inplist=inputs, outlist=outputs, inputs=inputs,
                                outputs=outputs, name="P"), len(errors)


#: The uncertainty of the cover: one full complex scalar (``w_D = Delta z_D``).
STRUCTURE = BlockStructure([Block.complex(name="input multiplicative")])


def own_uncertain_plant(member, weights: MixedSensitivitySpec,
                        cover: MultiplicativeCover) -> UncertainPlant:
    """The :class:`.dk.UncertainPlant` of the module docstring on ``member`` (``P0``).

    Examples
    --------
    >>> import control
    >>> from robustdesign.design.mu.cover import _example
    >>> from robustdesign.design.weights import constant, high_pass
    >>> c = _example()
    >>> w = MixedSensitivitySpec(constant(1e-3), high_pass(1e-2, 50.0, 10.0), integral=0.5)
    >>> up = own_uncertain_plant(c.nominal, w, c)
    >>> up.uncertainty.m_shape, up.n_exogenous, up.n_errors
    ((1, 1), 3, 2)
    """
    W = _weights(weights)
    P, n_errors = _interconnection(member, W, cover)
    return UncertainPlant(P, STRUCTURE, 3, n_errors)


def _weights(weights: MixedSensitivitySpec) -> dict:
    """``checked_weights`` of ``weights``, a bad weight as a :class:`DesignError`."""
    from ..weights import WeightError

    if weights.stiffness_radius or weights.arm_stiffness:
        raise DesignError("mu on a plant of your own: stiffness_radius and arm_stiffness "
                          "are the four-mass arm's spring channels; the box's cover is the "
                          "uncertainty here (leave them 0)")
    try:
        return checked_weights(weights)
    except WeightError as exc:
        raise DesignError(f"mu: bad weights: {exc}") from exc


def _w_grid(cover: MultiplicativeCover, n: int, top: float = 0.99) -> np.ndarray:
    """``n`` w-plane frequencies of the discrete ones log-spaced to ``top`` x Nyquist."""
    h = cover.h
    omega = np.logspace(np.log10(cover.omega[0]), np.log10(top * np.pi / h), n)
    return 2 / h * np.tan(omega * h / 2)


def _final_loop(member, weights, cover, ctrl):
    """``F_l(P, -C_w)`` of the discrete controller on the plant without ``WI``."""
    import control

    P, _ = _interconnection(member, _weights(weights), cover, integral=False)
    Cw = control.ss(*w_plane(ctrl.A, ctrl.B, ctrl.C, ctrl.D, cover.h))
    return P.lft(-Cw, nu=1, ny=1)


def _complementary(ctrl, member, omega) -> np.ndarray:
    """``|T| = |L / (1 + L)|``, ``L = C P0`` at ``e^{j omega h}`` (delay included)."""
    L = ctrl.freqresp(omega) * member.freqresp(omega)
    return np.abs(L / (1 + L))


@dataclass(frozen=True, eq=False)
class MuFamilyResult(DesignResult):
    """A mu design over a box of the user's plant (:func:`design_mu_family`).

    Besides :class:`DesignResult`'s fields: ``cover`` (the
    :class:`.cover.MultiplicativeCover`), ``dk`` (the :class:`.dk.DKResult`),
    ``full`` (the controller before reduction), ``reduction``, ``spec``,
    ``nominal`` (``P0``), ``level`` (the shipped controller's complex-mu
    analysis on the design grid refined at its loop's poles, w-plane
    frequencies: :attr:`bound`), ``t_nominal`` (``|T|`` on the cover's grid).
    """

    cover: MultiplicativeCover = None
    dk: DKResult = None
    full: object = None
    reduction: object = None
    spec: MuFamilyDesign = None
    nominal: object = None
    level: object = None
    t_nominal: np.ndarray = field(default=None, repr=False)

    @property
    def bound(self) -> DesignBound:
        """The robust-performance level of the shipped controller.

        Examples
        --------
        >>> isinstance(MuFamilyResult.bound, property)
        True
        """
        return DesignBound("mu", float(self.level.peak), "sup over frequency (the design "
                           "grid refined at the loop's poles) of the complex-mu upper bound "
                           "of the weighted loop over the box's multiplicative cover (robust "
                           "performance when below 1)")

    @property
    def robust_stability_peak(self) -> float:
        """``max |W T|`` on the cover's grid (robust stability when below 1, S&P eq. 7.33).

        Examples
        --------
        >>> isinstance(MuFamilyResult.robust_stability_peak, property)
        True
        """
        return float((self.cover.magnitude(self.cover.omega) * self.t_nominal).max())

    def verify(self, family=None, n_grid: int = 4000, fresh: int = 64) -> Verification:
        """Re-check by independent means (a ``design.result.Verification``).

        (a) Every member of ``family`` and every corner of the box stable:
        python-control's closed-loop poles of ``control.feedback`` of the
        controller and the sampled member with its delay (``u = C e``,
        ``e = -y``); (b) the small-gain condition ``|W T| < 1`` on a grid of
        ``n_grid`` points to Nyquist with the nominal loop's pole frequencies
        (the members' own frequency responses, not the w-plane plant);
        (c) the robust-performance mu recomputed by :func:`.analysis.mu_analysis`
        on the *discrete* weighted loop built afresh by python-control (the
        weights mapped by its Tustin, ``W(z)`` of the cover, the shipped
        controller), on a grid three times the design's, refined: within
        :data:`MU_RTOL` of :attr:`bound`; (d) the cover re-checked on
        ``fresh`` uniform points of the box (seed 1, none of the fit's); (e)
        with a reduction, its error bound on a grid (``result.reduction_check``).
        """
        from ...threads import one_blas_thread

        with one_blas_thread():
            checks = self._stability_checks(family)
            checks.append(self._small_gain_check(n_grid))
            checks.append(self._mu_check())
            box = self.spec.box
            worst = self.cover.covers(box, box.sample(fresh, seed=1, method="uniform"))
            checks.append(Check(f"cover on {fresh} fresh points of the box: worst l / |W|",
                                worst, 1.0, worst <= 1.0))
        if self.reduction is not None:
            checks.append(reduction_check(self.reduction))
        return Verification("mu", tuple(checks))

    def _stability_checks(self, family) -> list[Check]:
        import control

        c = self.controller
        K = control.ss(c.A, c.B, c.C, c.D, c.dt)
        box = self.spec.box
        members = [] if family is None else [family[n] for n in self.designed_for]
        corners = [m for t in box.corners() for m in box.members(t)]
        out = []
        for kind, group in (("member", members), ("box corner", corners)):
            for m in group:
                poles = control.poles(control.feedback(K * m.discrete[0, 0], 1))
                r = float(np.abs(poles).max())
                out.append(Check(f"closed-loop poles (python-control) on {kind} {m.name}",
                                 r, 1.0, r < 1.0))
        return out

    def _small_gain_check(self, n_grid: int) -> Check:
        h, c = self.cover.h, self.controller
        A = self.nominal.closed_loop_matrix(c)
        wp = np.abs(np.angle(np.linalg.eigvals(A))) / h
        w = np.unique(np.concatenate([np.logspace(np.log10(self.cover.omega[0]),
                                                  np.log10(np.pi / h), n_grid),
                                      wp[(wp > self.cover.omega[0]) & (wp <= np.pi / h)]]))
        peak = float((self.cover.magnitude(w) * _complementary(c, self.nominal, w)).max())
        return Check("small gain max |W T| (nominal T at the plant input, dense grid)", peak,
                     1.0, peak < 1.0)

    def _mu_check(self) -> Check:
        from .analysis import mu_analysis

        N = discrete_loop(self)
        h = self.cover.h
        w = (2 / h) * np.arctan(self.dk.omega * h / 2)
        dense = np.append(np.logspace(np.log10(w.min()), np.log10(w.max()), 3 * w.size),
                          np.pi / h)
        if N.nstates and np.abs(np.linalg.eigvals(np.asarray(N.A))).max() >= 1:
            return Check("robust performance mu recomputed (discrete loop unstable)",
                         math.inf, self.bound.value, False)
        again = mu_analysis(N, self.dk.plant.structure, dense, lower=False, refine=True,
                            peak_only=True).peak
        b = self.bound.value
        return Check(f"robust performance mu recomputed (discrete loop, {dense.size} points, "
                     f"refined; within {MU_RTOL:g} of the bound {b:.6g})", again,
                     (1 + MU_RTOL) * b, abs(again - b) <= MU_RTOL * b)

    def table(self) -> str:
        """The design's figures, then the cover's and the D-K iteration's tables."""
        return "\n".join([super().table(), self.cover.table(), self.dk.table()])

    def plot(self, fig=None):
        """The cover, ``1/|T|`` and mu (:func:`robustdesign.plotting.mu.plot_mu_family`)."""
        from ...plotting.mu import plot_mu_family

        return plot_mu_family(self, fig)


def discrete_loop(result: MuFamilyResult):
    """The weighted loop of ``result`` in discrete time, built by python-control alone.

    The sampled nominal member with its delay (``z`` output x 1e3 as in the
    w-plane plant), each continuous weight mapped by python-control's Tustin
    (the exact inverse of the w-plane), ``W(z)`` of the cover and the shipped
    controller ``u = -C y_m``: inputs ``(w_D, d, v, n)``, outputs ``(z_D, e_z,
    e_u[, e_t])``.  The check of :meth:`MuFamilyResult.verify` (c).
    """
    import control

    h, c = result.cover.h, result.controller
    W = _weights(result.spec.weights)
    m = result.nominal.discrete
    G = control.ss(m.A, m.B[:, [0, 2]], np.diag([1.0, 1e3]) @ m.C, m.D[:, [0, 2]], h,
                   inputs=["up", "vp"], outputs=["y", "z"], name="G")

    def disc(name, i, o):
        return control.ss(control.c2d(control.ss(W[name]), h, "tustin"), inputs=i, outputs=o,
                          name=name)

    blocks = [G, disc("Wp", "z", "e_z"), disc("Wu", "u", "e_u"), disc("Wd", "d", "dd"),
              disc("Wv", "v", "vp"), disc("Wn", "n", "nn"),
              control.ss(result.cover.weight, inputs="u", outputs="zD", name="W_I"),
              control.ss(c.A, c.B, -c.C, -c.D, h, inputs="y_m", outputs="u", name="C"),
              control.summing_junction(["u", "wD", "dd"], "up", name="sum_u", dt=h),
              control.summing_junction(["y", "nn"], "y_m", name="sum_y", dt=h)]
    outputs = ["zD", "e_z", "e_u"]
    if "Wt" in W:
        blocks.append(disc("Wt", "y", "e_t"))
        outputs.append("e_t")
    return control.interconnect(blocks, inplist=["wD", "d", "v", "n"], outlist=outputs,
                                name="N")


def _nominal(family, spec: MuFamilyDesign):
    if spec.member is None:
        return None
    try:
        return family[spec.member]
    except KeyError as exc:
        raise DesignError(f"mu {spec.target}: {exc.args[0] if exc.args else exc}") from None


def design_mu_family(family, spec: MuFamilyDesign, *, progress=None) -> MuFamilyResult:
    """Mu-synthesis of ``spec.target`` over ``spec.box`` (module docstring).

    Promised, and verified, on every member of ``family`` the target must
    stabilize (on a family of one's own plant: every member) and on the
    box's corners.  Deterministic (fixed seeds, one BLAS thread).

    Raises
    ------
    DesignError
        A sample time other than the family's, a member the family lacks, the
        arm's spring channels in the weights, a box the cover cannot
        represent (:class:`.cover.CoverError`), an infeasible synthesis.
    """
    import control

    from ...analysis.convert import balanced_truncation, c2d
    from ...threads import one_blas_thread
    from ..method import target_members

    box, say = spec.box, progress or (lambda text: None)
    if any(abs(m.h - box.h) > DT_RTOL * box.h for m in family):
        raise DesignError(f"mu {spec.target}: the box samples at h = {box.h:g} s, the family "
                          f"at {family[0].h:g} s")
    W = _weights(spec.weights)
    with one_blas_thread():
        cover = multiplicative_cover(box, spec.cover_order, n_grid=spec.cover_grid,
                                     margin=spec.cover_margin, samples=spec.cover_samples,
                                     shift=1.1 * spec.weights.shift,
                                     nominal=_nominal(family, spec))
        say(f"mu {spec.target}: cover of order {cover.order}, largest relative error "
            f"{cover.errors.max():.4g}, margin {cover.margin:g}")
        P0 = cover.nominal
        up = own_uncertain_plant(P0, spec.weights, cover)
        dk = dk_iteration(up, _w_grid(cover, spec.n_grid), iterations=spec.iterations,
                          order=spec.scale_order, factor=spec.weights.factor,
                          shift=spec.weights.shift, mixed=False)
        name = f"mu {spec.target}"
        full = c2d(-control.series(dk.K, W["WI"]), box.h, "tustin", name=name)
        reduction, ctrl = None, full
        if spec.order is not None and spec.order < full.order:
            reduction = balanced_truncation(full, spec.order, name=name)
            ctrl = reduction.controller
        level = _level(P0, spec, cover, ctrl, dk)
    info = {"design model (P0)": P0.name, "box": box.name,
            "cover order / margin": f"{cover.order} / {cover.margin:g}",
            "mu per iteration": ", ".join(f"{v:.4g}" for v in dk.mu_per_iteration),
            "robust performance mu (D-K, full order)": dk.bound,
            "robust performance mu (shipped, refined grid)": level.peak,
            "scale order": spec.scale_order, "order (full)": full.order, "order": ctrl.order}
    res = MuFamilyResult("mu", ctrl, info, cover=cover, dk=dk, full=full, reduction=reduction,
                         spec=spec, nominal=P0, level=level,
                         t_nominal=_complementary(ctrl, P0, cover.omega),
                         designed_for=tuple(target_members(family, spec.target).names))
    info["robust stability max |W T| (cover grid)"] = res.robust_stability_peak
    say(f"mu {spec.target}: order {ctrl.order}, mu {level.peak:.4g}, max |W T| "
        f"{res.robust_stability_peak:.4g}")
    return res


def _level(P0, spec, cover, ctrl, dk):
    """The shipped controller's mu analysis (:attr:`MuFamilyResult.level`)."""
    from .analysis import mu_analysis

    N = _final_loop(P0, spec.weights, cover, ctrl)
    if N.nstates and np.linalg.eigvals(np.asarray(N.A)).real.max() >= 0:
        raise DesignError(f"mu {spec.target}: the shipped controller (order {ctrl.order}) "
                          "leaves the nominal weighted loop unstable; keep a higher order")
    return mu_analysis(N, dk.plant.structure, dk.omega, lower=False, refine=True,
                       name="robust performance level", peak_only=True)
