"""Ranges of uncertain parameters: normalized coordinates, corners and samples.

Shared by the benchmark's boxes (:mod:`robustdesign.analysis.uncertainty`)
and the boxes of the user's plant (:mod:`robustdesign.analysis.model_box`);
the map from normalized coordinates is stated in the former's docstring.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["UncertaintyError", "RangeParameter", "RangeBox", "SAMPLING_METHODS",
           "box_corners", "box_samples"]

#: A range is symmetric about its nominal when its two half-widths agree to this
#: (relative, ``math.isclose``; rounding of the bounds only).
SYMMETRY_RTOL = 1e-12
#: Absolute part of that test (half-widths near 0).
SYMMETRY_ATOL = 1e-15

#: Sampling methods of :meth:`UncertaintyBox.sample`.
SAMPLING_METHODS = ("uniform", "lhs", "sobol")


class UncertaintyError(ValueError):
    """An uncertain parameter or box is ill-defined (one line naming the problem)."""


def box_corners(dim: int) -> np.ndarray:
    """All ``2^dim`` vertices of ``[-1, 1]^dim``, shape ``(2^dim, dim)``."""
    if dim > 20:
        raise UncertaintyError(f"{2 ** dim} corners are too many to list")
    grid = np.array(np.meshgrid(*[[-1.0, 1.0]] * dim, indexing="ij"))
    return grid.reshape(dim, -1).T.copy()


def latin_hypercube(dim: int, n: int, seed) -> np.ndarray:
    """A randomized Latin hypercube sample: ``n`` points of ``[0, 1)^dim``, float (n, dim).

    Each coordinate has exactly one point in every ``[j/n, (j+1)/n)``
    (McKay, Beckman and Conover, Technometrics 21(2), 1979): a random
    permutation of the ``n`` strata per coordinate, a uniform point inside
    each.  With an integer seed (or None) these are the points of
    ``scipy.stats.qmc.LatinHypercube(d=dim, seed=seed).random(n)`` bit for
    bit, the same draws from ``numpy.random.default_rng(seed)`` in the same
    order (a test compares them), without importing :mod:`scipy.stats` (about
    a second); any other seed is passed to scipy.
    """
    if seed is not None and not isinstance(seed, (int, np.integer)):
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=dim, seed=seed).random(n)
    rng = np.random.default_rng(seed)
    inside = rng.uniform(size=(n, dim))
    strata = np.tile(np.arange(1, n + 1), (dim, 1))
    for row in strata:
        rng.shuffle(row)
    return (strata.T - inside) / n


def box_samples(dim: int, n: int, seed: int = 0, method: str = "sobol") -> np.ndarray:
    """``n`` seeded points of ``[-1, 1]^dim`` (:meth:`UncertaintyBox.sample`)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise UncertaintyError(f"number of samples must be a positive integer, got {n!r}")
    if method not in SAMPLING_METHODS:
        raise UncertaintyError(f"unknown sampling method {method!r}; use one of "
                               f"{', '.join(SAMPLING_METHODS)}")
    if method == "uniform":
        u = np.random.default_rng(seed).random((int(n), dim))
    elif method == "lhs":
        u = latin_hypercube(dim, int(n), seed)
    else:
        from ._sobol import sobol_points   # scipy.stats.qmc.Sobol's points, without its import

        u = sobol_points(dim, int(n), seed)
    return 2.0 * u - 1.0


