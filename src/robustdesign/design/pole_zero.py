"""Any discrete controller as a tunable structure of pole/zero sections.

:func:`pole_zero_structure` factors a controller of any order into

    C(z) = k * 1/(z - 1)^q * prod_i  n_i(z) / d_i(z)

with ``q`` integrators (poles at z = 1, kept fixed), monic sections ``n_i /
d_i`` of degree at most two (:class:`RootSection`), and a gain ``k``.  Each
section's roots are its coordinates, in maps that keep them where they are
allowed to be and are well conditioned (no polynomial coefficients, which
move every root at once and lose digits with the order; Kautsky, Nichols &
Van Dooren's argument for root coordinates, *Int. J. Control* 41(5), 1985,
applies to tuning as well as to placement):

* a real root ``a`` in (-1, 1): ``v = (1 + a) / (1 - a)`` (the bilinear map of
  the unit disc onto the positive half line);
* a complex pair ``r exp(+-j theta)`` inside the unit circle: ``v_r = r / (1 -
  r)`` and ``v_theta = theta / (pi - theta)``;
* a zero outside the unit circle (non-minimum phase) is written as ``1 / a``
  of a root inside and keeps that side (a fixed flag).

Every coordinate is positive and searched as ``log10 v``
(:class:`~robustdesign.design.structures.Part`), so every candidate's poles
stay strictly inside the unit circle (with the integrators on it) and its
zeros on their side: a candidate is a stable controller of the same order
and the same integrator count as the start.  The series realization keeps
each section separate (:meth:`Structure.controller`).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..controller import DiscreteController
from .structures import Gain, Part, Structure

__all__ = ["RootSection", "pole_zero_structure", "real_coordinate", "pair_coordinates"]

#: With an infinite DC gain, the poles this close to z = 1 are integrators (kept fixed;
#: the eigenvalues of a realization put a pole at 1 within about 1e-8 of it).
INTEGRATOR_TOL = 1e-6
#: Closer than this to the unit circle, a pole cannot be written in the coordinates.
UNIT_CIRCLE_TOL = 1e-8
#: A root whose imaginary part is at most this times its modulus is real.
REAL_TOL = 1e-9
#: Zeros on the unit circle are moved this relative distance inside, into the coordinates.
ZERO_INSET = 1e-9
#: Coordinate bounds (physical values of ``v``) of a section's roots.
V_RANGE = (1e-9, 1e9)


def real_coordinate(a: float) -> float:
    """``(1 + a) / (1 - a)``: a real root in (-1, 1) as a positive number.

    Examples
    --------
    >>> real_coordinate(0.0), real_coordinate(0.5)
    (1.0, 3.0)
    """
    return (1.0 + a) / (1.0 - a)


def pair_coordinates(root: complex) -> tuple[float, float]:
    """``(r / (1 - r), theta / (pi - theta))`` of a complex root inside the unit circle.

    Examples
    --------
    >>> [round(v, 12) for v in pair_coordinates(0.5j)]
    [1.0, 1.0]
    """
    r, theta = abs(root), abs(float(np.angle(root)))
    return r / (1.0 - r), theta / (math.pi - theta)


def _real_root(v: float) -> float:
    return (v - 1.0) / (v + 1.0)


def _pair_root(vr: float, vt: float) -> complex:
    r, theta = vr / (1.0 + vr), math.pi * vt / (1.0 + vt)
    return r * complex(math.cos(theta), math.sin(theta))


@dataclass(frozen=True)
class RootSection(Part):
    """A monic section ``n(z) / d(z)`` of degree at most two, in root coordinates.

    ``zero_kind`` and ``pole_kind`` are ``"pair"`` (one complex pair, two
    coordinates) or ``"real"`` (one coordinate per real root); ``pole_kind``
    may also be ``"one"``: integrators, poles fixed at z = 1 (no coordinate).
    ``n_zeros`` and ``n_poles`` count the roots; ``coords`` holds the
    coordinates, the zeros' first; ``outside`` and ``pole_outside`` flag the
    roots written as ``1 / a`` (outside the unit circle; one flag per real
    root, one for a pair).

    Examples
    --------
    A lightly damped pair of zeros over two real poles:

    >>> s = RootSection("pair", 2, "real", 2, (9.0, 0.02, 3.0, 1.5))
    >>> num, den = s.tf(np.array(s.values), 5e-4)
    >>> [round(float(abs(r)), 6) for r in np.roots(num)]
    [0.9, 0.9]
    >>> sorted(round(float(r.real), 6) for r in np.roots(den))
    [0.2, 0.5]
    """

    zero_kind: str
    n_zeros: int
    pole_kind: str
    n_poles: int
    coords: tuple
    outside: tuple = ()
    pole_outside: tuple = ()

    def __post_init__(self):
        for kind, n in ((self.zero_kind, self.n_zeros), (self.pole_kind, self.n_poles)):
            if kind not in ("real", "pair", "one") or not 0 <= n <= 2 or (
                    kind == "pair" and n != 2) or (kind == "one" and kind == self.zero_kind):
                raise ValueError(f"RootSection: {kind!r} with {n} root(s) (a 'pair' has 2, "
                                 "'real' 0 to 2, 'one' (poles only) 1 or 2)")
        if self.n_zeros > self.n_poles or self.n_poles == 0:
            raise ValueError("RootSection: needs at least one pole and no more zeros than "
                             "poles (a proper section)")
        if len(self.coords) != self.n_zeros + self.n_pole_coords:
            raise ValueError(f"RootSection: {self.n_zeros + self.n_pole_coords} "
                             f"coordinates expected, got {len(self.coords)}")
        flags = 1 if self.zero_kind == "pair" else self.n_zeros
        if self.outside and len(self.outside) != flags:
            raise ValueError(f"RootSection: {flags} 'outside' flag(s) expected, got "
                             f"{len(self.outside)}")
        super().__post_init__()

    @property
    def n_pole_coords(self) -> int:
        """Coordinates of the poles (none for integrators; a zero has one each)."""
        return 0 if self.pole_kind == "one" else self.n_poles

    @property
    def order(self) -> int:
        return self.n_poles

    @property
    def names(self) -> tuple[str, ...]:
        zs = ("zr", "zt") if self.zero_kind == "pair" else tuple(
            f"z{i + 1}" for i in range(self.n_zeros))
        ps = ("pr", "pt") if self.pole_kind == "pair" else tuple(
            f"p{i + 1}" for i in range(self.n_pole_coords))
        return zs + ps

    @property
    def values(self):
        return tuple(self.coords)

    @property
    def lower(self):
        return (V_RANGE[0],) * len(self.coords)

    @property
    def upper(self):
        return (V_RANGE[1],) * len(self.coords)

    def roots(self, values) -> tuple[np.ndarray, np.ndarray]:
        """The zeros and the poles at coordinates ``values``."""
        v = np.asarray(values, dtype=float)
        nz = self.n_zeros
        zeros = _flipped(self.zero_kind, _roots(self.zero_kind, v[:nz]), self.outside)
        if self.pole_kind == "one":
            return zeros, np.ones(self.n_poles, dtype=complex)
        return zeros, _flipped(self.pole_kind, _roots(self.pole_kind, v[nz:]), self.pole_outside)

    def moved(self, values) -> "RootSection":
        """This section starting at the coordinates ``values``."""
        return dataclasses.replace(self, coords=tuple(float(v) for v in values))

    def tf(self, values, h):
        zeros, poles = self.roots(values)
        num = np.real(np.poly(zeros)) if zeros.size else np.ones(1)
        return num, np.real(np.poly(poles))


def _flipped(kind: str, roots: np.ndarray, flags: tuple) -> np.ndarray:
    """``roots`` with those flagged mirrored outside the unit circle (``1 / a``)."""
    if not flags:
        return roots
    if kind == "pair":
        return 1.0 / roots if flags[0] else roots
    return np.array([1.0 / z if f else z for z, f in zip(roots, flags)], dtype=complex)


def _roots(kind: str, v: np.ndarray) -> np.ndarray:
    if kind == "pair":
        r = _pair_root(v[0], v[1])
        return np.array([r, r.conjugate()])
    return np.array([_real_root(x) for x in v], dtype=complex)


def _groups(roots: np.ndarray) -> tuple[list, list]:
    """Complex pairs (one root of each, upper half plane) and real roots, by frequency."""
    pairs = [r for r in roots if r.imag > REAL_TOL * max(abs(r), 1.0)]
    reals = [float(r.real) for r in roots if abs(r.imag) <= REAL_TOL * max(abs(r), 1.0)]
    freq = lambda r: abs(np.log(complex(r) if r != 0 else 1e-300))    # noqa: E731
    return sorted(pairs, key=freq), sorted(reals, key=freq)


def _slots(roots: np.ndarray) -> list[tuple[str, list]]:
    """Sections' worth of roots: each complex pair, then the real roots two by two."""
    pairs, reals = _groups(roots)
    out = [("pair", [p]) for p in pairs]
    out += [("real", reals[i:i + 2]) for i in range(0, len(reals), 2)]
    return out


