"""Mixed-sensitivity H-infinity on one family member: weights, the generalized plant, the result.

The interconnection, the spring channels and the prescribed degree of stability are those
of :mod:`robustdesign.design.hinf` (its docstring).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...analysis.convert import balanced_truncation, c2d
from ...analysis.family import FamilyMember
from ...controller import DiscreteController
from ..generalized import GeneralizedPlant
from ..result import (Check, DesignBound, DesignResult, Verification, reduction_check,
                      stability_checks)
from ..weights import INTEGRATOR_TOL, WeightError, check_weight
from .synthesis import HinfError, closed_loop, hinfsyn, shift_poles, sigma_max, w_plane

__all__ = ["MixedSensitivitySpec", "checked_weights", "generalized_plant", "weight_blocks",
           "HinfResult", "hinf_mixsyn"]

#: ``integral`` within this (relative) of ``shift`` is refused: the zero of ``WI`` would lie
#: on the shifted imaginary axis, where the rank condition of ``P12`` fails.
SHIFT_RTOL = 1e-3
#: ``verify``: the grid peak of the shifted weighted loop may exceed ``gamma`` by this
#: (relative): the grid against the synthesis' bisection.
PEAK_RTOL = 1e-6


@dataclass(frozen=True)
class MixedSensitivitySpec:
    """The weights of :func:`hinf_mixsyn` (module docstring's diagram).

    Attributes
    ----------
    Wp : weight on the tool position (mm); proper, stable.
    Wu : weight on the torque (Nm); proper, stable, biproper (``D12`` must
        have full rank).
    integral : float
        ``wi`` of ``WI = (s + wi)/s`` (rad/s).
    Wd, Wv, Wn : weights on the motor torque disturbance, the tool torque
        and the noise (Wn static and non-zero: ``D21`` must have full rank).
    shift : float
        Prescribed degree of stability sigma (rad/s); every weight's poles
        must lie left of ``-sigma``.
    factor : float
        The controller is the central one for ``gamma = factor * gamma_opt``.
    gamma_max : float or None
        A bound the design must reach; a larger ``gamma_opt`` raises
        :class:`HinfError` ("infeasible weights").
    stiffness_radius : float
        ``dk`` (Nm/rad) > 0 adds the gear-stiffness uncertainty channel
        (module docstring): ``k1 = k1_member + delta dk``.
    arm_stiffness : float
        Relative radius (e.g. 0.4) of the same channels for the arm's springs
        k2 and k3: ``k_i = k_i,member (1 + delta_i arm_stiffness)``.
    Wt : weight on the motor angle (rad), optional: with the noise input it
        weighs the complementary sensitivity ``T`` (robust stability against
        multiplicative uncertainty at the measurement, S&P 2005 eq. 7.33).
    Wk : weight on that channel's input (default: high-pass ``s/(s + 2 + shift)``).
    WI : pre-compensator replacing ``(s + integral)/s`` (e.g. a loop shape of
        :func:`robustdesign.design.weights.shaping`; it must hold the pole at
        s = 0 and no pole in Re s > 0).
    """

    Wp: object
    Wu: object
    integral: float = 5.0
    Wd: object = 1.0
    Wv: object = None
    Wn: object = 1e-4
    shift: float = 0.0
    factor: float = 1.02
    gamma_max: float | None = None
    stiffness_radius: float = 0.0
    arm_stiffness: float = 0.0
    Wt: object = None
    Wk: object = None
    WI: object = None


def checked_weights(spec: MixedSensitivitySpec) -> dict:
    """The weights of ``spec`` checked, with the defaults filled in, by name.

    ``Wp``, ``Wu``, ``Wd``, ``Wv``, ``Wn``, ``Wk`` (``Wv`` and ``Wk`` default to
    ``s / (s + 2 + shift)``), ``Wt`` when given, and ``WI`` (default
    ``(s + integral) / s``); raises :class:`~robustdesign.design.weights.WeightError`
    when a weight breaks a condition of the problem (a pole not left of
    ``-shift``, ``Wu`` not biproper, ``Wn`` not a non-zero constant, ``WI``
    without its integrator).

    Examples
    --------
    >>> from robustdesign.design.weights import constant, high_pass
    >>> W = checked_weights(MixedSensitivitySpec(constant(1.0), high_pass(0.01, 300, 2)))
    >>> sorted(W)
    ['WI', 'Wd', 'Wk', 'Wn', 'Wp', 'Wu', 'Wv']
    """
    import control

    if not (np.isfinite(spec.shift) and spec.shift >= 0):
        raise WeightError(f"shift must be >= 0 rad/s, got {spec.shift!r}")
    if not (np.isfinite(spec.integral) and spec.integral > 0):
        raise WeightError(f"integral must be a positive frequency, got {spec.integral!r}")
    if abs(spec.integral - spec.shift) < SHIFT_RTOL * spec.integral:
        raise WeightError(f"integral = {spec.integral!r} equals shift: the zero of WI would lie "
                          f"on the shifted imaginary axis (rank condition of P12 fails)")
    Wv = spec.Wv if spec.Wv is not None else control.tf([1.0, 0.0], [1.0, 2.0 + spec.shift])
    out = {}
    Wk = spec.Wk if spec.Wk is not None else control.tf([1.0, 0.0], [1.0, 2.0 + spec.shift])
    for key in ("stiffness_radius", "arm_stiffness"):
        v = getattr(spec, key)
        if not (np.isfinite(v) and v >= 0):
            raise WeightError(f"{key} must be >= 0, got {v!r}")
    pairs = [("Wp", spec.Wp), ("Wu", spec.Wu), ("Wd", spec.Wd), ("Wv", Wv), ("Wn", spec.Wn),
             ("Wk", Wk)] + ([("Wt", spec.Wt)] if spec.Wt is not None else [])
    for key, W in pairs:
        W = check_weight(W, key)
        if W.nstates:
            p = np.linalg.eigvals(W.A)
            if np.any(p.real >= -spec.shift):
                raise WeightError(f"{key} has pole(s) {np.round(p[p.real >= -spec.shift], 4)}"
                                  f" not left of -shift = {-spec.shift}: the shifted problem "
                                  f"would have an unstable weight")
        out[key] = W
    if abs(out["Wu"].D[0, 0]) == 0:
        raise WeightError("Wu must be biproper (non-zero high-frequency gain): the torque "
                          "weight makes D12 full rank")
    if out["Wn"].nstates or out["Wn"].D[0, 0] == 0:
        raise WeightError("Wn must be a non-zero constant: the noise makes D21 full rank")
    if spec.WI is None:
        out["WI"] = control.ss(control.tf([1.0, spec.integral], [1.0, 0.0]))
    else:
        out["WI"] = check_weight(spec.WI, "WI", allow_integrator=True)
        if not np.any(np.abs(np.linalg.eigvals(out["WI"].A)) < INTEGRATOR_TOL):
            raise WeightError("WI must hold the integrator (a pole at s = 0)")
    return out


def generalized_plant(member: FamilyMember, spec: MixedSensitivitySpec):
    """The w-plane generalized plant of the module docstring (unshifted).

    A :class:`~robustdesign.design.generalized.GeneralizedPlant`: exogenous
    ``w = (k.., d, v, n)``, control ``u0``; errors ``z = (e_k.., e_z, e_u[, e_t])``,
    measurement ``y_m``.

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.weights import constant, high_pass
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> P = generalized_plant(m, MixedSensitivitySpec(constant(1.0), high_pass(0.01, 300, 2)))
    >>> P.ninputs, P.noutputs, P.nstates   # 9 plant + WI + Wu + Wv
    (4, 3, 12)
    >>> P.u, P.y, P.w
    (('u0',), ('y_m',), ('d', 'v', 'n'))
    """
    import control

    W = checked_weights(spec)
    radii = _spring_radii(member, spec)
    G = channel_plant(member, radii)
    blocks = [G, *weight_blocks(W),
              control.summing_junction(["u", "dd"], "up", name="sum_u"),
              control.summing_junction(["y", "nn"], "y_m", name="sum_y")]
    inputs, outputs = ["d", "v", "n", "u0"], ["e_z", "e_u", "y_m"]
    if "Wt" in W:
        blocks.append(control.ss(W["Wt"], inputs="y", outputs="e_t", name="Wt"))
        outputs = ["e_z", "e_u", "e_t", "y_m"]
    for i in reversed(range(3)):
        if radii[i]:
            blocks.append(control.ss(W["Wk"], inputs=f"k{i + 1}", outputs=f"k{i + 1}p",
                                     name=f"Wk{i + 1}"))
            inputs, outputs = [f"k{i + 1}"] + inputs, [f"e_k{i + 1}"] + outputs
    sys = control.interconnect(blocks, inplist=inputs, outlist=outputs, inputs=inputs,
                               outputs=outputs, name="P")
    return GeneralizedPlant(sys, u=("u0",), y=("y_m",))


def weight_blocks(W: dict) -> list:
    """The weights of the mixed-sensitivity interconnection as named blocks.

    ``WI: u0 -> u`` (input), ``Wp: z -> e_z``, ``Wu: u -> e_u`` (performance),
    ``Wd: d -> dd``, ``Wv: v -> vp``, ``Wn: n -> nn`` (disturbances, noise), in
    the order :func:`generalized_plant` and the mu design (:mod:`.mu.synthesis`)
    connect them.  ``W`` is the dict of :func:`checked_weights`.

    Examples
    --------
    >>> from robustdesign.design.weights import constant, high_pass
    >>> W = checked_weights(MixedSensitivitySpec(constant(1.0), high_pass(0.01, 300, 2)))
    >>> [b.name for b in weight_blocks(W)]
    ['WI', 'Wp', 'Wu', 'Wd', 'Wv', 'Wn']
    """
    import control

    signals = (("WI", "u0", "u"), ("Wp", "z", "e_z"), ("Wu", "u", "e_u"),
               ("Wd", "d", "dd"), ("Wv", "v", "vp"), ("Wn", "n", "nn"))
    return [control.ss(W[name], inputs=i, outputs=o, name=name) for name, i, o in signals]


def _spring_radii(member: FamilyMember, spec) -> list[float]:
    """Absolute radii (Nm/rad) of the three spring channels: k1's, then k2 and k3's.

    The arm's stiffnesses are read off the model's ``A = [[0, I], [-J^-1 K, .]]``
    (eq. 12): ``1/Ja1 = A[5,0]/k1``, ``k2 = A[5,2] Ja1``, ``1/Ja3 = B[7,2]``,
    ``k3 = A[7,2] Ja3``.
    """
    if not (spec.stiffness_radius or spec.arm_stiffness):   # no channel: any plant
        return [0.0, 0.0, 0.0]
    A, B, k1 = member.plant.A, member.plant.B, member.plant.k1
    k2 = A[5, 2] * k1 / A[5, 0]
    k3 = A[7, 2] / B[7, 2]
    return [spec.stiffness_radius, spec.arm_stiffness * k2, spec.arm_stiffness * k3]


def channel_plant(member: FamilyMember, radii):
    """w-plane plant: inputs (up, vp, k1p, k2p, k3p), outputs (y, z [mm], e_k1, e_k2, e_k3).

    Spring channel i (``radii[i] > 0`` only): a torque pair ``dk_i (q_{i-1} -
    q_i)`` on the two inertias the spring joins, i.e. the input column
    ``J^-1 (e_i - e_{i-1})`` (``J^-1`` from B's and A's entries), sampled with
    the plant (ZOH); output ``e_ki = dk_i (q_{i-1} - q_i)`` (undelayed).
    """
    import control
    from dataclasses import replace

    from ...analysis.family import discrete_matrices

    lp = member.plant
    A0, B0 = lp.A, lp.B
    if any(radii):                    # the four-mass arm's inertias, read off A and B
        jinv = np.array([B0[4, 0], A0[5, 0] / lp.k1, A0[6, 1] / (A0[5, 2] * lp.k1 / A0[5, 0]),
                         B0[7, 2]])
    cols, rows, names_in = [0, 2], [], ["up", "vp"]
    extra = []
    for i, dk in enumerate(radii):
        if dk:
            col = np.zeros(8)
            col[4 + i], col[5 + i] = -jinv[i], jinv[i + 1]
            extra.append(col)
            row = np.zeros(8)
            row[i], row[i + 1] = dk, -dk
            rows.append(row)
            names_in.append(f"k{i + 1}p")
    if extra:
        lp = replace(lp, B=np.column_stack([B0] + extra))
        cols += list(range(3, 3 + len(extra)))
    A, B, C, D = discrete_matrices(lp, member.h, member.delay)
    B, D = B[:, cols], D[:, cols]
    C = C.copy()
    C[1] *= 1e3                       # tool position in mm
    names = ["y", "z"] + [f"e_{n[:2]}" for n in names_in[2:]]
    if rows:
        R = np.hstack([np.array(rows), np.zeros((len(rows), C.shape[1] - 8))])
        C, D = np.vstack([C, R]), np.vstack([D, np.zeros((len(rows), D.shape[1]))])
    Aw, Bw, Cw, Dw = w_plane(A, B, C, D, member.h)
    return control.ss(Aw, Bw, Cw, Dw, inputs=names_in, outputs=names, name="G")


@dataclass(frozen=True, eq=False)
class HinfResult(DesignResult):
    """A mixed-sensitivity design (see :func:`hinf_mixsyn`).

    Besides :class:`DesignResult`'s fields: ``full`` (the discrete
    controller before reduction), ``continuous`` (its w-plane form, for
    ``u = C e``), ``K0`` (the w-plane ``u0 = K0 y_m`` controller of the
    shifted problem), ``plant`` (the unshifted generalized plant), ``spec``,
    ``gamma_opt``, ``gamma``, ``omega`` and ``weighted`` (the largest
    singular value of the unshifted weighted closed loop on the grid
    ``omega``, rad/s, true frequencies), ``reduction`` (``convert.Reduction``
    or None), ``box_rounds`` (the :class:`BoxRound` of each round of a design
    for an uncertainty box, :func:`design_hinf`; empty otherwise) and
    ``box_target`` (the radius those rounds had to reach).
    """

    full: DiscreteController = None
    continuous: object = None
    K0: object = None
    plant: object = None
    spec: MixedSensitivitySpec = None
    gamma_opt: float = math.nan
    gamma: float = math.nan
    omega: np.ndarray = field(default=None, repr=False)
    weighted: np.ndarray = field(default=None, repr=False)
    reduction: object = None
    box_rounds: tuple = ()
    box_target: float = math.nan

    @property
    def bound(self) -> DesignBound:
        """gamma of the shifted problem (the unshifted loop's peak is lower)."""
        return DesignBound("gamma", float(self.gamma), "||F_l(P(s - sigma), K0(s - sigma))||_oo, the "
                     "weighted closed loop of the shifted w-plane problem")

    def shifted_loop(self):
        """The weighted closed loop of the shifted problem, ``F_l(P(s - sigma), K0(s - sigma))``."""
        import control

        sigma, K = self.spec.shift, self.K0
        Ks = control.ss(shift_poles(np.array(K.A), sigma), K.B, K.C, K.D)
        return closed_loop(self.plant.shifted(sigma), Ks)

    def verify(self, family, n_grid: int = 3000) -> Verification:
        """gamma re-checked: the shifted weighted loop stable and its largest singular
        value below gamma on a grid (python-control's own frequency response, not the
        design's); the shipped controller stable on ``designed_for``; the truncation's
        error bound on a grid.
        """
        T = self.shifted_loop()
        stable = bool(np.all(np.linalg.eigvals(np.array(T.A)).real < 0)) if T.nstates else True
        w = np.logspace(-3, np.log10(2 / self.controller.dt * 1e3), n_grid)
        resp = np.asarray(T(1j * w))
        resp = resp.reshape(T.noutputs, T.ninputs, -1)
        peak = float(np.linalg.svd(np.moveaxis(resp, -1, 0), compute_uv=False)[:, 0].max())
        checks = [Check("shifted weighted loop stable (max Re of its poles < 0)",
                        float(stable), 1.0, stable),
                  Check("peak sigma_max of the shifted weighted loop (grid)", peak, self.gamma,
                        peak <= self.gamma * (1 + PEAK_RTOL))]
        checks += stability_checks(self.controller, family, self.designed_for)
        if self.reduction is not None:
            checks.append(reduction_check(self.reduction))
        if self.box_rounds:
            checks.append(self.box_rounds[-1].check(self.controller, self.box_target))
        return Verification(self.method, tuple(checks))

    def plot(self, fig=None):
        """Weighted closed loop against gamma (:func:`robustdesign.plotting.hinf.plot_hinf`)."""
        from ...plotting.hinf import plot_hinf

        return plot_hinf(self, fig)


def hinf_mixsyn(member: FamilyMember, spec: MixedSensitivitySpec, order: int | None = None,
                name: str = "hinf", n_grid: int = 2000) -> HinfResult:
    """Mixed-sensitivity H-infinity design on one family member.

    Parameters
    ----------
    member : FamilyMember
        The design model.
    spec : MixedSensitivitySpec
    order : int, optional
        Reduce the discrete controller by balanced truncation
        (``convert.balanced_truncation``); None keeps the full order.
    name : str
    n_grid : int
        Points of the frequency grid (log-spaced up to the Nyquist frequency)
        on which the weighted closed loop is evaluated.

    Returns
    -------
    HinfResult

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.weights import constant, high_pass
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[2]
    >>> spec = MixedSensitivitySpec(constant(2.0), high_pass(0.02, 200.0, 3.0),
    ...                             integral=3.0, shift=2.0)
    >>> r = hinf_mixsyn(m, spec)
    >>> bool(r.weighted.max() <= r.gamma * 1.01), bool(abs(m.closed_loop_poles(r.controller)).max() < 1)
    (True, True)
    """
    import control

    P = generalized_plant(member, spec)
    K0s, gamma_opt, gamma = hinfsyn(P.shifted(spec.shift), spec.factor)
    if spec.gamma_max is not None and gamma_opt > spec.gamma_max:
        raise HinfError(f"infeasible weights: the best achievable gamma is {gamma_opt:.4g} > "
                        f"gamma_max = {spec.gamma_max:.4g}")
    K0 = control.ss(shift_poles(np.array(K0s.A), -spec.shift), K0s.B, K0s.C, K0s.D)
    WI = checked_weights(spec)["WI"]
    Kc = -control.series(K0, WI)
    full = c2d(Kc, member.h, "tustin", name=name)
    reduction, ctrl = None, full
    if order is not None and order < full.order:
        reduction = balanced_truncation(full, order, name=name)
        ctrl = reduction.controller
    omega = np.logspace(-2, np.log10(np.pi / member.h), n_grid)
    warped = 2.0 / member.h * np.tan(omega * member.h / 2)
    weighted = sigma_max(closed_loop(P, K0), 1j * warped)
    info = {"design model": member.name, "shift sigma [rad/s]": float(spec.shift),
            "gamma_opt (shifted)": gamma_opt, "gamma (shifted)": gamma,
            "weighted peak (unshifted, grid)": float(weighted.max()),
            "order (full)": full.order, "order": ctrl.order}
    if reduction is not None:
        info["reduction error bound"] = reduction.bound
    return HinfResult("hinf", ctrl, info, full=full, continuous=Kc, K0=K0, plant=P, spec=spec,
                      gamma_opt=gamma_opt, gamma=gamma, omega=omega, weighted=weighted,
                      reduction=reduction)
