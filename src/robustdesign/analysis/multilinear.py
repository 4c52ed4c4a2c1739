"""A continuous SISO transfer function whose coefficients are multilinear in named parameters.

``P(s, p) = N(s, p) / D(s, p)`` with every coefficient of ``N`` and ``D`` a
sum of products of distinct parameters::

    D(s, p) = sum_T (prod_{i in T} p_i) D_T(s),     N likewise,

written term by term: ``{"": D_0, "k": D_k, "k*c": D_kc, ...}`` with each
``D_T`` a coefficient list, highest power first (python-control's order;
shorter lists are aligned at the constant term).  Mass-spring-damper chains
are of this form in their masses, stiffnesses and dampings (each enters
the impedance matrix as a rank-one term), and so is any plant whose
state-space matrices depend affinely on parameters through rank-one terms.

The structure is exact, which is what a certificate needs: over a box of
the parameters, the value of any such coefficient at a fixed frequency lies
in the convex hull of its values at the box's corners (Zadeh & Desoer 1963;
Barmish, *New Tools for Robustness of Linear Systems*, 1994, sec. 14.4),
and :mod:`robustdesign.analysis.tf_certificate` proves robust stability of
the sampled loop from it.  Called with parameter values, the object is the
model function of :meth:`UncertaintyBox.from_model`.

Examples
--------
The two-mass servo of the README, ``(J2 s^2 + c s + k) / (s^2 (J1 J2 s^2 +
c (J1 + J2) s + k (J1 + J2)))``:

>>> J1, J2 = 1e-3, 2e-3
>>> servo = MultilinearTF(num={"": [J2, 0, 0], "c": [1, 0], "k": [1]},
...                       den={"": [J1 * J2, 0, 0, 0, 0], "c": [J1 + J2, 0, 0, 0],
...                            "k": [J1 + J2, 0, 0]})
>>> servo.parameters, servo.relative_degree
(('c', 'k'), 2)
>>> P = servo(k=50.0, c=0.01)
>>> [float(x) for x in P.num[0][0]], [float(x) for x in P.den[0][0]][:3]
([0.002, 0.01, 50.0], [2e-06, 3e-05, 0.15])
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .models import PlantError

__all__ = ["MultilinearTF"]


def _term(key) -> tuple[str, ...]:
    """``"k*c"`` or ``("k", "c")`` -> ``("c", "k")`` (sorted); ``""`` -> ``()``."""
    names = tuple(n.strip() for n in key.split("*")) if isinstance(key, str) else tuple(key)
    names = tuple(n for n in names if n)
    for n in names:
        if not (isinstance(n, str) and n.isidentifier()):
            raise PlantError(f"term {key!r}: {n!r} is not a parameter name (a Python identifier)")
    if len(set(names)) != len(names):
        raise PlantError(f"term {key!r} repeats a parameter: each term is a product of "
                         "distinct parameters (multilinear)")
    return tuple(sorted(names))


def _terms(poly: Mapping, what: str) -> dict[tuple[str, ...], np.ndarray]:
    """Terms -> ascending coefficient arrays, one length for all (checked finite)."""
    if not isinstance(poly, Mapping) or not poly:
        raise PlantError(f"{what} must be a non-empty dict of terms, e.g. {{'': [1, 0], 'k': [1]}}")
    out: dict[tuple[str, ...], np.ndarray] = {}
    for key, coef in poly.items():
        c = np.atleast_1d(np.asarray(coef, dtype=float))
        if c.ndim != 1 or not np.all(np.isfinite(c)):
            raise PlantError(f"{what}[{key!r}] must be a list of finite coefficients, got {coef!r}")
        t = _term(key)
        if t in out:
            raise PlantError(f"{what} names the term {'*'.join(t) or '1'} twice")
        out[t] = c[::-1].copy()
    n = max(len(c) for c in out.values())
    return {t: np.pad(c, (0, n - len(c))) for t, c in out.items()}


def _degree(terms: dict) -> int:
    nz = [int(np.flatnonzero(c).max()) for c in terms.values() if np.any(c)]
    return max(nz) if nz else -1


@dataclass(frozen=True, init=False)
class MultilinearTF:
    """``N(s, p) / D(s, p)`` with multilinear coefficients (module docstring).

    Parameters
    ----------
    num, den : dict
        Term -> coefficients, highest power first.  A term is ``""`` (the
        constant part), a parameter name, or a product ``"k*c"`` of distinct
        names.

    Raises
    ------
    PlantError
        Malformed terms, non-finite coefficients, a zero denominator, or an
        improper transfer function (``deg N > deg D``).
    """

    num: dict
    den: dict

    def __init__(self, num: Mapping, den: Mapping):
        N, D = _terms(num, "num"), _terms(den, "den")
        nN, nD = _degree(N), _degree(D)
        if nD < 0:
            raise PlantError("den is zero for every parameter value")
        if nN < 0:
            raise PlantError("num is zero for every parameter value")
        if nN > nD:
            raise PlantError(f"the transfer function is improper (numerator degree {nN} > "
                             f"denominator degree {nD})")
        object.__setattr__(self, "num", {t: c[:nN + 1] for t, c in N.items()})
        object.__setattr__(self, "den", {t: c[:nD + 1] for t, c in D.items()})

    @property
    def parameters(self) -> tuple[str, ...]:
        """The parameter names, sorted."""
        return tuple(sorted({n for terms in (self.num, self.den) for t in terms for n in t}))

    @property
    def degrees(self) -> tuple[int, int]:
        """``(deg N, deg D)`` of the structure (the highest power any term has)."""
        return len(next(iter(self.num.values()))) - 1, len(next(iter(self.den.values()))) - 1

    @property
    def relative_degree(self) -> int:
        """``deg D - deg N``."""
        n, d = self.degrees
        return d - n

    def _values(self, values: Mapping[str, float]) -> dict[str, float]:
        missing = [n for n in self.parameters if n not in values]
        if missing:
            raise TypeError(f"missing parameter(s) {', '.join(missing)} (the model has "
                            f"{', '.join(self.parameters)})")
        unknown = [n for n in values if n not in self.parameters]
        if unknown:
            raise TypeError(f"unknown parameter(s) {', '.join(unknown)} (the model has "
                            f"{', '.join(self.parameters)})")
        return {n: float(values[n]) for n in self.parameters}

    def coefficients(self, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Ascending coefficients of ``N`` and ``D`` at parameter values."""
        v = self._values(values)
        return tuple(sum(math.prod(v[n] for n in t) * c for t, c in terms.items())
                     for terms in (self.num, self.den))

    def corner_coefficients(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients at every corner of boxes: ``(K, 2^n, deg + 1)`` for ``N`` and ``D``.

        ``lo``, ``hi`` are ``(K, n)`` in the order of :attr:`parameters`;
        corner ``c`` takes ``hi`` in parameter ``i`` when bit ``n - 1 - i``
        of ``c`` is set.
        """
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        n = len(self.parameters)
        bits = (np.arange(2 ** n)[:, None] >> np.arange(n - 1, -1, -1)[None, :]) & 1
        p = np.where(bits[None].astype(bool), hi[:, None, :], lo[:, None, :])   # (K, C, n)
        index = {name: i for i, name in enumerate(self.parameters)}
        out = []
        for terms in (self.num, self.den):
            total = 0.0
            for t, c in terms.items():
                mono = np.ones(p.shape[:2])
                for name in t:
                    mono = mono * p[:, :, index[name]]
                total = total + mono[:, :, None] * c[None, None, :]
            out.append(np.broadcast_to(total, (len(lo), 2 ** n, len(c))).copy())
        return out[0], out[1]

    def __call__(self, **values):
        """The python-control transfer function at parameter values."""
        import control

        N, D = self.coefficients(values)
        if not np.any(D):
            raise PlantError(f"the denominator vanishes at {values}")
        return control.tf(N[::-1], D[::-1])

    def __repr__(self) -> str:
        n, d = self.degrees
        return f"MultilinearTF(parameters {', '.join(self.parameters)}; degrees {n}/{d})"
