"""QFT on a family of the user's own plant: templates, two bounds, automatic shaping.

The benchmark's method (:mod:`.design`) weighs its bounds from the reference
PID and the arm's tool; on a plant of one's own the classical pair is what a
QFT design starts from (Horowitz, *Quantitative Feedback Design Theory*,
1992, ch. 2-3; Houpis, Rasmussen & Garcia-Sanz, *Quantitative Feedback
Theory*, 2nd ed. 2006, sec. 4.3): robust stability ``|T| = |L/(1+L)| <= mu``
and output sensitivity ``|S| = |1/(1+L)| <= ms`` at every template point, and
optionally the noise amplification ``|C/(1+L)| <= noise`` above a frequency.
The templates are the family's members over the nominal one
(:class:`.templates.Templates`); the loop is shaped from ``start`` by
:func:`.shaping.automatic_loop_shaping`, every member's closed loop watched.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .bounds import ControlEffort, RobustStability, Sensitivity, compute_bounds
from .loop import LoopController
from .shaping import QFTResult, automatic_loop_shaping
from .templates import Templates

__all__ = ["QFTFamilyDesign", "design_qft_family"]


@dataclass(frozen=True)
class QFTFamilyDesign:
    """Spec of the method ``qft`` on a family of the user's own (:func:`design_qft_family`).

    Attributes
    ----------
    target : {"C1", "C2"}
    nominal : str
        The member the templates are taken about (a name of the family).
    start : LoopController
        The starting loop (structure and values; the shaper moves every factor).
    omega : tuple of float
        Design frequencies (rad/s), below the Nyquist frequency.
    mu, ms : float
        ``|T| <= mu`` and ``|S| <= ms`` at every template point.
    noise : float or None
        ``|C/(1+L)| <= noise`` above ``noise_from`` rad/s (None: no such bound).
    noise_from : float
    decay_rate : float
        Least decay rate (1/s) of every member's closed-loop poles.
    max_evals : int
        The shaper's CMA-ES budget.
    """

    target: str
    nominal: str
    start: LoopController
    omega: tuple
    mu: float = 1.3
    ms: float = 2.0
    noise: float | None = None
    noise_from: float = 0.0
    decay_rate: float = 0.0
    max_evals: int = 600

    def __post_init__(self):
        if self.target not in ("C1", "C2"):
            raise ValueError(f"qft: target must be 'C1' or 'C2', got {self.target!r}")
        if not isinstance(self.start, LoopController):
            raise ValueError(f"qft: start must be a LoopController, got "
                             f"{type(self.start).__name__}")
        w = np.asarray(self.omega, dtype=float)
        if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError(f"qft: omega must be positive design frequencies, got "
                             f"{self.omega!r}")
        if not (self.mu > 1 and self.ms > 1):
            raise ValueError(f"qft: mu and ms must exceed 1, got {self.mu!r} and {self.ms!r}")
        object.__setattr__(self, "omega", tuple(float(x) for x in w))


def design_qft_family(family, spec: QFTFamilyDesign) -> QFTResult:
    """The QFT design of :class:`QFTFamilyDesign` on ``family`` (module docstring).

    Every member is promised stable (``designed_for``), and ``verify()``
    re-checks the bounds with the discrete controller's own response.

    Examples
    --------
    A first-order lag with gains 1 and 2 and a one-sample delay, a PI start:

    >>> from robustdesign.analysis.models import as_family
    >>> fam = as_family([([[-1.0]], [[g]], [[1.0]], [[0.0]]) for g in (1.0, 2.0)], 0.01,
    ...                 delay=1)
    >>> start = LoopController(2.0, 0.01, zeros=((1.0,),), poles=((50.0,),))
    >>> spec = QFTFamilyDesign("C1", "P1", start, (0.5, 2.0, 8.0), max_evals=150)
    >>> r = design_qft_family(fam, spec)
    >>> r.shape.met, r.designed_for, r.verify(fam).ok
    (True, ('P1', 'P2'), True)
    """
    names = list(family.names)
    if spec.nominal not in names:
        raise ValueError(f"qft: nominal member {spec.nominal!r} is not in the family; its "
                         f"members: {', '.join(repr(n) for n in names)}")
    nyquist = np.pi / spec.start.h
    if max(spec.omega) >= nyquist:
        raise ValueError(f"qft: design frequencies must lie below the Nyquist frequency "
                         f"{nyquist:.4g} rad/s, got up to {max(spec.omega):g}")
    templates = Templates.from_family(family, np.asarray(spec.omega), nominal=spec.nominal)
    specs = [RobustStability(spec.mu), Sensitivity(spec.ms)]
    if spec.noise is not None:
        specs.append(ControlEffort(spec.noise, omega_range=(spec.noise_from, np.inf)))
    bounds = compute_bounds(specs, templates)
    res = automatic_loop_shaping(spec.start, bounds, family, nominal=family[spec.nominal],
                                 decay_rate=spec.decay_rate, max_evals=spec.max_evals,
                                 name=f"QFT {spec.target}")
    return replace(res, designed_for=tuple(names))