def finite_value(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise UncertaintyError(f"{what} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise UncertaintyError(f"{what} must be finite, got {value!r}")
    return float(value)


def checked_range(name: str, lower, upper, nominal) -> tuple[float, float, float]:
    """``(lower, upper, nominal)`` as floats, or an :class:`UncertaintyError` naming ``name``:
    each finite, ``lower < upper``, the nominal inside.

    Examples
    --------
    >>> checked_range("k", 40, 60, 50)
    (40.0, 60.0, 50.0)
    >>> checked_range("k", 60, 40, 50)
    Traceback (most recent call last):
    ...
    robustdesign.analysis._ranges.UncertaintyError: range of k is empty or inverted: [60, 40] (need lower < upper)
    """
    lo = finite_value(lower, f"lower bound of {name}")
    hi = finite_value(upper, f"upper bound of {name}")
    nom = finite_value(nominal, f"nominal of {name}")
    if not lo < hi:
        raise UncertaintyError(f"range of {name} is empty or inverted: "
                               f"[{lo:g}, {hi:g}] (need lower < upper)")
    if not lo <= nom <= hi:
        raise UncertaintyError(f"nominal {nom:g} of {name} lies outside its range "
                               f"[{lo:g}, {hi:g}]")
    return lo, hi, nom


class RangeParameter:
    """The map of a parameter ``[lower, upper]`` about ``nominal`` to ``t`` in ``[-1, 1]``.

    A mixin: the class using it has the attributes ``lower``, ``upper`` and
    ``nominal``.
    """

    @property
    def symmetric(self) -> bool:
        """``nominal`` is the midpoint of the range."""
        return math.isclose(self.upper - self.nominal, self.nominal - self.lower,
                            rel_tol=SYMMETRY_RTOL, abs_tol=SYMMETRY_ATOL)

    @property
    def center(self) -> float:
        """Midpoint of the range (the LFT's ``c``)."""
        return 0.5 * (self.lower + self.upper)

    @property
    def radius(self) -> float:
        """Half-width of the range (the LFT's ``r``)."""
        return 0.5 * (self.upper - self.lower)

    def value(self, t):
        """The factor at normalized coordinate(s) ``t`` (module docstring; array-aware)."""
        t = np.asarray(t, dtype=float)
        out = self.nominal + np.where(t >= 0, t * (self.upper - self.nominal),
                                      t * (self.nominal - self.lower))
        return float(out) if out.ndim == 0 else out

    def coordinate(self, value):
        """Inverse of :meth:`value` (array-aware); the nominal maps to 0."""
        v = np.asarray(value, dtype=float)
        up, down = self.upper - self.nominal, self.nominal - self.lower
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(v >= self.nominal,
                         np.where(up > 0, (v - self.nominal) / np.where(up > 0, up, 1), 0.0),
                         np.where(down > 0, (v - self.nominal) / np.where(down > 0, down, 1),
                                  -np.inf))
        return float(t) if t.ndim == 0 else t


class RangeBox:
    """What every box of ranged parameters has: ``self.parameters`` (a tuple of
    :class:`RangeParameter`) and ``self.name``; the description, the normalized
    points and their values, the corners and the samples."""

    parameters: tuple
    name: str

    @property
    def dim(self) -> int:
        """Number of uncertain parameters."""
        return len(self.parameters)

    @property
    def names(self) -> tuple[str, ...]:
        """The parameters' names, in order."""
        return tuple(p.name for p in self.parameters)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds, in order."""
        return np.array([p.lower for p in self.parameters])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds, in order."""
        return np.array([p.upper for p in self.parameters])

    @property
    def nominal(self) -> np.ndarray:
        """Nominal values (the point t = 0), in order."""
        return np.array([p.nominal for p in self.parameters])

    def __len__(self) -> int:
        return self.dim

    def _points(self, points) -> np.ndarray:
        t = np.asarray(points, dtype=float)
        if t.shape[-1:] != (self.dim,):
            raise UncertaintyError(f"a point of box {self.name!r} has {self.dim} normalized "
                                   f"coordinates, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise UncertaintyError("a point has NaN or infinite coordinates")
        return t

    def values(self, points) -> np.ndarray:
        """The parameters' values at normalized point(s) ``t``, shape of ``points``."""
        t = self._points(points)
        return np.stack([p.value(t[..., i]) for i, p in enumerate(self.parameters)], axis=-1)

    def corners(self) -> np.ndarray:
        """All ``2^n`` vertices, shape ``(2^n, n)``, in normalized coordinates."""
        return box_corners(self.dim)

    def sample(self, n: int, seed: int = 0, method: str = "sobol") -> np.ndarray:
        """``n`` seeded points in normalized coordinates (:func:`box_samples`)."""
        return box_samples(self.dim, n, seed, method)
