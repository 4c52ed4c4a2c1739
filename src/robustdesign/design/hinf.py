"""H-infinity mixed-sensitivity design on the disturbance-to-tool problem.

The generalized plant (one family member, its sampled model)::

       d --[Wd]--+                      v --[Wv]--+
                 |                                |
    u0 --[WI]--+-(+)-> u_p --> +-------------------v--+ --- z (tool, mm) --[Wp]--> e_z
               |               |  plant (u_p, v) ->   |
               +--[Wu]--> e_u  |  (y delayed, z)      | --- y --(+)--> y_m
                               +----------------------+       ^
                                                    n --[Wn]--+
    exogenous (d, v, n), errors (e_z, e_u), measurement y_m, control u0;
    u0 = K0 y_m, and the benchmark's controller is C = -WI K0 (u = C e, e = -y)

``d`` is the motor torque disturbance (the benchmark's w), ``v`` the tool
torque, ``n`` the measurement noise; ``Wp`` weighs the tool position (what the
cost measures), ``Wu`` the torque (it bounds the controller's gain from the
noise, i.e. TNOISE); ``WI = (s + wi)/s`` puts the integral action the 10 Nm
step needs into the controller by construction (a weight on S cannot hold a
pole at s = 0: the problem's rank conditions fail on the imaginary axis,
Skogestad & Postlethwaite, *Multivariable Feedback Control*, 2nd ed. 2005,
section 9.3.3), and ``Wv`` is a high-pass, because no controller acting on the
motor can undo the tool's static deflection under a constant ``v``.

The synthesis is the standard two-Riccati H-infinity solution (Glover & Doyle
1988; Doyle, Glover, Khargonekar & Francis 1989; S&P 2005 eq. 9.46-9.52) via
SLICOT SB10AD (python-control's ``hinfsyn`` calls the same routine; it is
called here directly to bisect on gamma from a finite start).  The result
bounds ``||F_l(P, K0)||_oo <= gamma`` (checked on a grid by the tests).

Discrete or continuous?  Sampled, through the bilinear transform.  The plant
is the ZOH model with the one-sample measurement delay as a state
(``FamilyMember.discrete``), mapped exactly to the w-plane by
``w = (2/h)(z - 1)/(z + 1)``; the weights are written in the w-plane; the
controller comes back by the inverse map (``convert.c2d``, Tustin).  The
bilinear map carries the unit circle onto the imaginary axis, so the
sampled loop's weighted H-infinity norm *is* gamma: the delay and the hold
are modelled exactly, with none of the phase error of a Pade approximation
of the 0.75 ms (hold + delay) lag, which at the 5 Nm noise budget's
bandwidth (a few hundred rad/s) is not small.  Weight frequencies are
warped ones, ``(2/h) tan(omega h / 2)``, within 1 % of ``omega`` below
350 rad/s.

Spring uncertainty channels.  With ``stiffness_radius = dk`` (and
``arm_stiffness`` for k2, k3) the plant gets, per spring, an input ``k_i``
(a torque pair on the two inertias the spring joins) and an output
``e_ki = dk_i (q_{i-1} - q_i)``: closing ``k_i = delta_i e_ki`` changes the
spring by ``delta_i dk_i``, the standard LFT model of a real parameter
(Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, section 10.2; S&P
2005 section 7.7).  The channels enter the same H-infinity norm, so they
weigh the design toward controllers that keep the loop well-behaved as the
modes move; with gamma > 1 they are a robustness weight rather than a
small-gain certificate (the family check is done by the evaluator).  Their
inputs pass the high-pass ``Wk``: a static change of stiffness moves the tool
under a constant load, which no motor-side controller can undo.

Prescribed degree of stability.  The mixed-sensitivity controller tends to
cancel the plant's lightly damped poles and zeros (the arm's modes); when the
gear slope moves them the loop turns unstable.  With ``shift = sigma`` the
problem is solved for ``P(s - sigma)`` and the controller shifted back, so
every closed-loop pole of the design model has ``Re < -sigma`` (Anderson &
Moore, *Optimal Control: Linear Quadratic Methods*, 1990, section 3.5) and
the modes are damped, not cancelled.  gamma is then the bound of the shifted
problem; the weighted norm of the unshifted loop (reported beside it) is
lower, because the shifted loop is the unshifted one seen along Re s = sigma.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..analysis.convert import balanced_truncation, c2d, tustin_inverse
from ..analysis.family import FamilyMember
from ..controller import DiscreteController
from .generalized import GeneralizedPlant
from .method import BOX_RADIUS, Method, promised_members, target_members
from .reproduce import Reproducibility
from .result import (Check, DesignBound, DesignError, DesignResult, Verification,
                     reduction_check, stability_checks)
from .weights import WeightError, check_weight

__all__ = ["HinfError", "MixedSensitivitySpec", "HinfResult", "hinf_mixsyn",
           "generalized_plant", "hinfsyn", "closed_loop", "w_plane", "HinfDesign", "BoxRound",
           "design_hinf", "WEIGHT_PARAMETERS", "weights_from", "checked_weights", "METHOD"]


class HinfError(DesignError):
    """The H-infinity problem has no solution for the given spec (the message says why)."""


def w_plane(A, B, C, D, h: float):
    """Exact bilinear image ``w = (2/h)(z-1)/(z+1)`` of a discrete (MIMO) system.

    :func:`robustdesign.analysis.convert.tustin_inverse` with ``alpha = 2/h``
    (the balanced scaling of ``convert.d2c``, here for the MIMO plant).

    Examples
    --------
    >>> import control
    >>> g = control.tf([0.1], [1.0, -0.9], 0.5)
    >>> s = control.ss(g)
    >>> gw = control.ss(*w_plane(s.A, s.B, s.C, s.D, 0.5))
    >>> z = np.exp(0.3j * 0.5); w = 2 / 0.5 * (z - 1) / (z + 1)
    >>> bool(np.isclose(control.evalfr(gw, w), control.evalfr(g, z)))
    True
    """
    try:
        return tustin_inverse(A, B, C, D, 2.0 / h)
    except ValueError:
        raise HinfError("a pole at z = -1 has no image in the w-plane") from None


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
    if abs(spec.integral - spec.shift) < 1e-3 * spec.integral:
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
        if not np.any(np.abs(np.linalg.eigvals(out["WI"].A)) < 1e-9):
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
    G = _plant(member, radii)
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


def _plant(member: FamilyMember, radii):
    """w-plane plant: inputs (up, vp, k1p, k2p, k3p), outputs (y, z [mm], e_k1, e_k2, e_k3).

    Spring channel i (``radii[i] > 0`` only): a torque pair ``dk_i (q_{i-1} -
    q_i)`` on the two inertias the spring joins, i.e. the input column
    ``J^-1 (e_i - e_{i-1})`` (``J^-1`` from B's and A's entries), sampled with
    the plant (ZOH); output ``e_ki = dk_i (q_{i-1} - q_i)`` (undelayed).
    """
    import control
    from dataclasses import replace

    from ..analysis.family import _discrete_matrices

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
    A, B, C, D = _discrete_matrices(lp, member.h, member.delay)
    B, D = B[:, cols], D[:, cols]
    C = C.copy()
    C[1] *= 1e3                       # tool position in mm
    names = ["y", "z"] + [f"e_{n[:2]}" for n in names_in[2:]]
    if rows:
        R = np.hstack([np.array(rows), np.zeros((len(rows), C.shape[1] - 8))])
        C, D = np.vstack([C, R]), np.vstack([D, np.zeros((len(rows), D.shape[1]))])
    Aw, Bw, Cw, Dw = w_plane(A, B, C, D, member.h)
    return control.ss(Aw, Bw, Cw, Dw, inputs=names_in, outputs=names, name="G")


def _shift(A, sigma):
    return A + sigma * np.eye(A.shape[0]) if A.size else A


def hinfsyn(P: GeneralizedPlant, factor: float = 1.02, gtol: float = 1e-4):
    """Central H-infinity controller ``u = K y`` of a generalized plant.

    Bisection on gamma by SLICOT SB10AD (``job=1``) from a feasible start (1,
    4, 16, ... until SB10AD finds a controller), then the central controller for ``factor * gamma_opt``
    (``job=4``); a non-zero ``D22`` is removed before and put back after
    (``K = K0 (I + D22 K0)^-1``, the loop shift of S&P 2005, section 9.3.3).

    Parameters
    ----------
    P : GeneralizedPlant
        Continuous; its ``u`` and ``y`` name the controls and measurements.
    factor, gtol : float

    Returns
    -------
    (K, gamma_opt, gamma) : control.StateSpace, float, float

    Notes
    -----
    ``gamma_opt`` is SB10AD's figure.  On a generalized plant with poles on
    the imaginary axis (the arm's rigid-body mode at s = 0, unshifted) SB10AD
    can report a gamma far below the norm its controller reaches (13x on
    ``design.lmi.hinf_plant`` of the nominal model); :func:`hinf_mixsyn`
    avoids this by its shift and reports the achieved weighted closed loop on a
    grid (``HinfResult.weighted``).
    Check ``||F_l(P, K)||_inf`` (:func:`closed_loop`) on other plants.
    When SB10AD finds no controller at ``factor * gamma_opt`` (its optimum a
    little optimistic, seen on the ill-conditioned D-scaled plants of the mu
    design), gamma steps geometrically, in eight steps, up to the level
    where the first controller was found; the returned ``gamma`` is the one
    used.

    Examples
    --------
    A static problem: ``z = [w + u; u]``, ``y = w``; ``K = -1/2`` gives the
    optimum ``gamma = 1/sqrt(2)``:

    >>> import control
    >>> sys = control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [0.0], [0.0]],
    ...                  [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]],
    ...                  inputs=["w", "u"], outputs=["z1", "z2", "y"])
    >>> K, g_opt, g = hinfsyn(GeneralizedPlant(sys, ("u",), ("y",)), factor=1.0001)
    >>> bool(abs(g_opt - 2 ** -0.5) < 1e-3)
    True
    """
    import control
    from slycot import sb10ad

    if not isinstance(P, GeneralizedPlant):
        raise TypeError(f"hinfsyn needs a GeneralizedPlant (named w, u -> z, y), got "
                        f"{type(P).__name__}")
    A, B, C, D = P.ordered
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    ncon, nmeas = len(P.u), len(P.y)
    D22 = D[-nmeas:, -ncon:].copy()
    D[-nmeas:, -ncon:] = 0.0

    def solve(gamma, job):
        try:
            return sb10ad(n, m, p, ncon, nmeas, gamma, A, B, C, D, job=job, gtol=gtol)
        except Exception as exc:     # slycot raises its own error classes
            return exc

    g0 = 1.0
    for _ in range(60):
        out = solve(g0, 4)
        if not isinstance(out, Exception):
            break
        g0 *= 4.0
    else:
        raise HinfError(f"no stabilizing H-infinity controller for any gamma up to {g0:.3g} "
                        f"(SB10AD: {out}); check stabilizability/detectability and that "
                        f"D12, D21 have full rank")
    out = solve(g0, 1)
    gamma_opt = float(out[0]) if not isinstance(out, Exception) else g0
    gamma = factor * gamma_opt
    out = solve(gamma, 4)
    if isinstance(out, Exception) and gamma < g0:
        # SB10AD's optimum can be a little optimistic on ill-conditioned plants;
        # step geometrically towards g0, where a controller was found
        for g in [gamma * (g0 / gamma) ** (k / 8) for k in range(1, 9)]:
            out = solve(g, 4)
            if not isinstance(out, Exception):
                gamma = g
                break
    if isinstance(out, Exception):
        raise HinfError(f"SB10AD failed at gamma = {gamma:.6g}: {out}")
    K0 = control.ss(out[1], out[2], out[3], out[4])
    K = control.feedback(K0, control.ss([], [], [], D22), sign=-1) if np.any(D22) else K0
    return K, gamma_opt, float(gamma)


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
        Ks = control.ss(_shift(np.array(K.A), sigma), K.B, K.C, K.D)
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
                        peak <= self.gamma * (1 + 1e-6))]
        checks += stability_checks(self.controller, family, self.designed_for)
        if self.reduction is not None:
            checks.append(reduction_check(self.reduction))
        if self.box_rounds:
            checks.append(self.box_rounds[-1].check(self.controller, self.box_target))
        return Verification(self.method, tuple(checks))

    def plot(self, fig=None):
        """Weighted closed loop against gamma (:func:`robustdesign.plotting.hinf.plot_hinf`)."""
        from ..plotting.hinf import plot_hinf

        return plot_hinf(self, fig)


def closed_loop(P: GeneralizedPlant, K0):
    """The weighted closed loop ``F_l(P, K0)`` (positive feedback ``u0 = K0 y_m``).

    Examples
    --------
    >>> import control
    >>> sys = control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [0.0], [0.0]],
    ...                  [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]],
    ...                  inputs=["w", "u"], outputs=["z1", "z2", "y"])
    >>> P = GeneralizedPlant(sys, ("u",), ("y",))
    >>> float(closed_loop(P, control.ss([], [], [], [[-0.5]])).D[0, 0])
    0.5
    """
    return P.lft(K0)


def _sigma_max(sys, points) -> np.ndarray:
    from ..analysis._response import ss_response

    G = ss_response(sys.A, sys.B, sys.C, sys.D, points)
    return np.linalg.svd(G, compute_uv=False)[:, 0]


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
    K0 = control.ss(_shift(np.array(K0s.A), -spec.shift), K0s.B, K0s.C, K0s.D)
    WI = checked_weights(spec)["WI"]
    Kc = -control.series(K0, WI)
    full = c2d(Kc, member.h, "tustin", name=name)
    reduction, ctrl = None, full
    if order is not None and order < full.order:
        reduction = balanced_truncation(full, order, name=name)
        ctrl = reduction.controller
    omega = np.logspace(-2, np.log10(np.pi / member.h), n_grid)
    warped = 2.0 / member.h * np.tan(omega * member.h / 2)
    weighted = _sigma_max(closed_loop(P, K0), 1j * warped)
    info = {"design model": member.name, "shift sigma [rad/s]": float(spec.shift),
            "gamma_opt (shifted)": gamma_opt, "gamma (shifted)": gamma,
            "weighted peak (unshifted, grid)": float(weighted.max()),
            "order (full)": full.order, "order": ctrl.order}
    if reduction is not None:
        info["reduction error bound"] = reduction.bound
    return HinfResult("hinf", ctrl, info, full=full, continuous=Kc, K0=K0, plant=P, spec=spec,
                      gamma_opt=gamma_opt, gamma=gamma, omega=omega, weighted=weighted,
                      reduction=reduction)


# -- the registered method --------------------------------------------------------------
@dataclass(frozen=True)
class BoxRound:
    """One round of a design for an uncertainty box (:func:`design_hinf`).

    Attributes
    ----------
    order : int
        Order of the controller the round chose.
    radius : float
        The largest closed-loop spectral radius the box search
        (:func:`robustdesign.analysis.robust.robust_stability`) found for it.
    k1 : float
        Gear slope (Nm/rad) of that worst loop.
    factors : dict
        The worst point's factors.
    box : str
        The box's name (``[uncertainty]`` of the definition).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> b = BoxRound(2, 0.99, 100.0, {"k1": 1.0}, "M1")    # the nominal point of M1
    >>> c = b.check(reference_pid(), 1.0)                  # stable, lightly damped
    >>> c.ok, bool(0.999 < c.value < 1)
    (True, True)
    """

    order: int
    radius: float
    k1: float
    factors: dict
    box: str

    def __str__(self) -> str:
        where = " ".join(f"{k}={v:.3f}" for k, v in self.factors.items())
        return (f"order {self.order}: worst radius {self.radius:.6f} over box {self.box} at "
                f"k1 = {self.k1:.4g} Nm/rad ({where})")

    def check(self, ctrl: DiscreteController, target: float, bench=None) -> Check:
        """The worst point's loops re-checked: poles of every gear slope, computed afresh.

        :meth:`UncertaintyBox.members` builds the point's sampled models and
        :meth:`FamilyMember.closed_loop_poles` their loops (not the batched
        path of the box search).
        """
        from ..analysis.uncertainty import UncertaintyBox

        box = UncertaintyBox.from_benchmark(bench, self.box)
        point = box.coordinates(self.factors)
        r = max(float(np.abs(m.closed_loop_poles(ctrl)).max()) for m in box.members(point))
        return Check(f"closed-loop radius at the worst point found in box {self.box}", r,
                     target, r <= target)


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
    box : str or None
        An uncertainty box of the definition (``"M1"``, ``"M2"``) the
        controller must hold on: see :func:`design_hinf`.
    box_radius : float
        The largest closed-loop spectral radius allowed over the box (below
        1: a margin for the points no search has seen).
    box_samples : int
        Sobol' points of the box on top of its corners, for the order's
        acceptance (seed 0) and for each round's search (seed 1).
    box_rounds : int
        Rounds of the adversarial loop at most.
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
    box: str | None = None
    box_radius: float = BOX_RADIUS
    box_samples: int = 256
    box_rounds: int = 4
    cost_slack: float | None = None


def design_hinf(family, spec: HinfDesign, *, partner=None, bench=None,
                progress=None) -> HinfResult:
    """Mixed-sensitivity design of ``spec.target`` on ``family[spec.member]``.

    The registered entry point (:mod:`robustdesign.design.method`).  The
    loop is promised stable on the design member, and with ``reduce`` on
    every member of the target's set.  With ``spec.box``, the controller
    must also hold on that uncertainty box: :func:`_design_for_box`.
    """
    from .reduction import reduce_to_requirements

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

    An adversarial loop over the reduction (Calafiore & Campi's scenario
    approach with the scenarios found by a worst-case search, *IEEE TAC*
    51(5), 2006, in its simplest form): the accepted order must meet every
    requirement on the evaluator (as :func:`reduce_to_requirements`) and keep
    the closed-loop spectral radius at or below ``spec.box_radius`` on the
    scenarios: the box's corners and ``box_samples`` Sobol' points (seed 0),
    at every gear slope.  The box search of
    :func:`robustdesign.analysis.robust.robust_stability` (its own Sobol'
    sample, seed 1, and local optimization from the worst points) then looks
    for a worse point; if it finds one above the limit, that point joins
    the scenarios and the order is chosen again.  With ``spec.cost_slack``
    the accepted order must also keep its cost within that of the full
    order's (:func:`robustdesign.design.reduction.cost_acceptance`).  Deterministic: fixed seeds,
    no clock.  Raises :class:`HinfError` when no order (the full one
    included) holds after ``box_rounds`` rounds: the weights must change.
    """
    from ..analysis.robust import BoxLoop, robust_stability
    from ..analysis.uncertainty import UncertaintyBox
    from ..benchmark import load_benchmark
    from ..evaluation import Evaluator
    from .reduction import cost_acceptance, lowest_order

    bench = bench if bench is not None else load_benchmark()
    box = UncertaintyBox.from_benchmark(bench, spec.box)
    if not (0 < spec.box_radius <= 1) or spec.box_samples < 0 or spec.box_rounds < 1:
        raise HinfError(f"box design needs 0 < box_radius <= 1, box_samples >= 0 and "
                        f"box_rounds >= 1, got {spec.box_radius!r}, {spec.box_samples!r}, "
                        f"{spec.box_rounds!r}")
    scenarios = [box.corners()] + ([box.sample(spec.box_samples, seed=0)]
                                   if spec.box_samples else [])
    evaluator = Evaluator(bench, keep_signals=False)
    chosen = {} if partner is None else {"C1": partner.controller}

    def holds(ctrl):
        r, _ = BoxLoop(ctrl, box).radii(np.vstack(scenarios))
        return float(r.max()) <= spec.box_radius

    full = make(None)
    meets = cost_acceptance(evaluator, spec.target, full.controller, chosen, spec.cost_slack)

    def accept(ctrl):
        return meets(ctrl) and holds(ctrl)

    if progress:
        progress(str(full))
    members = target_members(family, spec.target)
    rounds = []
    for _ in range(spec.box_rounds):
        res = lowest_order(make, full, members, accept) if spec.reduce else full
        if res is full and not accept(full.controller):
            break
        found = robust_stability(res.controller, box, samples=spec.box_samples, seed=1,
                                 margins=False, certify=False).worst["radius"]
        rounds.append(BoxRound(res.controller.order, float(found.value), float(found.k1),
                               dict(found.factors), box.name))
        if progress:
            progress(f"{spec.target}: box round {len(rounds)}: {rounds[-1]}")
        if found.value <= spec.box_radius:
            info = dict(res.info, **{f"box {box.name} round {i + 1}": str(b)
                                     for i, b in enumerate(rounds)})
            return replace(res, info=info, box_rounds=tuple(rounds),
                           box_target=float(spec.box_radius))
        scenarios.append(np.atleast_2d(found.point))
    raise HinfError(f"no order of the design holds on box {box.name} with radius <= "
                    f"{spec.box_radius} and meets every requirement after {len(rounds)} "
                    f"round(s) ({'; '.join(map(str, rounds)) or 'the full order fails'}): "
                    f"change the weights")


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

    from .weights import constant, high_pass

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