def _match(zeros: np.ndarray, pole_slots: list) -> list[tuple]:
    """The zeros shared out over the pole slots: each complex pair to a slot of two poles,
    then the real zeros into the room left (both in frequency order)."""
    deg = lambda s: 2 if s[0] == "pair" else len(s[1])          # noqa: E731
    pairs, reals = _groups(zeros)
    two = [j for j, ps in enumerate(pole_slots) if deg(ps) == 2]
    if len(pairs) > len(two):
        raise ValueError(f"pole_zero_structure: {len(pairs)} complex zero pairs for "
                         f"{len(two)} sections of two poles")
    zero_slots: list = [("real", []) for _ in pole_slots]
    for j, z in zip(two, pairs):
        zero_slots[j] = ("pair", [z])
    for j, ps in enumerate(pole_slots):
        if zero_slots[j][0] == "real":
            room = deg(ps)
            zero_slots[j] = ("real", reals[:room])
            reals = reals[room:]
    if reals:
        raise ValueError("pole_zero_structure: more zeros than poles (an improper controller)")
    return list(zip(zero_slots, pole_slots))


def _coords(kind: str, roots: list, inset: float) -> tuple[list, list]:
    """Coordinates and outside-flags of a slot's roots; a root within ``inset`` of the
    unit circle is moved that far inside first (raises for ``inset = 0``)."""
    coords, outside = [], []
    for z in roots:
        z = complex(z)
        out = abs(z) > 1.0
        w = 1.0 / z if out else z
        if abs(w) > 1.0 - max(inset, UNIT_CIRCLE_TOL):
            if not inset:
                raise ValueError(f"pole_zero_structure: a pole at {z:.6g} (|z| = {abs(z):.6g}) "
                                 "on the unit circle other than an integrator at z = 1")
            w *= (1.0 - inset) / abs(w)
        if kind == "pair":
            coords += list(pair_coordinates(w))
        else:
            coords.append(real_coordinate(w.real))
        outside.append(out)
    return coords, outside


