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

#: Relative agreement (of the largest coefficient) an identified model must show at its
#: check points: rounding of a few products, far below any model error.
IDENTIFY_RTOL = 1e-9


def _moebius(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> dict:
    """Monomial coefficients ``{S: c_S}`` (``f = sum_S c_S prod_{i in S} p_i``) of the
    multilinear ``f`` with ``values`` ``(2^n, m)`` at the corners (bit ``n-1-i``: ``hi_i``).

    In ``t_i = (p_i - lo_i)/(hi_i - lo_i)`` the coefficients are the Moebius
    inversion ``b_S = sum_{T in S} (-1)^{|S|-|T|} f(T)``; expanding ``prod_{i in S}
    (p_i - lo_i)/w_i`` gives ``c_R = sum_{S >= R} b_S prod_{S - R} (-lo_i) / prod_S w_i``.
    """
    n = len(lo)
    w = hi - lo
    if np.any(w <= 0):
        raise PlantError("every range must have lower < upper to identify a model")
    idx = lambda S: sum(1 << (n - 1 - i) for i in S)
    subsets = [tuple(i for i in range(n) if (m >> i) & 1) for m in range(2 ** n)]
    b = {}
    for S in subsets:
        b[S] = sum((-1) ** (len(S) - len(T)) * values[idx(T)]
                   for T in subsets if set(T) <= set(S))
    out = {}
    for R in subsets:
        c = sum(b[S] * np.prod([-lo[i] for i in S if i not in R]) / np.prod(w[list(S)])
                for S in subsets if set(R) <= set(S))
        if np.any(c != 0):
            out[R] = c
    return out or {(): np.zeros(values.shape[1])}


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

    @classmethod
    def identify(cls, model, ranges: Mapping, points: int = 16, seed: int = 0,
                 rtol: float = IDENTIFY_RTOL, fixed: Mapping | None = None) -> "MultilinearTF":
        """The multilinear transfer function equal to ``model`` at the corners of ``ranges``.

        ``model(**values)`` returns a SISO python-control transfer function (or
        anything ``control.tf`` takes).  Its coefficients at the ``2^n``
        corners determine the multilinear interpolant exactly (Moebius
        inversion over the corners); it is then checked against ``model`` at
        ``points`` random points of the box (seed ``seed``), coefficient by
        coefficient to ``rtol`` of the largest.  A model that is not
        multilinear in its coefficients (``k^2``, ``1/k``, a normalized
        denominator) fails the check.  The result is the model to certify:
        a certificate is a statement about it.

        Raises
        ------
        PlantError
            When the degrees change over the corners or a check point differs.

        Examples
        --------
        >>> import control
        >>> tf = MultilinearTF.identify(lambda k, c: control.tf([k], [1.0, c, 0.0]),
        ...                             {"k": (1.0, 2.0), "c": (0.1, 0.3)})
        >>> [float(x) for x in tf.num[("k",)]], [float(x) for x in tf.den[("c",)]]
        ([1.0], [0.0, 1.0, 0.0])
        >>> MultilinearTF.identify(lambda k: control.tf([k * k], [1.0, 0.0]), {"k": (1.0, 2.0)})
        Traceback (most recent call last):
        ...
        robustdesign.analysis.models.PlantError: the model is not multilinear in its coefficients: at k=1.637 its num differs by 0.0863 (relative to its largest coefficient)
        """
        names = tuple(ranges)
        lo = np.array([float(ranges[n][0]) for n in names])
        hi = np.array([float(ranges[n][-1]) for n in names])
        fixed = dict(fixed or {})

        def coefs(p):
            import control

            G = control.tf(model(**fixed, **dict(zip(names, map(float, p)))))
            return [np.trim_zeros(np.atleast_1d(np.asarray(c, float)), "f")[::-1]
                    for c in (G.num[0][0], G.den[0][0])]

        n = len(names)
        bits = (np.arange(2 ** n)[:, None] >> np.arange(n - 1, -1, -1)[None, :]) & 1
        corner = [coefs(np.where(b, hi, lo)) for b in bits]
        sizes = {(len(c[0]), len(c[1])) for c in corner}
        if len(sizes) != 1:
            raise PlantError("the model's degrees change over the box's corners: not one "
                             "multilinear transfer function")
        terms = [_moebius(np.array([c[k] for c in corner]), lo, hi) for k in (0, 1)]
        out = cls(*({"*".join(names[i] for i in S): c[::-1] for S, c in t.items()}
                    for t in terms))
        rng = np.random.default_rng(seed)
        for p in lo + (hi - lo) * rng.random((points, n)):
            got = out.coefficients(dict(zip(names, p)))
            for what, want, have in zip(("num", "den"), coefs(p), got):
                m = max(len(want), len(have))
                want, have = np.pad(want, (0, m - len(want))), np.pad(have, (0, m - len(have)))
                err = np.abs(want - have).max() / max(np.abs(want).max(), 1e-300)
                if err > rtol:
                    where = " ".join(f"{k}={v:.4g}" for k, v in zip(names, p))
                    raise PlantError(f"the model is not multilinear in its coefficients: at "
                                     f"{where} its {what} differs by {err:.3g} (relative to "
                                     "its largest coefficient)")
        return out
