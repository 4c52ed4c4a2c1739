"""What the registry knows of a design method: :class:`Method`.

A method module (``design/hinf/method.py``, ``design/qft/design.py``, ...) ends with
one ``METHOD = Method(...)``; :mod:`robustdesign.design.registry` lists the
modules.  The entry point's signature is the contract::

    design(family, spec, *, partner=None, bench=None, progress=None) -> DesignResult

``family`` is the :class:`~robustdesign.analysis.family.PlantFamily` (a
single-model method picks its design member by the name in ``spec``);
``spec`` is an instance of ``spec_type`` and says which controller it is
(``spec.target``, "C1" or "C2"); ``partner`` is the C1 result when C2 is
designed (C2 is judged with it, and some methods start from it);
``progress(text)`` receives one line per step.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .reproduce import Reproducibility

__all__ = ["Method", "TARGETS", "BOX_RADIUS", "target_members", "promised_members"]

#: The two controllers of the benchmark.
TARGETS = ("C1", "C2")

#: The closed-loop spectral radius a C2 designed for a box must stay below over that box.
BOX_RADIUS = 0.9997


def target_members(family, target: str):
    """The members a controller must stabilize: Mnom's for C1, all for C2; on a family
    of the user's own plant (no Mnom), every member for either.

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> fam = PlantFamily.from_benchmark(sets=("nom", "M1"))
    >>> len(target_members(fam, "C1")), len(target_members(fam, "C2"))
    (5, 55)
    >>> import control
    >>> from robustdesign.analysis.models import as_family
    >>> own = as_family([control.tf([1], [1, 0]), control.tf([2], [1, 0])], 0.01)
    >>> [m.name for m in target_members(own, "C1")]
    ['P1', 'P2']
    """
    if target not in TARGETS:
        raise ValueError(f"target must be 'C1' or 'C2', got {target!r}")
    if any(m.set == "own" for m in family):
        return family
    return family.nominal() if target == "C1" else family


def promised_members(family, member) -> tuple[str, ...]:
    """The members a single-model design without reduction promises to stabilize.

    On the benchmark's family, the design member (the reduction judges the
    rest on the evaluator); on a family of the user's own plant (members of
    set ``"own"``, :func:`robustdesign.analysis.models.as_family`), every
    member, so that ``verify`` checks the whole family.

    Examples
    --------
    >>> import control
    >>> from robustdesign.analysis.models import as_family
    >>> fam = as_family([control.tf([1], [1, 0]), control.tf([2], [1, 0])], 0.01)
    >>> promised_members(fam, fam["P1"])
    ('P1', 'P2')
    """
    if any(m.set == "own" for m in family):
        return tuple(m.name for m in family)
    return (member.name,)


@dataclass(frozen=True)
class Method:
    """A registered design method.

    Attributes
    ----------
    name : str
        Its name on the command line and in file names (``name_C1.json``).
    summary : str
        One line for ``robustdesign design --help``.
    spec_type : type or tuple of type
        The class (classes) of its spec objects.
    design : callable
        The entry point (module docstring).
    defaults : callable
        ``defaults() -> {"C1": spec, "C2": spec}``: the shipped designs.
    quick : callable
        ``quick() -> spec``: a C1 spec that runs in seconds, for the contract test.
    reproducibility : Reproducibility
        How closely a redesign from ``defaults()`` reproduces the shipped pair on
        another machine (:mod:`.reproduce`).
    benchmark_only : str
        Why its specs design on the benchmark's own model whatever the family
        (empty: they design on any family); ``design_pair`` refuses a family of
        the user's own plant with this reason...
    own_specs : tuple of type
        ...unless every spec is one of these (specs for any plant).

    Examples
    --------
    >>> from robustdesign.design.registry import get
    >>> m = get("loopshape")
    >>> m.name, sorted(m.defaults())
    ('loopshape', ['C1', 'C2'])
    """

    name: str
    summary: str
    spec_type: type
    design: Callable
    defaults: Callable[[], dict]
    quick: Callable[[], object]
    reproducibility: Reproducibility = field(default_factory=Reproducibility)
    benchmark_only: str = ""
    own_specs: tuple = ()
