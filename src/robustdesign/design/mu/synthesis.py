"""Mu-synthesis of a benchmark controller: D-K iteration on the uncertain sampled plant.

The generalized plant is :mod:`robustdesign.design.hinf`'s (the same
weights, the same exact bilinear w-plane of the sampled plant with its
delay, integral action ``WI`` in the controller, a prescribed degree of
stability), with the plant replaced by the LFT of the box's factors
(:class:`.four_mass.FourMassLFT`, sampled with its uncertainty channels)::

    inputs  (w_Delta, d, v, n, u0)      outputs (z_Delta, e_z, e_u[, e_t], y_m)

and ``Delta = diag(delta_i I)``, one real scalar per factor.  The D-K
iteration (:func:`.dk.dk_iteration`) minimizes the robust performance
bound ``sup mu(F_l(P, K0))`` over the structure ``diag(Delta, Delta_perf)``
(real blocks treated as complex in the iteration; the mixed bound of the
best loop reported beside it).  The controller comes back as in
``hinf_mixsyn``: ``C = -WI K0``, Tustin at h, balanced truncation to the
chosen order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..hinf import MixedSensitivitySpec, checked_weights, w_plane, weight_blocks
from ..method import Method
from ..reproduce import Reproducibility
from ..result import DesignResult
from ..shipped import shipped_specs
from .dk import DKResult, UncertainPlant, dk_iteration
from .family import MuFamilyDesign
from .four_mass import FourMassLFT, as_factor, robust_stability_loop
from .structure import Block, BlockStructure, StructureError

__all__ = ["MuSpec", "MuResult", "uncertain_plant", "mu_synthesis", "mu_design_from"]


@dataclass(frozen=True)
class MuSpec:
    """What :func:`mu_synthesis` designs for.

    Attributes
    ----------
    weights : MixedSensitivitySpec
        Performance weights, ``integral``, ``shift`` and ``factor`` as in
        :func:`robustdesign.design.hinf.hinf_mixsyn` (its spring channels and
        ``gamma_max`` are not used: the uncertainty is the box's).
    factors : tuple
        ``(name, lower, upper)`` factor ranges (or ``UncertainFactor``); the
        ``k1`` factor multiplies the design slope ``k1``.
    k1 : float
        Design gear slope (Nm/rad).
    iterations, order : int
        D-K iterations and the order of every fitted scale.
    n_grid : int
        Frequency points of the mu-step (log-spaced to 0.95 x Nyquist, mapped
        to the w-plane).
    gain : float, optional
        A loop-gain factor ``g > 1`` the loop must tolerate (2.5 for the
        benchmark's gain check), as one more real block: ``w = delta z``,
        ``z = r u_c``, ``u_c = u + w``, ``r = 1 - 1/g``, and ``w`` enters the
        plant input once more, ``u_p = u_c + w``, so ``u_p = u (1 + r delta) /
        (1 - r delta)``: gains in ``[(1 - r)/(1 + r), (1 + r)/(1 - r)]``
        (0.25 to 4 for ``g = 2.5``), which holds ``[1/(2 - 1/g), g]`` with
        room; the nominal gain 1 at ``delta = 0``.
    """

    weights: MixedSensitivitySpec
    factors: tuple
    k1: float
    iterations: int = 3
    order: int = 0
    n_grid: int = 100
    gain: float | None = None


def uncertain_plant(bench, spec: MuSpec) -> tuple[UncertainPlant, FourMassLFT]:
    """The w-plane generalized plant of the module docstring, and its LFT.

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> from robustdesign.design.weights import constant, high_pass
    >>> w = MixedSensitivitySpec(constant(1.0), high_pass(0.1, 40.0, 8.0), shift=2.0)
    >>> up, lft = uncertain_plant(load_benchmark(), MuSpec(w, (("k1", 0.5, 1.5),), 58.35))
    >>> up.uncertainty.m_shape, up.n_exogenous, up.n_errors
    ((1, 1), 3, 2)
    """
    import control

    factors = tuple(as_factor(f) for f in spec.factors)
    if not factors:
        raise StructureError("the box has no uncertain parameter: mu-synthesis needs one")
    lft = FourMassLFT.build(bench, factors, spec.k1)
    W = checked_weights(spec.weights)
    P = lft.sampled(bench.h)
    nw = lft.Bw.shape[1]
    cols = list(range(nw)) + [nw, nw + 2]                     # (w_Delta, u, v)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    B, D = B[:, cols], D[:, cols]
    C, D = C.copy(), D.copy()
    C[nw + 1] *= 1e3                                          # tool position in mm
    D[nw + 1] *= 1e3
    wD = [f"wD{i}" for i in range(nw)]
    zD = [f"zD{i}" for i in range(nw)]
    G = control.ss(*w_plane(A, B, C, D, bench.h), inputs=wD + ["up", "vp"],
                   outputs=zD + ["y", "z"], name="G")
    blocks = [G, *weight_blocks(W),
              control.summing_junction(["uc", "wg", "dd"], "up", name="sum_u"),
              control.summing_junction(["y", "nn"], "y_m", name="sum_y")]
    r = 0.0
    if spec.gain is not None:
        g = float(spec.gain)
        if not (np.isfinite(g) and g > 1):
            raise StructureError(f"gain must be a loop-gain factor > 1, got {spec.gain!r}")
        r = 1.0 - 1.0 / g
    blocks.append(control.summing_junction(["u", "wg"], "uc", name="gain"))
    if spec.gain is None:
        blocks.append(control.ss([], [], [], [[0.0]], inputs="u", outputs="wg", name="nog"))
    else:
        blocks.append(control.ss([], [], [], [[r]], inputs="uc", outputs="zg", name="gain_r"))
    errors = ["e_z", "e_u"]
    if "Wt" in W:
        blocks.append(control.ss(W["Wt"], inputs="y", outputs="e_t", name="Wt"))
        errors.append("e_t")
    extra_in, extra_out, structure = [], [], list(lft.structure.blocks)
    if spec.gain is not None:
        extra_in, extra_out = ["wg"], ["zg"]
        structure.append(Block.real("gain"))
    Pg = control.interconnect(blocks, inplist=wD + extra_in + ["d", "v", "n", "u0"],
                              outlist=zD + extra_out + errors + ["y_m"], name="P")
    return UncertainPlant(Pg, BlockStructure(structure), 3, len(errors)), lft


@dataclass(frozen=True, eq=False)
class MuResult(DesignResult):
    """A mu-synthesis design (see :func:`mu_synthesis`).

    Besides :class:`DesignResult`'s fields: ``dk`` (the :class:`.dk.DKResult`),
    ``full`` (the discrete controller before reduction), ``lft``, ``spec``,
    ``reduction`` (``convert.Reduction`` or None), ``h``, ``level`` (the
    kept D-K loop's complex-mu analysis on the design grid refined at the
    loop's pole frequencies, :meth:`with_level`; None until computed).
    """

    dk: DKResult = None
    full: object = None
    lft: FourMassLFT = None
    spec: MuSpec = None
    reduction: object = None
    h: float = math.nan
    level: object = None

    def with_level(self) -> "MuResult":
        """This result with :attr:`level` computed (the registered method's designs).

        The D-K iteration's own figure is the peak on its design grid, which
        can pass between the sharp peaks of lightly damped modes; the level
        adds the loop's pole frequencies to the grid (``analysis.refined_grid``).

        Examples
        --------
        The refined grid holds the design grid, so the level is at least the
        iteration's figure, and it is what the result reports:

        >>> from robustdesign.analysis.family import PlantFamily
        >>> r = design_mu(PlantFamily.from_benchmark(sets=("nom",)), _quick())
        >>> bool(r.level.peak >= r.dk.bound), r.bound.value == r.level.peak
        (True, True)
        """
        from ...threads import one_blas_thread
        from .analysis import mu_analysis

        with one_blas_thread():
            N = self.dk.plant.closed_loop(self.dk.K)
            level = mu_analysis(N, self.dk.plant.structure.as_complex(), self.dk.omega,
                                lower=False, refine=True, name="robust performance level",
                                peak_only=True)
        info = dict(self.info)
        info["robust performance mu (refined grid)"] = level.peak
        return replace(self, level=level, info=info)

    @property
    def bound(self):
        """The robust performance level (a ``design.result.DesignBound``).

        Examples
        --------
        >>> isinstance(MuResult.bound, property)
        True
        """
        from ..result import DesignBound

        if self.level is None:
            return DesignBound("mu", float(self.dk.bound), "sup over the D-K iteration's grid "
                               "of the complex-mu upper bound of the weighted loop over the "
                               "box (robust performance when below 1)")
        return DesignBound("mu", float(self.level.peak), "sup over frequency (the design "
                           "grid refined at the loop's poles) of the complex-mu upper bound "
                           "of the weighted loop over the box (robust performance when "
                           "below 1)")

    def box_margin(self, box: str = "M2", certificate=None, budget: int = 20000):
        """The proven robust-stability margin of :attr:`controller` over a box of the definition.

        Not the D-K iteration's grid figure: the zero-exclusion certificate of
        the sampled loop (:mod:`robustdesign.analysis.box_certificate`), over
        all frequencies and the whole box.  With ``certificate`` (a stored
        ``BoxCertificate`` or a path to one) it is checked in full and the
        margin it proves is returned; without one, a certificate of the box
        itself (scale 1) is searched with ``budget`` items per gear segment.

        Returns
        -------
        (float or None, str)
            The scale of the box proven stable (``>= 1``: the whole box), or
            None, and one line saying what was checked or why nothing is proven.
        """
        from ...analysis.box_certificate import find_certificate, load_certificate
        from ...analysis.uncertainty import UncertaintyBox

        ubox = UncertaintyBox.from_benchmark(set=box)
        if certificate is not None:
            cert = (certificate if hasattr(certificate, "margin_for")
                    else load_certificate(certificate))
            scale, check = cert.margin_for(self.controller, ubox)
            if scale is None:
                return None, f"not proven: {check.reason}"
            return scale, f"proven stable over {box} x{scale:.4g} ({check.reason})"
        cert, info = find_certificate(self.controller, ubox, 1.0, budget=budget)
        if cert is None:
            return None, f"not proven over {box}: {info['reason']}"
        return 1.0, f"proven stable over {box} ({cert.items} items)"

    def verify(self, family=None):
        """Re-check by independent means (a ``design.result.Verification``).

        The D-K loop closed again and its mu upper bound recomputed on a grid
        three times as dense as the design's, refined at the loop's poles, with
        every point's certificate checked (:meth:`.dk.DKResult.recheck`): at
        most 1 % above :attr:`bound`;
        the shipped (reduced) controller's sampled loop at the box's centre
        stable; with ``family``, the members in ``designed_for`` stable.

        Examples
        --------
        >>> isinstance(MuResult.verify, object)
        True
        """
        from ..result import Check, Verification, stability_checks

        from ...threads import one_blas_thread

        w = self.dk.omega
        dense = np.logspace(np.log10(w.min()), np.log10(w.max()), 3 * w.size)
        with one_blas_thread():
            peak, certified, stable = self.dk.recheck(dense)
        N = robust_stability_loop(self.lft, self.controller, self.h)
        radius = float(np.abs(np.linalg.eigvals(np.asarray(N.A))).max())
        bound = self.bound.value
        checks = [Check("mu upper bound recomputed (3x denser grid, refined)", peak,
                        1.01 * bound, bool(stable and peak <= 1.01 * bound)),
                  Check("every grid point's (D, G) certificate", float(certified), 1.0,
                        certified),
                  Check("spectral radius at the box's centre", radius, 1.0, radius < 1)]
        if family is not None:
            checks += stability_checks(self.controller, family, self.designed_for)
        return Verification("mu", tuple(checks))

    def plot(self, fig=None):
        """The mu bound per iteration (:func:`robustdesign.plotting.mu.plot_dk`)."""
        return self.dk.plot(fig)


def _w_plane_k0(ctrl, spec: MuSpec, h: float):
    """``K0`` with ``C = -WI K0`` of a discrete controller, in the w-plane."""
    import control

    sys = ctrl.to_control()
    Cw = control.ss(*w_plane(sys.A, sys.B, sys.C, sys.D, h))
    WI = checked_weights(spec.weights)["WI"]
    WIinv = control.ss(control.minreal(1 / control.tf(WI), verbose=False))
    return control.minreal(-control.series(Cw, WIinv), verbose=False)


def mu_synthesis(bench, spec: MuSpec, order: int | None = None, name: str = "mu",
                 dk: DKResult | None = None, initial=None) -> MuResult:
    """Mu-synthesis (module docstring).

    Parameters
    ----------
    bench : Benchmark
    spec : MuSpec
    order : int, optional
        Balanced truncation of the discrete controller; None keeps the full order.
    name : str
    dk : DKResult, optional
        A D-K result of the same spec to reuse (only the reduction is redone).
    initial : DiscreteController, optional
        A controller whose loop's scales start the D-K iteration
        (:func:`.dk.dk_iteration`'s ``initial``), e.g. a simpler design.

    Returns
    -------
    MuResult

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> from robustdesign.design.weights import constant, high_pass
    >>> w = MixedSensitivitySpec(constant(1.0), high_pass(0.1, 40.0, 8.0), integral=3.0,
    ...                          shift=2.0, Wn=1e-3)
    >>> r = mu_synthesis(load_benchmark(), MuSpec(w, (("k1", 0.8, 1.2),), 58.35,
    ...                                           iterations=1, n_grid=30))
    >>> r.controller.dt, len(r.dk.steps)
    (0.0005, 1)
    """
    import control

    from ...analysis.convert import balanced_truncation, c2d
    from ...threads import one_blas_thread

    with one_blas_thread():         # the same digits whatever the machine's BLAS threads
        up, lft = uncertain_plant(bench, spec)
        if dk is None:
            omega_d = np.logspace(-1, np.log10(0.95 * np.pi / bench.h), spec.n_grid)
            omega_w = 2.0 / bench.h * np.tan(omega_d * bench.h / 2)
            K_init = None if initial is None else _w_plane_k0(initial, spec, bench.h)
            dk = dk_iteration(up, omega_w, iterations=spec.iterations, order=spec.order,
                              factor=spec.weights.factor, shift=spec.weights.shift,
                              mixed=False, initial=K_init)
        WI = checked_weights(spec.weights)["WI"]
        Kc = -control.series(dk.K, WI)
        full = c2d(Kc, bench.h, "tustin", name=name)
        reduction, ctrl = None, full
        if order is not None and order < full.order:
            reduction = balanced_truncation(full, order, name=name)
            ctrl = reduction.controller
    info = {"design slope k1 [Nm/rad]": float(spec.k1),
            "factors": ", ".join(f.name for f in lft.factors),
            "loop gain tolerated (design)": spec.gain if spec.gain is not None else "-",
            "mu per iteration": ", ".join(f"{m:.4g}" for m in dk.mu_per_iteration),
            "mu of the kept controller per iteration": ", ".join(
                f"{m:.4g}" for m in dk.bound_per_iteration),
            "monotone": dk.monotone_note,
            "robust performance mu (best)": dk.bound,
            "scale order": spec.order, "order (full)": full.order, "order": ctrl.order}
    return MuResult("mu", ctrl, info, dk=dk, full=full, lft=lft, spec=spec,
                    reduction=reduction, h=bench.h)


@dataclass(frozen=True)
class MuDesign:
    """The registered method's spec: a target, its :class:`MuSpec`, the order.

    Attributes
    ----------
    target : {"C1", "C2"}
    spec : MuSpec
    order : int or None
        Balanced truncation of the controller (None: full order).
    initial : HinfStart or None
        An H-infinity design (:class:`.weights.HinfStart`) whose loop's scales
        start the D-K iteration (None: unit scales).
    """

    target: str
    spec: MuSpec
    order: int | None = None
    initial: object = None


def design_mu(family, spec, *, partner=None, bench=None, progress=None):
    """The registered entry point: :func:`mu_synthesis` of ``spec`` for its target.

    ``family`` gives the members the controller promises stable (Mnom's for
    C1, all for C2); the design model itself is the box's LFT of the spec.
    A :class:`.family.MuFamilyDesign` spec designs over a box of the user's
    own plant instead (:func:`.family.design_mu_family`: its multiplicative
    cover, no benchmark).

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> r = design_mu(PlantFamily.from_benchmark(sets=("nom",)), _quick())
    >>> r.designed_for[0], r.controller.dt
    ('nom / k1=16.7', 0.0005)
    """
    from dataclasses import replace as _replace

    from ...benchmark.definition import load_benchmark
    from ..method import target_members
    from .family import design_mu_family

    if isinstance(spec, MuFamilyDesign):
        return design_mu_family(family, spec, progress=progress)
    bench = bench or load_benchmark()
    initial = None if spec.initial is None else spec.initial.controller(bench)
    res = mu_synthesis(bench, spec.spec, order=spec.order, name=f"mu {spec.target}",
                       initial=initial).with_level()
    return _replace(res, designed_for=tuple(target_members(family, spec.target).names))


#: The design gear slope of the LFT (Nm/rad), the middle of the gear curve's slopes.
DESIGN_SLOPE = 58.35


def mu_design_from(params: dict, target: str, bench=None, initial=None):
    """The registered spec (a ``synthesis.MuDesign``) of searched numbers.

    * C1: ``k1`` alone (the gear curve about its centre, ``k1_fraction`` of
      its half-width) and the loop-gain block ``gain``; three D-K iterations
      from unit scales with first-order scales; order 10;
    * C2: the M2 box (:func:`.weights.searched_factors`) and ``gain``; one D-K
      iteration from the loop of ``initial`` (a :class:`.weights.HinfStart`;
      default the shipped C2's, :func:`.weights.c2_start`) with constant
      scales; order 8.

    Examples
    --------
    >>> p = dict(kp=2.0, zero=30.0, pole=3.0, wu_dc=0.1, wu_wc=50.0, wu_hf=5.0, shift=1.5,
    ...          wn=1e-4, wt_dc=0.1, wt_wc=60.0, wt_hf=50.0, wv=1.0, alpha=0.5,
    ...          k1_fraction=0.5, box_fraction=0.5, gain=2.0, gamma_excess=0.02)
    >>> d = mu_design_from(p, "C2")
    >>> len(d.spec.factors), d.spec.gain, d.order, d.initial.member
    (12, 2.0, 8, 'nom / k1=79.17')
    >>> mu_design_from(p, "C3")
    Traceback (most recent call last):
    ...
    robustdesign.design.weights.WeightError: target must be 'C1' or 'C2', got 'C3'
    """
    from ...benchmark.definition import load_benchmark
    from ..weights import WeightError
    from .weights import MU_PARAMETERS, c2_start, searched_factors, searched_weights

    if target not in ("C1", "C2"):
        raise WeightError(f"target must be 'C1' or 'C2', got {target!r}")
    missing = [k for k in MU_PARAMETERS if k not in params]
    if missing:
        raise WeightError(f"a searched mu spec needs {', '.join(missing)}")
    bench = bench or load_benchmark()
    w = searched_weights(params)
    if target == "C1":
        f = searched_factors(bench, params, None, DESIGN_SLOPE)
        return MuDesign("C1", MuSpec(w, f, DESIGN_SLOPE, iterations=3, order=1, n_grid=60,
                                     gain=float(params["gain"])), order=10)
    f = searched_factors(bench, params, "M2", DESIGN_SLOPE)
    return MuDesign("C2", MuSpec(w, f, DESIGN_SLOPE, iterations=1, order=0, n_grid=60,
                                 gain=float(params["gain"])), order=8,
                    initial=c2_start() if initial is None else initial)


def _quick() -> MuDesign:
    """The C1 default with one K-step (D = I) on a coarse grid (the contract test)."""
    from ..shipped import shipped_specs

    c1 = shipped_specs("mu")["C1"]
    return MuDesign("C1", replace(c1.spec, iterations=1, n_grid=30))


METHOD = Method("mu", "mu-synthesis by D-K iteration on the box's LFT (real parameters "
                "as complex blocks), its own hinf-style weights", (MuDesign, MuFamilyDesign),
                design_mu, lambda: shipped_specs("mu"), _quick,
                Reproducibility(freqresp_rtol=1e-3),
                benchmark_only="its default specs build the benchmark's four-mass LFT (its "
                               "twelve factors), not a family's models; give MuFamilyDesign "
                               "specs (design.mu.family: a box of your plant, "
                               "UncertaintyBox.from_model) to design over your own plant",
                own_specs=(MuFamilyDesign,))
