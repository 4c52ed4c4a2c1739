"""The mu design's own weights and the H-infinity design that starts its C2 scales.

The performance weights are in the style of :mod:`robustdesign.design.hinf`
(the same interconnection, :func:`robustdesign.design.hinf.weight_blocks`):
``Wp`` on the tool position (mm), ``Wu`` on the torque, ``Wt`` on the motor
angle with the noise input (it weighs ``T``, S&P 2005 eq. 7.33), ``Wn`` the
noise, integral action ``WI = (s + wi)/s`` and a prescribed degree of
stability sigma.  They are held here, not read from the hinf method's
defaults, so that a redesign of hinf leaves the mu pair unchanged.

Their starting values were the hinf method's weights of its shipped pair
(found by a Nelder-Mead search of V; ``design.hinf._defaults``); the mu
design then changed only what the robust-performance problem of the box
responds to.  Measured with the D-K iteration of the shipped specs (the
records are in the commit messages):

* a constant ``Wp`` has no effect on the design over a factor of 0.5 ... 2
  (C2, and C1 with its first blocks): the peak of the mu bound lies where ``Wu``, ``Wt`` and the
  uncertainty channels are active, and on C1 a ``Wp`` large enough to
  become active (x10 and more) makes the loop softer, not stiffer;
* ``alpha``, the factor on the error weights (``Wp, Wu, Wt``), sets the
  balance between the performance block and the robustness channels in
  the bound (:func:`scaled`); C2 keeps the first mu design's 0.05 (with
  the scales of the start loop computed for the same weights, the design
  moves little with it: 0.045 gave V1 107.9 for 109.6);
* C2 relaxes ``Wu`` (crossover 63 -> 130 rad/s) and ``Wt`` (98 -> 120
  rad/s): V1 109.6 -> 96.8, V2 116.6 -> 103.6, with the largest closed-loop
  spectral radius over the M2 box 0.9996 (seeded search).  Relaxing ``Wt``
  further trades the box away: at 140 rad/s (``Wu`` at 90) V1 is 91.7 but
  the M2 box holds an unstable point (radius 1.0002), at 200 rad/s
  (V1 85.5) the pair no longer meets every requirement on the listed
  models;
* C2 toward V <= 135 (issue 12; each a D-K design of the shipped C2 spec
  with one change, reduced to order 8 / 10, on the evaluator and the M1/M2
  boxes' corners + 256 Sobol' points), none shipped: ``alpha`` 0.15: the
  K-step gives the box away (M1 and M2 models unstable; complex RP bound
  9.37 for 4.99); 0.15 with a second D-K iteration: holds, but V1 116.7;
  the eleven non-k1 factors' ranges halved (alpha 0.1): V1 117.6; the lag
  ``Wp`` of hinf's box C2 (low-frequency gain 84): V1 87.5 but the gain
  x2.5 check fails and M2:1/M2:2 are unstable (radius 1.0006), milder lags
  ``(4, 30, 4.94)`` V1 95.8 with the x2.5 check failed; without the gain
  block: unstable on M1.  The complex treatment of the wide k1 range
  (11.7 ... 130 Nm/rad, +-84 %) together with the x2.5 gain block keeps
  the one-step D-K design soft (``|C|`` 27 / 74 / 74 at 10 / 30 / 100
  rad/s; the loopshape C2's 102 / 218 / 221, the tuned C2's 162 / 379 /
  320): motor-side errors e1-e4 two to four times theirs; a stiffer C2 needs
  real (D-G-K) scales or a box-searched weight loop, not built here.
* C1 (Mnom only; judged on V_nom, the gain x2.5 and 2 ms checks and
  stability at every gear slope): a lag ``Wp = kp (s + z)/(s + p)`` on the
  tool (low-frequency gain ``kp z / p`` = 32 against the motor torque's
  steps and pulses), ``Wu``'s and ``Wt``'s crossovers, sigma and the
  scaling of C1's two real blocks (:data:`C1_K1_FRACTION`, :data:`C1_GAIN`)
  found by a Nelder-Mead search of V_nom on the evaluator (150 designs, the
  requirements as penalties; the D-K iteration and the reduction to order 10
  inside each evaluation, the controller never tuned directly).  V_nom
  68.4 -> 64.1.  The search shrank the blocks to 0.18 of the gear curve's
  half-range (k1 in 50.8 ... 65.9 Nm/rad) and gains in [0.83, 1.27]: for C1
  the robust performance problem degenerates to nearly nominal performance
  at the design slope, the blocks acting as a regularizer.  Whole-curve
  stability and the x2.5 / 2 ms checks are the evaluator's (and
  ``tests/test_mu_box.py``'s), not a mu certificate: the iteration's bound
  stays above 1 (12.6), the first, unit-scale K-step is kept.  With the
  unshrunk blocks (the whole curve, x2.5) the same search stalls at
  V_nom 67.8: the complex blocks of a 71 % k1 range and a 60 % gain range
  dominate the norm and ``Wp`` stops mattering.  Lowering the noise weight
  ``Wn`` makes C1 worse (70.3 at Wn/2.7; x2.5 check failed at Wn/6.8).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..hinf import MixedSensitivitySpec
from ..weights import WeightError, constant, high_pass

__all__ = ["scaled", "c1_weights", "c2_weights", "HinfStart", "c2_start", "C2_ALPHA",
           "C1_SEARCHED", "C1_K1_FRACTION", "C1_GAIN"]

#: The performance-vs-robustness factor of C2's error weights.
C2_ALPHA = 0.05


def scaled(w: MixedSensitivitySpec, alpha: float) -> MixedSensitivitySpec:
    """``w`` with its error weights (``Wp``, ``Wu``, ``Wt``) times ``alpha``, no spring channel.

    Scaling the errors of the performance block by ``alpha`` is the
    performance-vs-robustness trade of the mu problem: ``alpha < 1`` makes
    the uncertainty channels count more in the robust performance bound.

    Examples
    --------
    >>> w = scaled(c1_weights(), 0.5)
    >>> float(w.Wp.D[0, 0]) == 0.5 * float(c1_weights().Wp.D[0, 0])
    True
    >>> scaled(c1_weights(), 0.0)
    Traceback (most recent call last):
    ...
    robustdesign.design.weights.WeightError: alpha must be a positive finite factor, got 0.0
    """
    import control

    if not (np.isfinite(alpha) and alpha > 0):
        raise WeightError(f"alpha must be a positive finite factor, got {alpha!r}")
    a = control.ss([], [], [], [[float(alpha)]])
    return replace(w, stiffness_radius=0.0, Wp=control.series(a, w.Wp),
                   Wu=control.series(a, w.Wu),
                   Wt=None if w.Wt is None else control.series(a, w.Wt))


def _spec(wp, wu, sigma, wn, wt) -> MixedSensitivitySpec:
    from control import series

    return MixedSensitivitySpec(Wp=constant(wp), Wu=high_pass(*wu), integral=sigma + 1.0,
                                shift=sigma, Wn=wn,
                                Wt=series(constant(1 / wn), high_pass(*wt)))


def _lag(kp: float, zero: float, pole: float):
    """``kp (s + zero) / (s + pole)``: a lag weight, low-frequency gain ``kp zero / pole``."""
    import control

    return control.ss(control.tf([kp, kp * zero], [1.0, pole]))


#: C1's lag Wp ``(kp, zero, pole)``, Wu crossover, Wt crossover, sigma (module docstring).
C1_SEARCHED = (2.85, 103.0, 9.10, 27.76, 3217.0, 2.105)
#: C1's k1 block: this fraction of the gear curve's half-range about its centre.
C1_K1_FRACTION = 0.182
#: C1's loop-gain block: gains in ``[1/(2 - 1/g), g]`` for this ``g``.
C1_GAIN = 1.269


def c1_weights() -> MixedSensitivitySpec:
    """C1's weights (module docstring): a lag ``Wp`` found by a search of V_nom.

    Examples
    --------
    >>> w = c1_weights()
    >>> round(w.shift, 3) == C1_SEARCHED[-1], w.stiffness_radius
    (True, 0.0)
    """
    from dataclasses import replace as _replace

    kp, zero, pole, wu, wt, sigma = C1_SEARCHED
    return _replace(_spec(kp, (0.1299, wu, 7.771), sigma, 6.808e-4, (0.134, wt, 51.5)),
                    Wp=_lag(kp, zero, pole))


def _c2_base(wu_crossover: float = 130.0, wt_crossover: float = 120.0) -> MixedSensitivitySpec:
    return _spec(1.191, (0.1327, wu_crossover, 7.112), 2.542, 3.73e-4,
                 (0.07444, wt_crossover, 44.82))


def c2_weights() -> MixedSensitivitySpec:
    """C2's weights: the base ones scaled by :data:`C2_ALPHA` (module docstring).

    Examples
    --------
    >>> round(float(c2_weights().Wp.D[0, 0]), 6)
    0.05955
    """
    return scaled(_c2_base(), C2_ALPHA)


@dataclass(frozen=True)
class HinfStart:
    """A full-order H-infinity design whose loop's mu scales start a D-K iteration.

    Attributes
    ----------
    member : str
        The design member of Mnom (``"nom / k1=79.17"``: a gear slope name).
    weights : MixedSensitivitySpec
        Its weights (:func:`robustdesign.design.hinf.hinf_mixsyn`).
    """

    member: str
    weights: MixedSensitivitySpec

    def controller(self, bench):
        """The discrete controller (full order) of the design.

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> c2_start().controller(load_benchmark()).order
        15
        """
        from ...analysis.family import PlantFamily
        from ..hinf import hinf_mixsyn

        fam = PlantFamily.from_benchmark(bench, sets=("nom",))
        if self.member not in fam.names:
            raise WeightError(f"no member {self.member!r} in Mnom (members: "
                              f"{', '.join(fam.names)})")
        return hinf_mixsyn(fam[self.member], self.weights, name="mu start").controller


def c2_start() -> HinfStart:
    """The start of C2's D-K iteration: the hinf method's C2 weights of the first mu
    design (``Wu`` and ``Wt`` not relaxed) with a gear-stiffness channel of
    +-58.26 Nm/rad on the stiffer member (as that hinf C2 was designed).

    With unit scales the first K-step is too ill-conditioned for SB10AD (the
    channels of the box differ by 1e4), so the iteration starts from the
    scales of this loop (:func:`.dk.dk_iteration`'s ``initial``).

    Examples
    --------
    >>> c2_start().member, c2_start().weights.stiffness_radius
    ('nom / k1=79.17', 58.26)
    """
    return HinfStart("nom / k1=79.17", replace(_c2_base(63.21, 97.72), stiffness_radius=58.26))
