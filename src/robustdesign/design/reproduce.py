"""Does a redesign reproduce a shipped pair?  By property, to a stated tolerance.

A design run twice in one process on one machine gives the same controller
bit for bit.  On another CPU, OpenBLAS runs other kernels (their sums in
another order), so the last digits of every factorization move, and an
iterative method (interior-point LMI solvers, D-K iteration, CMA-ES) can
land on another, equally good controller.  A redesign is therefore judged
by what the design promises, each method stating its tolerance in a
:class:`Reproducibility`:

* the same order as the shipped controller;
* the same frequency response within ``freqresp_rtol`` (relative, on the
  grid of :func:`comparison_grid`), unless the method is iterative and
  chaotic in its last digits (``freqresp_rtol=None``, with the reason);
* its own ``verify()`` holds;
* the pair meets every requirement of the benchmark, with the cost V within
  ``cost_rtol`` (relative) of the shipped pair's.

Examples
--------
>>> import robustdesign as rd
>>> pid = rd.reference_pid()
>>> comparison_error(pid, pid) == 0.0
True
>>> louder = rd.DiscreteController(pid.A, pid.B, 1.001 * pid.C, 1.001 * pid.D, pid.dt)
>>> round(comparison_error(louder, pid), 9)
0.001
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Reproducibility", "TargetReproduction", "PairReproduction", "comparison_grid",
           "comparison_error", "compare_pair"]

#: Frequency points of the comparison grid (log-spaced, 0.1 rad/s to 0.999 pi/h).
GRID_POINTS = 400

#: The relative error of a frequency response is taken against
#: ``max(|shipped(w)|, FLOOR * max |shipped|)``, so that a deep notch of the
#: shipped controller (|C| near 0) does not turn a harmless absolute
#: difference into a large relative one.
FLOOR = 1e-6


@dataclass(frozen=True)
class Reproducibility:
    """How closely a redesign from the shipped spec reproduces the shipped pair.

    Attributes
    ----------
    freqresp_rtol : float or None
        Largest relative difference of the frequency responses; None when the
        method is iterative and chaotic in its last digits (``chaotic`` says
        why), so that only the promises are compared.
    cost_rtol : float
        Largest relative difference of the pair's cost V.  V moves in steps:
        a settling time is counted in samples, and one sample more in one of
        the twelve settling terms moves V by about 1e-5 of itself, so the
        default 1e-4 allows a few such steps and nothing more.
    chaotic : str
        Why the controllers themselves are not compared (empty when they are).
    """

    freqresp_rtol: float | None = 1e-6
    cost_rtol: float = 1e-4
    chaotic: str = ""

    def __post_init__(self):
        if self.freqresp_rtol is None and not self.chaotic:
            raise ValueError("Reproducibility: say why the controllers are not compared "
                             "(chaotic='...') when freqresp_rtol is None")
        for name in ("freqresp_rtol", "cost_rtol"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"Reproducibility: {name} must be a positive number, got {v!r}")


def comparison_grid(h: float, n: int = GRID_POINTS) -> np.ndarray:
    """The frequencies (rad/s) on which controllers are compared: 0.1 to 0.999 pi/h."""
    return np.logspace(-1.0, np.log10(0.999 * np.pi / h), n)


def comparison_error(fresh, shipped, omega=None) -> float:
    """Largest relative difference of two controllers' frequency responses.

    ``max_w |fresh(w) - shipped(w)| / max(|shipped(w)|, FLOOR max_w |shipped|)``
    on ``omega`` (default :func:`comparison_grid`).
    """
    omega = comparison_grid(shipped.dt) if omega is None else np.asarray(omega, float)
    a, b = np.asarray(fresh.freqresp(omega)), np.asarray(shipped.freqresp(omega))
    scale = np.maximum(np.abs(b), FLOOR * np.abs(b).max())
    return float(np.max(np.abs(a - b) / scale))


@dataclass
class TargetReproduction:
    """One controller (C1 or C2) of a redesign beside the shipped one."""

    target: str
    order: int
    shipped_order: int
    freqresp_error: float
    verified: bool
    failures: list[str] = field(default_factory=list)


@dataclass
class PairReproduction:
    """A redesigned pair beside the shipped pair, judged by the method's tolerance.

    ``ok`` is True when every check of the module docstring holds; ``failures``
    names each one that does not.  Printing gives a table.
    """

    method: str
    tolerance: Reproducibility
    targets: list[TargetReproduction]
    V: float | None
    shipped_V: float | None
    met: bool
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures

    def table(self) -> str:
        tol = self.tolerance
        fr = "not compared" if tol.freqresp_rtol is None else f"<= {tol.freqresp_rtol:.0e}"
        lines = [f"{self.method}: redesign vs shipped (frequency response {fr}, "
                 f"V within {tol.cost_rtol:.0e} relative)",
                 f"  {'':3} {'order':>9} {'|dC|/|C|':>10} {'verify':>7}"]
        for t in self.targets:
            lines.append(f"  {t.target:3} {t.order:>4} / {t.shipped_order:<3} "
                         f"{t.freqresp_error:10.2e} {'holds' if t.verified else 'FAILS':>7}")
        v = "unstable" if self.V is None else f"{self.V:.6f}"
        sv = "unstable" if self.shipped_V is None else f"{self.shipped_V:.6f}"
        lines.append(f"  V {v} (shipped {sv}); requirements "
                     f"{'all met' if self.met else 'NOT met'}")
        if tol.chaotic:
            lines.append(f"  controllers not compared: {tol.chaotic}")
        lines.append("  reproduced" if self.ok else "  NOT reproduced: " + "; ".join(self.failures))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def _target(key, result, shipped, family, tol) -> TargetReproduction:
    ctrl = getattr(result, "controller", result)
    err = comparison_error(ctrl, shipped)
    verified = bool(result.verify(family).ok) if hasattr(result, "verify") else True
    t = TargetReproduction(key, ctrl.order, shipped.order, err, verified)
    if ctrl.order != shipped.order:
        t.failures.append(f"{key}: order {ctrl.order}, shipped {shipped.order}")
    if tol.freqresp_rtol is not None and not err <= tol.freqresp_rtol:
        t.failures.append(f"{key}: frequency response {err:.2e} off (tolerance "
                          f"{tol.freqresp_rtol:.0e})")
    if not verified:
        t.failures.append(f"{key}: its own verify() fails")
    return t


def compare_pair(method: str, fresh: dict, shipped: dict, tolerance: Reproducibility,
                 family=None, evaluator=None, shipped_V: float | None = None
                 ) -> PairReproduction:
    """Judge a redesigned pair against the shipped one.

    Parameters
    ----------
    method : str
        The method's name (for the table).
    fresh : dict
        ``{"C1": r, "C2": r}``: design results (their ``verify`` is run on
        ``family``) or bare controllers (nothing to verify).
    shipped : dict
        ``{"C1": DiscreteController, "C2": DiscreteController}``.
    tolerance : Reproducibility
    family : PlantFamily, optional
        For ``verify``; default every benchmark model at every gear slope.
    evaluator : Evaluator, optional
        Default a new one on the shipped definition.
    shipped_V : float, optional
        The shipped pair's V, when already known (else it is evaluated).

    Returns
    -------
    PairReproduction
    """
    from ..analysis.family import PlantFamily
    from ..evaluation import Evaluator

    evaluator = evaluator if evaluator is not None else Evaluator(keep_signals=False)
    family = family if family is not None else PlantFamily.from_benchmark(evaluator.bench)
    targets = [_target(k, fresh[k], shipped[k], family, tolerance) for k in ("C1", "C2")]
    ctrl = {k: getattr(fresh[k], "controller", fresh[k]) for k in ("C1", "C2")}
    ev = evaluator.evaluate(ctrl["C1"], ctrl["C2"])
    if shipped_V is None:
        shipped_V = evaluator.evaluate(shipped["C1"], shipped["C2"]).V
    rep = PairReproduction(method, tolerance, targets, ev.V, shipped_V, ev.met,
                           [f for t in targets for f in t.failures])
    if not ev.met:
        rep.failures.append("requirements not met: " + "; ".join(ev.failures[:3]))
    if ev.V is None or shipped_V is None:
        rep.failures.append("no cost V (an unstable model)")
    elif not abs(ev.V - shipped_V) <= tolerance.cost_rtol * abs(shipped_V):
        rep.failures.append(f"V {ev.V:.6f} vs shipped {shipped_V:.6f} "
                            f"({abs(ev.V / shipped_V - 1):.1e} relative; tolerance "
                            f"{tolerance.cost_rtol:.0e})")
    return rep