def _defaults() -> dict:
    """The nominal-model specs: hinf's designs before they were made for the box.

    Not the registered defaults (those are :func:`_box_defaults`): the mu
    design (:mod:`.mu.synthesis`) scales these weights, so they stay as they
    were, and the contract test's quick spec is C1's.  Found by a
    Nelder-Mead search of V (C1: V_nom; C2: V1 + 0.3 V2; requirements
    as penalties, the closed-loop spectral radii over the family as the penalty
    while unstable, and a penalty on the worst Ms above 3 (C1) or 4 (C2)) over
    the weights on the evaluator.  C2 as C1, on a stiffer design member with a
    wider k1 channel.  In both, the weight on the motor angle with the noise
    input (Wn) bounds T by gamma / |W_T| (robust stability against
    multiplicative uncertainty at the measurement, S&P 2005 eq. 7.33).
    """
    from control import series

    from .weights import constant, high_pass

    return {
        "C1": HinfDesign("C1", "nom / k1=58.35", MixedSensitivitySpec(
            Wp=constant(1.209), Wu=high_pass(0.1299, 38.02, 7.771), integral=2.633 + 1.0,
            shift=2.633, stiffness_radius=34.01, Wn=6.808e-4,
            Wt=series(constant(1 / 6.808e-4), high_pass(0.134, 661.3, 51.5)))),
        "C2": HinfDesign("C2", "nom / k1=79.17", MixedSensitivitySpec(
            Wp=constant(1.191), Wu=high_pass(0.1327, 63.21, 7.112), integral=2.542 + 1.0,
            shift=2.542, stiffness_radius=58.26, Wn=3.73e-4,
            Wt=series(constant(1 / 3.73e-4), high_pass(0.07444, 97.72, 44.82)))),
    }


