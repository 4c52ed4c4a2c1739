"""An uncertainty box of the user's own plant: a function of named parameters.

``ModelBox(model, ranges, h, delay)`` is the analogue of
:class:`~robustdesign.analysis.uncertainty.UncertaintyBox` for any SISO plant:
``model(**values)`` returns the plant at parameter values (a python-control
model, ``(A, B, C, D)``, a :class:`~robustdesign.plant.LinearPlant`, or a list
of them, e.g. one per operating point), and ``ranges`` gives each named
parameter's ``(lower, upper)`` or ``(lower, nominal, upper)`` in its own units.
Points are normalized coordinates ``t`` in ``[-1, 1]^n`` with the piecewise
linear map of :mod:`robustdesign.analysis.uncertainty` (nominal at 0), so
``corners()``, ``sample()``, ``scaled()`` and ``members()`` work as on the
benchmark's boxes, and :func:`robustdesign.analysis.robust_stability` takes the
box (:mod:`robustdesign.analysis.model_robust`).

Examples
--------
A two-mass servo with uncertain stiffness (motor-side angle per motor torque):

>>> import control
>>> def servo(k, J1=1e-3, J2=2e-3, c=0.01):
...     s = control.tf("s")
...     return (J2 * s**2 + c * s + k) / (s * (J1 * J2 * s**3 + c * (J1 + J2) * s**2
...                                           + k * (J1 + J2) * s))
>>> box = ModelBox(servo, {"k": (40.0, 60.0)}, h=1e-3, delay=1, name="servo")
>>> box.dim, box.nominal.tolist(), box.values([[1.0]]).tolist()
(1, [50.0], [[60.0]])
>>> [m.name for m in box.members([-1.0])], box.factors([0.5])
(['servo k=40'], {'k': 55.0})
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping

import numpy as np

from ..sampled import zoh
from .family import FamilyMember, PlantFamily
from .models import PlantError, siso_matrices, plant_member
from ._ranges import RangeBox, RangeParameter, UncertaintyError, finite_value, checked_range

__all__ = ["ModelParameter", "ModelBox"]


@dataclass(frozen=True)
class ModelParameter(RangeParameter):
    """One named parameter of the user's model in ``[lower, upper]``, in its own units.

    The map from normalized coordinates and its inverse are those of the
    benchmark's :class:`~robustdesign.analysis.uncertainty.UncertainParameter`
    (:class:`~robustdesign.analysis._ranges.RangeParameter`); any real range
    is allowed (the model function decides what is physical).

    Examples
    --------
    >>> p = ModelParameter("k", 40.0, 60.0, 50.0)
    >>> p.value(-1.0), p.scaled(2.0).upper
    (40.0, 70.0)
    """

    name: str
    lower: float
    upper: float
    nominal: float

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name.isidentifier()):
            raise UncertaintyError(f"parameter name {self.name!r} must be a Python identifier "
                                   "(it is passed to the model function by name)")
        lo, hi, nom = checked_range(self.name, self.lower, self.upper, self.nominal)
        for k, v in (("lower", lo), ("upper", hi), ("nominal", nom)):
            object.__setattr__(self, k, v)

    @property
    def max_scale(self) -> float:
        """Any scale keeps the range valid (the model function judges the values)."""
        return math.inf

    def scaled(self, k: float) -> "ModelParameter":
        """The range grown (``k > 1``) or shrunk about the nominal by ``k``."""
        k = finite_value(k, "scale factor")
        if not k > 0:
            raise UncertaintyError(f"scale factor must be positive, got {k:g}")
        return ModelParameter(self.name, self.nominal - k * (self.nominal - self.lower),
                              self.nominal + k * (self.upper - self.nominal), self.nominal)


def _parameter(name: str, rng) -> ModelParameter:
    try:
        vals = [float(v) for v in rng]
    except (TypeError, ValueError):
        raise UncertaintyError(f"range of {name} must be (lower, upper) or (lower, nominal, "
                               f"upper), got {rng!r}") from None
    if len(vals) == 2:
        return ModelParameter(name, vals[0], vals[1], 0.5 * (vals[0] + vals[1]))
    if len(vals) == 3:
        return ModelParameter(name, vals[0], vals[2], vals[1])
    raise UncertaintyError(f"range of {name} must be (lower, upper) or (lower, nominal, "
                           f"upper), got {rng!r}")


class ModelBox(RangeBox):
    """A box of named parameters of the user's plant (module docstring).

    Parameters
    ----------
    model : callable
        ``model(**values) ->`` a SISO plant (python-control model, ``(A, B,
        C, D)``, LinearPlant) or a list of them; continuous models are
        sampled by ZOH at ``h``, discrete ones must be at ``h``.
    ranges : dict
        Name -> ``(lower, upper)`` (nominal at the midpoint) or ``(lower,
        nominal, upper)``.
    h : float
        The controller's sample time (s).
    delay : int
        Measurement delay in samples.
    name : str
    fixed : dict, optional
        Further keyword arguments passed to ``model`` unchanged.
    """

    def __init__(self, model: Callable, ranges: Mapping[str, Iterable[float]], h: float,
                 delay: int = 0, name: str = "box", fixed: Mapping | None = None):
        if not callable(model):
            raise UncertaintyError(f"model must be a function of the named parameters, got "
                                   f"{type(model).__name__}")
        if not ranges:
            raise UncertaintyError("a box needs at least one uncertain parameter")
        self.model_fn, self.h, self.delay, self.name = model, float(h), int(delay), str(name)
        self.fixed = dict(fixed or {})
        self.parameters = tuple(p if isinstance(p, ModelParameter) else _parameter(n, p)
                                for n, p in ranges.items())
        self._check_model()

    def _check_model(self) -> None:
        """Evaluate the model at the nominal once: a bad function fails here, named."""
        try:
            #: Models the function returns (at the nominal; every point must agree).
            self.n_models = len(self.members(np.zeros(self.dim)))
        except PlantError as exc:
            raise UncertaintyError(f"the model at the nominal ({self.label(np.zeros(self.dim))})"
                                   f": {exc}") from None
        except TypeError as exc:
            raise UncertaintyError(f"model({', '.join(f'{n}=...' for n in self.names)}) "
                                   f"failed: {exc}") from None

    # -- the box -------------------------------------------------------------------
    def __getitem__(self, name: str) -> ModelParameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise UncertaintyError(f"no parameter {name!r} in box {self.name!r}; it has "
                               f"{', '.join(self.names)}")

    def __repr__(self) -> str:
        return (f"ModelBox({self.name!r}: " + ", ".join(
            f"{p.name} in [{p.lower:g}, {p.upper:g}]" for p in self.parameters) + ")")

    def factors(self, point) -> dict[str, float]:
        """Parameter values at one point, by name (the benchmark box's ``factors``)."""
        return {n: float(v) for n, v in zip(self.names, self.values(point))}

    def coordinates(self, values: Mapping[str, float]) -> np.ndarray:
        """Normalized point of parameter values (missing names at their nominal)."""
        unknown = [n for n in values if n not in self.names]
        if unknown:
            raise UncertaintyError(f"no parameter {unknown[0]!r} in box {self.name!r}; it has "
                                   f"{', '.join(self.names)}")
        return np.array([p.coordinate(values.get(p.name, p.nominal)) for p in self.parameters])

    def scaled(self, k: float) -> "ModelBox":
        """The box grown or shrunk about the nominal by ``k``."""
        out = object.__new__(ModelBox)
        out.__dict__.update(self.__dict__)
        out.parameters = tuple(p.scaled(k) for p in self.parameters)
        out.name = f"{self.name} x{k:.4g}"
        return out

    # -- models --------------------------------------------------------------------
    def label(self, point) -> str:
        """``"k=52.5 c=0.01"``: the parameter values, 4 digits."""
        return " ".join(f"{n}={v:.4g}" for n, v in zip(self.names, self.values(point)))

    def model(self, point) -> list:
        """The user's model(s) at a normalized point, as a list."""
        out = self.model_fn(**self.fixed, **self.factors(point))
        return list(out) if isinstance(out, list) else [out]

    def members(self, point, delay: int | None = None, name: str | None = None
                ) -> list[FamilyMember]:
        """The sampled models (:class:`FamilyMember`) at a point, one per model returned."""
        d = self.delay if delay is None else int(delay)
        base = name or f"{self.name} {self.label(point)}"
        models = self.model(point)
        return [plant_member(m, self.h, d, base if len(models) == 1 else f"{base} #{i + 1}")
                for i, m in enumerate(models)]

    def family(self, points: Iterable, delay: int | None = None) -> PlantFamily:
        """A :class:`PlantFamily` of several points."""
        out = []
        for t in points:
            out += self.members(t, delay)
        return PlantFamily(out)

    def sampled(self, point) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``(Ad, Bd, C)`` of each model at a point, without the delay (fast path)."""
        out = []
        for m in self.model(point):
            A, B, C, D, dt = siso_matrices(m)
            if np.any(D != 0):
                raise PlantError("the plant has direct feedthrough (D != 0)")
            out.append((A, B, C) if dt is not None else (*zoh(A, B, self.h), C))
        return out