def _section(zero_slot, pole_slot) -> RootSection:
    (zk, zr), (pk, pr) = zero_slot, pole_slot
    zc, zo = _coords(zk, zr, ZERO_INSET)
    n_poles = 2 if pk == "pair" else len(pr)
    pc, po = ([], []) if pk == "one" else _coords(pk, pr, 0.0)
    return RootSection(zk, 2 if zk == "pair" else len(zr), pk, n_poles, tuple(zc + pc),
                       tuple(zo) if any(zo) else (), tuple(po) if any(po) else ())


def _markov_gain(ctrl: DiscreteController) -> float:
    """The first non-zero Markov parameter: the leading coefficient of the numerator over
    a monic denominator."""
    if ctrl.D[0, 0] != 0.0:
        return float(ctrl.D[0, 0])
    x = ctrl.B
    scale = max(float(np.abs(ctrl.C).max()) * float(np.abs(ctrl.B).max()), 1e-300)
    for _ in range(ctrl.order):
        g = float((ctrl.C @ x)[0, 0])
        if abs(g) > 1e-12 * scale:
            return g
        x = ctrl.A @ x
    raise ValueError("pole_zero_structure: the controller is zero")


def pole_zero_structure(ctrl: DiscreteController, name: str | None = None) -> Structure:
    """``ctrl`` as a :class:`Structure` of root sections, starting at ``ctrl`` itself.

    Parameters
    ----------
    ctrl : DiscreteController
        Any SISO controller with no pole on the unit circle but integrators at
        z = 1 (unstable poles keep their side, as non-minimum phase zeros do).
    name : str, optional
        The structure's label (default: "tuned <ctrl.name>").

    Raises
    ------
    ValueError
        A pole on the unit circle other than z = 1.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> pid = reference_pid()
    >>> s = pole_zero_structure(pid)
    >>> s.order, [type(p).__name__ for p in s.parts]
    (2, ['Gain', 'RootSection', 'RootSection'])
    >>> bool(np.allclose(s.controller(s.x0).freqresp([1.0, 100.0, 3000.0]),
    ...                  pid.freqresp([1.0, 100.0, 3000.0]), rtol=1e-7))
    True
    """
    from ..analysis.zeros import transmission_zeros

    poles = ctrl.poles()
    at_one = np.abs(poles - 1.0) < INTEGRATOR_TOL if math.isinf(ctrl.dc_gain()) else \
        np.zeros(poles.shape, bool)
    q = int(at_one.sum())
    zeros = transmission_zeros(ctrl.A, ctrl.B, ctrl.C, ctrl.D)
    k = _markov_gain(ctrl)
    parts: list[Part] = [Gain(abs(k), lower_k=abs(k) * 1e-3, upper_k=abs(k) * 1e3,
                              sign=1.0 if k > 0 else -1.0)]
    integrators = [("one", [1.0] * min(2, q - i)) for i in range(0, q, 2)]
    slots = _match(zeros, integrators + _slots(poles[~at_one]))
    parts += [_section(z, p) for z, p in slots]
    return Structure(tuple(parts), ctrl.dt, name or f"tuned {ctrl.name}")