#: The fourteen numbers (:func:`weights_from`) of the shipped designs, found by
#: ``designs/hinf_weights.py`` (:func:`_box_defaults`).
BOX_PARAMS = {
    "C1": dict(kp=0.24241, zero=896.73, pole=3.2399, wu_dc=0.005245, wu_wc=176.58,
               wu_hf=9.6266, shift=0.95071, stiffness_radius=20.222, wn=0.00032428,
               wt_dc=0.22752, wt_wc=3822.1, wt_hf=2.7118, wv=0.048212, wk=0.096432),
    "C2": dict(kp=8.9294, zero=23.229, pole=1.3818, wu_dc=0.35291, wu_wc=18.895, wu_hf=2.844,
               shift=1.2557, stiffness_radius=15.746, wn=4.1253e-4, wt_dc=0.22468,
               wt_wc=73.417, wt_hf=121.96, wv=3.5649, wk=0.21939),
}


def _box_defaults() -> dict:
    """The shipped designs' specs (the registered defaults).

    The weights are the fourteen numbers of :func:`weights_from`
    (:data:`BOX_PARAMS`): C1's designed on the nominal member at the middle
    slope, C2's on the nominal member at 79.17 Nm/rad for the M2 box
    (``box="M2"``, :func:`_design_for_box`: every corner, 256 Sobol' points
    and the adversarial search at radius <= ``BOX_RADIUS``).  Both keep
    their reduced order's cost within 0.5 of the full order's
    (``cost_slack``).  How the numbers were found, and what they changed
    against the earlier weights: ``designs/hinf_weights.py``.
    """
    C1, C2 = BOX_PARAMS["C1"], BOX_PARAMS["C2"]
    return {
        "C1": HinfDesign("C1", "nom / k1=58.35", weights_from(C1, 0.1682), cost_slack=0.5),
        "C2": HinfDesign("C2", "nom / k1=79.17", weights_from(C2, 1.448), box="M2",
                         box_radius=BOX_RADIUS, cost_slack=0.5),
    }


METHOD = Method("hinf", "mixed-sensitivity H-infinity (SB10AD in the w-plane), reduced order",
                HinfDesign, design_hinf, _box_defaults,
                lambda: replace(_defaults()["C1"], reduce=False),
                Reproducibility(freqresp_rtol=1e-4))
