"""Uncertain real parameters and boxes of them: the benchmark's M1 and M2 boxes.

A model of the benchmark is the nominal plant scaled by twelve factors, the
columns of ``model_sets.csv`` (``Jm Ja1 Ja2 Ja3 k1 k2 k3 d1 d2 d3 fm fa``;
``k1`` scales the whole gear curve, ``fa`` the three arm frictions).  An
:class:`UncertainParameter` is one factor with its range; an
:class:`UncertaintyBox` is an ordered set of them (the other factors stay at
1), the analogue of MATLAB's ``ureal`` objects (Robust Control Toolbox).

Normalized coordinates
----------------------
A point of a box is given in normalized coordinates ``t`` in ``[-1, 1]^n``,
nominal at ``t = 0``.  For a factor with range ``[lower, upper]`` around
``nominal`` the map is piecewise linear::

    f(t) = nominal + t (upper - nominal)    for t >= 0
    f(t) = nominal + t (nominal - lower)    for t <  0

(affine, ``f = nominal + t r``, when the range is symmetric, as in the
benchmark's boxes; the LFT of a design then reads ``f = c + r delta`` with
:attr:`UncertainParameter.center` and :attr:`UncertainParameter.radius`).
Scaling a box by ``k`` about its nominal (:meth:`UncertaintyBox.scaled`) maps
``[-1, 1]`` to ``[-k, k]`` in these coordinates: robstab's robust stability
margin is the largest such ``k`` for which every model is stable.

The boxes M1 and M2 come from ``[uncertainty]`` of the definition
(BENCHMARK.md, "Uncertainty boxes"): factor ``f`` in ``[1 - r, 1 + r]``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..benchmark import Benchmark, load_benchmark
from ..benchmark.definition import FACTOR_FIELDS
from ._ranges import (SAMPLING_METHODS, RangeBox, RangeParameter, UncertaintyError, finite_value,
                      box_corners, box_samples, checked_range)
from ..plant import Plant
from .family import FamilyMember, PlantFamily

__all__ = ["UncertaintyError", "UncertainParameter", "UncertaintyBox", "FACTOR_FIELDS",
           "SAMPLING_METHODS", "off_nominal"]

@dataclass(frozen=True)
class UncertainParameter(RangeParameter):
    """One uncertain factor of the plant: ``name`` in ``[lower, upper]``.

    Parameters
    ----------
    name : str
        A factor of ``model_sets.csv`` (:data:`FACTOR_FIELDS`).
    lower, upper : float
        The factor's range; ``0 < lower <= nominal <= upper``, ``lower < upper``
        (a factor multiplies a physical parameter, which must stay positive).
    nominal : float
        The factor at ``t = 0`` (1: the nominal model).

    Examples
    --------
    >>> p = UncertainParameter("k1", 0.7, 1.2)
    >>> p.value(-1.0), p.value(0.5), round(p.coordinate(1.1), 12)
    (0.7, 1.1, 0.5)
    >>> q = UncertainParameter.relative("Jm", 0.1).scaled(2.0)
    >>> round(q.lower, 12), round(q.upper, 12), round(q.max_scale, 12)
    (0.8, 1.2, 5.0)
    """

    name: str
    lower: float
    upper: float
    nominal: float = 1.0

    def __post_init__(self):
        if self.name not in FACTOR_FIELDS:
            raise UncertaintyError(f"unknown uncertain parameter {self.name!r}; factors are "
                                   f"{', '.join(FACTOR_FIELDS)}")
        lo, hi, nom = checked_range(self.name, self.lower, self.upper, self.nominal)
        if lo <= 0:
            raise UncertaintyError(f"range of {self.name} makes a physical parameter "
                                   f"non-positive: lower factor {lo:g} <= 0")
        for k, v in (("lower", lo), ("upper", hi), ("nominal", nom)):
            object.__setattr__(self, k, v)

    @classmethod
    def relative(cls, name: str, half_range: float,
                 upper_half_range: float | None = None) -> "UncertainParameter":
        """``[1 - r, 1 + r_up]`` about the nominal 1 (``r_up = r`` by default).

        Examples
        --------
        >>> UncertainParameter.relative("d1", 0.5).lower
        0.5
        """
        r = finite_value(half_range, f"half-range of {name}")
        ru = r if upper_half_range is None else finite_value(upper_half_range,
                                                         f"upper half-range of {name}")
        if r < 0 or ru < 0:
            raise UncertaintyError(f"half-range of {name} must be >= 0, got {min(r, ru):g}")
        return cls(name, 1.0 - r, 1.0 + ru)

    @property
    def max_scale(self) -> float:
        """Largest ``k`` for which :meth:`scaled` keeps the factor positive (exclusive)."""
        down = self.nominal - self.lower
        return math.inf if down == 0 else self.nominal / down

    def scaled(self, k: float) -> "UncertainParameter":
        """The range grown (``k > 1``) or shrunk about the nominal by ``k``."""
        k = finite_value(k, "scale factor")
        if not k > 0:
            raise UncertaintyError(f"scale factor must be positive, got {k:g}")
        lo = self.nominal - k * (self.nominal - self.lower)
        hi = self.nominal + k * (self.upper - self.nominal)
        if lo <= 0:
            raise UncertaintyError(f"scaling by {k:g} makes {self.name} non-positive "
                                   f"(lower factor {lo:g}); the limit is {self.max_scale:g}")
        return UncertainParameter(self.name, lo, hi, self.nominal)


class UncertaintyBox(RangeBox):
    """An ordered box of uncertain factors; the factors not in it stay at 1.

    Parameters
    ----------
    parameters : sequence of UncertainParameter
        At least one, distinct names.
    bench : Benchmark, optional
        The definition whose nominal plant the factors scale (default: shipped).
    name : str
        A label ("M2", "custom", ...).

    Examples
    --------
    >>> box = UncertaintyBox.from_benchmark(set="M2")
    >>> box.dim, box.names[:3], box.corners().shape
    (12, ('Jm', 'Ja1', 'Ja2'), (4096, 12))
    >>> box.factors(np.ones(12))["k1"], box.plant(np.zeros(12)).gear.slopes[-1]
    (1.3, 100.0)
    >>> small = UncertaintyBox.from_ranges({"k1": (0.8, 1.2), "Jm": 0.1})
    >>> [m.name for m in small.members([1.0, 0.0])][-1]
    'k1=1.2 Jm=1 / k1=120'
    """

    def __init__(self, parameters: Sequence[UncertainParameter], bench: Benchmark | None = None,
                 name: str = "custom"):
        params = tuple(parameters)
        if not params:
            raise UncertaintyError("an uncertainty box needs at least one uncertain parameter")
        for p in params:
            if not isinstance(p, UncertainParameter):
                raise UncertaintyError(f"a box holds UncertainParameter objects, got "
                                       f"{type(p).__name__}")
        names = [p.name for p in params]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise UncertaintyError(f"parameter(s) {', '.join(dup)} appear more than once")
        self.parameters = params
        self.bench = bench if bench is not None else load_benchmark()
        self.name = str(name)

    # -- construction ------------------------------------------------------------
    @classmethod
    def from_benchmark(cls, bench: Benchmark | None = None, set: str = "M2") -> "UncertaintyBox":
        """The box of model set ``set`` from the definition's ``[uncertainty]``.

        Factors with a zero half-range are left out (they are not uncertain).

        Examples
        --------
        >>> UncertaintyBox.from_benchmark(set="M1")["Jm"].upper
        1.05
        """
        bench = bench if bench is not None else load_benchmark()
        if set not in bench.uncertainty:
            known = ", ".join(bench.uncertainty) or "none"
            raise UncertaintyError(f"unknown uncertainty box {set!r}; the definition has "
                                   f"{known}")
        spec = bench.uncertainty[set]
        params = [UncertainParameter.relative(f, r) for f, r in spec.half_ranges.items() if r > 0]
        return cls(params, bench, set)

    @classmethod
    def from_model(cls, model, ranges, h: float, delay: int = 0, name: str = "box",
                   fixed=None):
        """A box of the user's own plant: ``model(**values)`` over named ``ranges``.

        Returns a :class:`~robustdesign.analysis.model_box.ModelBox` (its
        docstring: the model function, ranges in the parameters' units, ZOH at
        ``h`` with ``delay`` samples); corners, samples, members and
        :func:`~robustdesign.analysis.robust_stability` work on it as on this
        class.

        Examples
        --------
        >>> import control
        >>> box = UncertaintyBox.from_model(lambda k: control.tf([k], [1, 1, 0]),
        ...                                 {"k": (1.0, 3.0)}, h=0.01)
        >>> box.corners().tolist(), box.factors([1.0])
        ([[-1.0], [1.0]], {'k': 3.0})
        """
        from .model_box import ModelBox

        return ModelBox(model, ranges, h, delay, name, fixed)

    @classmethod
    def from_ranges(cls, ranges: Mapping[str, float | tuple[float, float]],
                    bench: Benchmark | None = None, name: str = "custom") -> "UncertaintyBox":
        """A box from ``{factor: r}`` (``[1 - r, 1 + r]``) or ``{factor: (lower, upper)}``.

        Examples
        --------
        >>> b = UncertaintyBox.from_ranges({"k1": 0.3, "d1": (0.9, 1.5)})
        >>> b["d1"].symmetric, b.lower.tolist()
        (False, [0.7, 0.9])
        """
        params = []
        for f, r in ranges.items():
            if isinstance(r, (tuple, list)):
                if len(r) != 2:
                    raise UncertaintyError(f"range of {f} must be (lower, upper), got {r!r}")
                params.append(UncertainParameter(f, r[0], r[1]))
            else:
                params.append(UncertainParameter.relative(f, r))
        return cls(params, bench, name)

    # -- description -------------------------------------------------------------
    @property
    def max_scale(self) -> float:
        """Largest scale factor keeping every physical parameter positive (exclusive)."""
        return min(p.max_scale for p in self.parameters)

    def __getitem__(self, name: str) -> UncertainParameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"{name!r} is not a parameter of box {self.name!r} ({', '.join(self.names)})")

    def __repr__(self) -> str:
        return f"UncertaintyBox({self.name!r}, {self.dim} parameters: {', '.join(self.names)})"

    def table(self) -> str:
        """One line per parameter: name, lower, nominal, upper.

        Examples
        --------
        >>> print(UncertaintyBox.from_ranges({"k1": 0.3}, name="k1 only").table())
        box 'k1 only': 1 uncertain factor(s), others at 1
        factor    lower  nominal    upper
        k1       0.7000   1.0000   1.3000
        """
        lines = [f"box {self.name!r}: {self.dim} uncertain factor(s), others at 1",
                 f"{'factor':<6} {'lower':>8} {'nominal':>8} {'upper':>8}"]
        lines += [f"{p.name:<6} {p.lower:8.4f} {p.nominal:8.4f} {p.upper:8.4f}"
                  for p in self.parameters]
        return "\n".join(lines)

    __str__ = table

    # -- points ------------------------------------------------------------------
    def factor_array(self, points) -> np.ndarray:
        """All twelve factors (:data:`FACTOR_FIELDS` order) at point(s), ``(..., 12)``."""
        v = self.values(points)
        out = np.ones(v.shape[:-1] + (len(FACTOR_FIELDS),))
        for i, name in enumerate(self.names):
            out[..., FACTOR_FIELDS.index(name)] = v[..., i]
        return out

    def factors(self, point) -> dict[str, float]:
        """All twelve factors at one point, as ``Plant.from_factors`` takes them."""
        return {f: float(v) for f, v in zip(FACTOR_FIELDS, self.factor_array(point))}

    def coordinates(self, factors: Mapping[str, float]) -> np.ndarray:
        """Normalized point of a factor dict (factors outside the box must be 1).

        Examples
        --------
        >>> round(float(UncertaintyBox.from_benchmark(set="M2").coordinates({"k1": 1.15})[4]), 12)
        0.5
        """
        unknown = [f for f in factors if f not in FACTOR_FIELDS]
        if unknown:
            raise UncertaintyError(f"unknown factor {unknown[0]!r}; factors are "
                                   f"{', '.join(FACTOR_FIELDS)}")
        fixed = [f for f, v in factors.items() if f not in self.names and v != 1.0]
        if fixed:
            raise UncertaintyError(f"factor {fixed[0]} is not uncertain in box {self.name!r}")
        return np.array([p.coordinate(factors.get(p.name, p.nominal)) for p in self.parameters])

    def contains(self, point, tol: float = 0.0) -> bool:
        """True when every normalized coordinate lies in ``[-1 - tol, 1 + tol]``."""
        return bool(np.all(np.abs(self._points(point)) <= 1.0 + tol))

    def corners(self) -> np.ndarray:
        """All ``2^n`` vertices, shape ``(2^n, n)``, in normalized coordinates.

        Examples
        --------
        >>> UncertaintyBox.from_ranges({"k1": 0.1, "Jm": 0.1}).corners().tolist()
        [[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]]
        """
        return box_corners(self.dim)

    def sample(self, n: int, seed: int = 0, method: str = "sobol") -> np.ndarray:
        """``n`` seeded points in normalized coordinates, shape ``(n, dim)``.

        Parameters
        ----------
        n : int
            Number of points (> 0).
        seed : int
            Seed of ``numpy.random.default_rng`` / the scrambling of the QMC
            sequence: same seed, same points, bit for bit.
        method : {"uniform", "lhs", "sobol"}
            Independent uniform draws, a Latin hypercube (McKay, Beckman &
            Conover 1979; the points of ``scipy.stats.qmc.LatinHypercube``,
            :func:`._ranges.latin_hypercube`) or a Sobol' sequence with
            linear matrix scrambling and a digital shift (the points of
            ``scipy.stats.qmc.Sobol``; :mod:`._sobol`).

        Examples
        --------
        >>> box = UncertaintyBox.from_benchmark(set="M1")
        >>> pts = box.sample(64, seed=1, method="lhs")
        >>> pts.shape, bool(np.all(np.abs(pts) <= 1)), bool(np.all(pts == box.sample(64, 1, "lhs")))
        ((64, 12), True, True)
        """
        return box_samples(self.dim, n, seed, method)

    def model_box(self):
        """This box as a box of one's own plant (:meth:`from_model`): the arm as one model.

        The model function takes the box's factors by name and returns the
        linear arm at every gear slope (``Plant.from_factors(...).linear``,
        BENCHMARK.md, "Plant"), measured ``delay`` samples late, and refuses a
        factor that is not positive (a scaled box's point past
        :attr:`max_scale`); the ranges
        are the factors' ``(lower, nominal, upper)``, so a normalized point
        means the same model in both boxes.  Every analysis of a box of one's
        own then runs on the arm, by the general path rather than the
        batched one of this class (``tests/test_model_box.py`` compares them).

        Examples
        --------
        >>> box = UncertaintyBox.from_ranges({"k1": 0.3, "Jm": 0.1})
        >>> own = box.model_box()
        >>> own.names, len(own.members([1.0, -1.0])), own.factors([1.0, -1.0])
        (('k1', 'Jm'), 5, {'k1': 1.3, 'Jm': 0.9})
        """
        bench = self.bench

        def arm(**factors):
            bad = {k: v for k, v in factors.items() if not v > 0}
            if bad:        # as this class's max_scale: a physical parameter stays positive
                raise ValueError(f"the arm's factors must be positive, got {bad}")
            plant = Plant.from_factors(bench, "arm", {**dict.fromkeys(FACTOR_FIELDS, 1.0),
                                                      **factors})
            return [plant.linear(k) for k in plant.gear.slopes]

        return UncertaintyBox.from_model(
            arm, {p.name: (p.lower, p.nominal, p.upper) for p in self.parameters},
            h=bench.h, delay=bench.control.delay_samples, name=self.name)

    def scaled(self, k: float) -> "UncertaintyBox":
        """The box grown (``k > 1``) or shrunk about the nominal by ``k`` (robstab's margin).

        Examples
        --------
        >>> UncertaintyBox.from_benchmark(set="M2").scaled(0.5)["k1"].upper
        1.15
        """
        return UncertaintyBox([p.scaled(k) for p in self.parameters], self.bench,
                              f"{self.name} x{k:.4g}")

    # -- models ------------------------------------------------------------------
    def label(self, point) -> str:
        """Short model label of a point: ``"k1=1.04 Jm=0.95 ..."`` (factors, 4 digits)."""
        return " ".join(f"{n}={v:.4g}" for n, v in zip(self.names, self.values(point)))

    def plant(self, point, name: str | None = None) -> Plant:
        """The nonlinear :class:`~robustdesign.plant.Plant` at a normalized point."""
        return Plant.from_factors(self.bench, name or self.label(point), self.factors(point))

    def members(self, point, delay: int | None = None, name: str | None = None
                ) -> list[FamilyMember]:
        """The sampled linear models (:class:`FamilyMember`) at every gear slope of a point.

        The slopes are the definition's segment slopes scaled by the point's
        ``k1`` factor; ``delay`` defaults to the benchmark's.
        """
        plant = self.plant(point, name)
        d = self.bench.control.delay_samples if delay is None else delay
        slopes = plant.gear.slopes
        return [FamilyMember.from_plant(plant.name, plant.linear(k), i, self.bench.h, d,
                                        len(slopes)) for i, k in enumerate(slopes)]

    def family(self, points: Iterable, delay: int | None = None) -> PlantFamily:
        """A :class:`PlantFamily` of several points (every gear slope of each).

        Examples
        --------
        >>> box = UncertaintyBox.from_ranges({"k1": 0.3})
        >>> len(box.family([[-1.0], [1.0]]))
        10
        """
        out = []
        for t in points:
            out += self.members(t, delay)
        return PlantFamily(out)


def off_nominal(factors: Mapping[str, float], fmt: str = ".3f", sep: str = " ", *,
                eq: str = "=", tol: float = 1e-9, nominal: str = "nominal") -> str:
    """The factors of a point that differ from 1, as text: ``"k1=1.300 Jm=0.900"``.

    Parameters
    ----------
    factors : mapping of str to float
        Factor name to value (1: the nominal parameter), in the order shown.
    fmt : str
        Format spec of each value (``format(value, fmt)``).
    sep : str
        Between two factors.
    eq : str
        Between a factor's name and its value.
    tol : float
        A factor counts as off nominal when ``abs(value - 1) > tol``.
    nominal : str
        The text when no factor is off nominal.

    Returns
    -------
    str

    Examples
    --------
    >>> off_nominal({"k1": 1.3, "Jm": 0.9, "d1": 1.0})
    'k1=1.300 Jm=0.900'
    >>> off_nominal({"k1": 1.3, "Jm": 1.0}, ".4g", ", ")
    'k1=1.3'
    >>> off_nominal({"k1": 1.0})
    'nominal'
    """
    return sep.join(f"{k}{eq}{v:{fmt}}" for k, v in factors.items()
                    if abs(v - 1) > tol) or nominal
