"""The mu design's weights and box fractions, and the H-infinity design that starts C2.

The performance weights are in the style of :mod:`robustdesign.design.hinf`
(the same interconnection, :func:`robustdesign.design.hinf.weight_blocks`, and
the same fourteen-number form, :func:`robustdesign.design.hinf.weights_from`,
without its spring channel): a lag ``Wp = kp (s + zero)/(s + pole)`` on the
tool position (mm), ``Wu`` on the torque, ``Wt`` on the motor angle with the
noise input (it weighs ``T``, S&P 2005 eq. 7.33), ``Wn`` the noise, ``Wv``
the tool torque input, integral action ``WI = (s + shift + 1)/s`` and a
prescribed degree of stability ``shift``.  Three numbers more shape the mu
problem (:func:`.synthesis.mu_design_from`): ``alpha`` multiplies the error weights
(:func:`scaled`: the balance of the performance block against the
uncertainty channels), ``k1_fraction`` and ``box_fraction`` shrink (< 1) or
widen (> 1) the box's ranges about their centres (:func:`searched_factors`),
``gain`` is the loop-gain block (:class:`.synthesis.MuSpec`: it holds the
gains ``[1/(2 - 1/g), g]``).  The shipped numbers are data, in
``designs/specs/mu.py`` (``PARAMS``, ``START``); how they were found:
``designs/mu_weights.py``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..hinf import MixedSensitivitySpec
from ..weights import WeightError

__all__ = ["scaled", "HinfStart", "c2_start", "MU_PARAMETERS", "searched_weights",
           "searched_factors"]


def scaled(w: MixedSensitivitySpec, alpha: float) -> MixedSensitivitySpec:
    """``w`` with its error weights (``Wp``, ``Wu``, ``Wt``) times ``alpha``, no spring channel.

    Scaling the errors of the performance block by ``alpha`` is the
    performance-vs-robustness trade of the mu problem: ``alpha < 1`` makes
    the uncertainty channels count more in the robust performance bound.

    Examples
    --------
    >>> w0 = c2_start().weights
    >>> w = scaled(w0, 0.5)
    >>> float(w.Wp.D[0, 0]) == 0.5 * float(w0.Wp.D[0, 0]), w.stiffness_radius
    (True, 0.0)
    >>> scaled(w0, 0.0)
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
    """The start of the shipped C2's D-K iteration (``designs/specs/mu.py``, ``START``).

    With unit scales the first K-step is too ill-conditioned for SB10AD (the
    channels of the box differ by 1e4), so the iteration starts from the
    scales of an H-infinity loop (:func:`.dk.dk_iteration`'s ``initial``).

    Examples
    --------
    >>> c2_start().member, c2_start().weights.stiffness_radius
    ('nom / k1=79.17', 58.26)
    """
    from ..shipped import shipped_value

    return shipped_value("mu", "START")


#: The coordinates of a searched mu spec (:func:`.synthesis.mu_design_from`).
MU_PARAMETERS = ("kp", "zero", "pole", "wu_dc", "wu_wc", "wu_hf", "shift", "wn", "wt_dc",
                 "wt_wc", "wt_hf", "wv", "alpha", "k1_fraction", "box_fraction", "gain",
                 "gamma_excess")


def __getattr__(name):
    if name in ("C1_PARAMS", "C2_PARAMS"):   # deprecated: designs/specs/mu.py PARAMS
        import warnings

        from ..shipped import shipped_value

        warnings.warn(f"mu.weights.{name} is deprecated: shipped_value('mu', 'PARAMS')"
                      f"[{name[:2]!r}] (designs/specs/mu.py)", DeprecationWarning, stacklevel=2)
        return shipped_value("mu", "PARAMS")[name[:2]]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def searched_weights(params: dict) -> MixedSensitivitySpec:
    """The weights of a searched spec: :func:`robustdesign.design.hinf.weights_from`
    (no spring channel: the box is the uncertainty) scaled by ``alpha`` (:func:`scaled`),
    every K-step's central controller at ``1 + gamma_excess`` times its optimal gamma.

    Examples
    --------
    >>> import control
    >>> p = dict(kp=2.0, zero=30.0, pole=3.0, wu_dc=0.1, wu_wc=50.0, wu_hf=5.0, shift=1.5,
    ...          wn=1e-4, wt_dc=0.1, wt_wc=60.0, wt_hf=50.0, wv=1.0, alpha=0.5,
    ...          gamma_excess=0.05)
    >>> w = searched_weights(p)
    >>> round(float(control.dcgain(w.Wp)), 9), w.integral, w.stiffness_radius, w.factor
    (10.0, 2.5, 0.0, 1.05)
    """
    from ..hinf import weights_from

    w = weights_from(dict(params, stiffness_radius=0.0, wk=1.0), 1.0)
    w = replace(w, factor=1.0 + float(params["gamma_excess"]))
    return scaled(w, float(params["alpha"]))


def searched_factors(bench, params: dict, set_name: str | None, base: float) -> tuple:
    """The box ``set_name``'s factors, shrunk or widened about their centres.

    With ``set_name`` None, ``k1`` alone: the gear curve's slopes (C1's).

    ``k1`` (the gear curve's slopes times the box's k1 range, over the design
    slope ``base``) keeps its centre and has its half-width times
    ``k1_fraction``; every other factor ``1 +- r`` becomes
    ``1 +- r box_fraction``.  A fraction below 1 is the usual answer to the
    conservatism of treating real parameters as complex blocks in the D-K
    iteration (C1 shrinks k1's range to a few per cent; the shipped C2 keeps
    the whole box, both fractions 1); either way what the whole box does is
    not promised by the design but checked afterwards (the worst-case
    search, ``box_stability``).

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> b = load_benchmark()
    >>> f = searched_factors(b, {"k1_fraction": 1.0, "box_fraction": 0.5}, "M2", 58.35)
    >>> f[0][0], round(f[0][2] - 1, 4), f[4][0], round(f[4][1] * 58.35, 2)
    ('Jm', 0.05, 'k1', 11.69)
    >>> [tuple(round(v * 58.35, 2) for v in k[1:]) for k in searched_factors(b, {
    ...     "k1_fraction": 1.0, "box_fraction": 1.0}, None, 58.35)]
    [(16.7, 100.0)]
    """
    from .four_mass import box_factors

    lo, hi = min(bench.gear.slopes), max(bench.gear.slopes)
    kf, bf = float(params["k1_fraction"]), float(params["box_fraction"])
    ranges = ([(f.name, f.lower, f.upper) for f in box_factors(bench, set_name)] if set_name
              else [("k1", 1.0, 1.0)])
    out = []
    for name, lower, upper in ranges:
        if name == "k1":
            a, b = lo * lower / base, hi * upper / base
            c, r = 0.5 * (a + b), 0.5 * (b - a) * kf
        else:
            c, r = 0.5 * (lower + upper), 0.5 * (upper - lower) * bf
        out.append((name, c - r, c + r))
    return tuple(out)

