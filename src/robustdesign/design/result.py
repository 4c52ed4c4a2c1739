"""The contract every design method keeps: a :class:`DesignResult`.

Each registered method's entry point (see :mod:`robustdesign.design.registry`)
takes the plant family and a spec object and returns a subclass of
:class:`DesignResult`:

* ``controller`` - the discrete controller at the benchmark's sample time
  (never None: an infeasible design raises :class:`DesignError`);
* ``bound`` - a :class:`DesignBound`, the figure the method promises (its name,
  value and what it bounds: a gamma, an epsilon, a bound margin, ...);
* ``verify(family)`` - a :class:`Verification` that re-checks the promise by
  independent means (a frequency grid, closed-loop poles, the evaluator) and
  the stability of every member the design was made for;
* ``table()`` and ``plot()``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controller import DiscreteController

__all__ = ["Check", "DesignBound", "DesignError", "DesignResult", "Verification", "stability_checks",
           "reduction_check"]

#: ``reduction_check``: the grid error of a reduced controller may exceed the proven
#: bound by this (relative) plus ``BOUND_ATOL`` (rounding of the two responses).
BOUND_RTOL = 1e-9
#: Absolute part of that allowance (a bound of 0: nothing was discarded).
BOUND_ATOL = 1e-12


class DesignError(ValueError):
    """A design that cannot deliver a controller (the message says why)."""


@dataclass(frozen=True)
class DesignBound:
    """The figure a design promises.

    Attributes
    ----------
    name : str
        Its symbol ("gamma", "epsilon", ...).
    value : float
    bounds : str
        What it bounds, in words.
    upper : bool
        True if ``value`` is an upper bound of that quantity (a gamma), False
        if a lower bound (a margin, an epsilon).

    Examples
    --------
    >>> print(DesignBound("gamma", 1.25, "||F_l(P, K)||_oo"))
    gamma = 1.25 (upper bound of ||F_l(P, K)||_oo)
    """

    name: str
    value: float
    bounds: str
    upper: bool = True

    def __str__(self) -> str:
        kind = "upper" if self.upper else "lower"
        return f"{self.name} = {self.value:.6g} ({kind} bound of {self.bounds})"


@dataclass(frozen=True)
class Check:
    """One re-checked promise: ``value`` against ``limit``, and whether it holds."""

    name: str
    value: float
    limit: float
    ok: bool

    def __str__(self) -> str:
        return (f"{'ok  ' if self.ok else 'FAIL'} {self.name}: {self.value:.6g} "
                f"(limit {self.limit:.6g})")


@dataclass(frozen=True)
class Verification:
    """The outcome of :meth:`DesignResult.verify`: every check and the verdict.

    Examples
    --------
    >>> v = Verification("demo", (Check("spectral radius", 0.99, 1.0, True),))
    >>> v.ok, bool(v)
    (True, True)
    >>> print(v)
    demo verification: holds
      ok   spectral radius: 0.99 (limit 1)
    """

    method: str
    checks: tuple[Check, ...]

    @property
    def ok(self) -> bool:
        """True when every check holds."""
        return all(c.ok for c in self.checks)

    @property
    def failures(self) -> list[Check]:
        """The checks that do not hold."""
        return [c for c in self.checks if not c.ok]

    def __bool__(self) -> bool:
        return self.ok

    def table(self) -> str:
        """One line per check."""
        head = f"{self.method} verification: {'holds' if self.ok else 'FAILS'}"
        return "\n".join([head] + [f"  {c}" for c in self.checks])

    def __str__(self) -> str:
        return self.table()


def stability_checks(controller: DiscreteController, family, names) -> list[Check]:
    """One :class:`Check` per named member: its closed-loop spectral radius below 1.

    The poles are those of the sampled loop with the delay line
    (:meth:`FamilyMember.closed_loop_poles`), computed afresh.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.family import PlantFamily
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> [c.ok for c in stability_checks(reference_pid(), fam, [fam[0].name])]
    [True]
    """
    out = []
    for name in names:
        r = float(np.abs(family[name].closed_loop_poles(controller)).max())
        out.append(Check(f"closed-loop spectral radius on {name}", r, 1.0, r < 1.0))
    return out


def reduction_check(reduction, n_grid: int = 2000) -> Check:
    """The balanced-truncation promise re-checked on a frequency grid.

    ``max_omega |C(e^{j w h}) - C_r(e^{j w h})| <= 2 sum(discarded Hankel
    singular values)`` (Enns 1984; Al-Saggaf & Franklin 1987), the left side
    from the two controllers' frequency responses on a log grid to Nyquist.

    Examples
    --------
    >>> from robustdesign.analysis.convert import balanced_truncation
    >>> c = DiscreteController.from_tf([1.0, 0.2, 0.01], [1.0, -0.9, 0.2], 0.0005)
    >>> reduction_check(balanced_truncation(c, 1)).ok
    True
    """
    h = reduction.original.dt
    omega = np.logspace(-2, np.log10(np.pi / h), n_grid)
    err = float(np.abs(reduction.original.freqresp(omega)
                       - reduction.controller.freqresp(omega)).max())
    return Check("reduction error max|C - C_r| (grid)", err, reduction.bound,
                 err <= reduction.bound * (1 + BOUND_RTOL) + BOUND_ATOL)


@dataclass(frozen=True, eq=False)
class DesignResult:
    """A designed controller with what was computed on the way.

    Attributes
    ----------
    method : str
        The registered method's name ("hinf", "loopshape", "qft", ...).
    controller : DiscreteController
        The discrete controller at the benchmark's sample time.
    info : dict
        Scalar figures of the design (name -> value), printed by :meth:`table`.
    designed_for : tuple of str
        Names of the family members whose loops the design promises stable
        (keyword-only; the registered entry points fill it in).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> r = DesignResult("example", reference_pid(), {"gamma": 1.25})
    >>> print(r.table().splitlines()[0])
    example design: reference PID (order 2)
    >>> DesignResult("example", None)
    Traceback (most recent call last):
    ...
    TypeError: example: a design result holds a DiscreteController, got NoneType
    """

    method: str
    controller: DiscreteController
    info: dict[str, Any] = field(default_factory=dict)
    designed_for: tuple[str, ...] = field(default=(), kw_only=True)

    def __post_init__(self):
        if not isinstance(self.controller, DiscreteController):
            raise TypeError(f"{self.method}: a design result holds a DiscreteController, "
                            f"got {type(self.controller).__name__}")

    @property
    def bound(self) -> DesignBound:
        """The figure the method promises (each method defines it)."""
        raise NotImplementedError(f"{type(self).__name__} does not state a bound")

    def verify(self, family) -> Verification:
        """Re-check the promise by independent means (each method defines it).

        The base class checks only the stability of the members in
        ``designed_for``.
        """
        return Verification(self.method, tuple(
            stability_checks(self.controller, family, self.designed_for)))

    def table(self) -> str:
        """The design's figures, one per line."""
        lines = [f"{self.method} design: {self.controller.name} (order {self.controller.order})"]
        width = max((len(k) for k in self.info), default=0)
        for k, v in self.info.items():
            text = f"{v:.6g}" if isinstance(v, float) else str(v)
            lines.append(f"  {k:<{width}}  {text}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def plot(self, fig=None):
        """The controller's Bode diagram (``plotting.comparison.plot_controller_bode``);
        methods with more telling figures override it."""
        from ..plotting.comparison import plot_controller_bode

        h = self.controller.dt
        f = np.logspace(-1, np.log10(0.5 / h), 400)
        return plot_controller_bode(f, {self.controller.name:
                                        self.controller.freqresp(2 * np.pi * f)}, fig)

    def save(self, path) -> None:
        """Write the controller to ``path`` (JSON or .mat)."""
        self.controller.save(path)
