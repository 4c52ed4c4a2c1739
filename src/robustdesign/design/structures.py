"""Fixed-structure discrete controllers with a parameter vector, for tuning.

A :class:`Structure` is a series connection of small *parts*, each with a
few parameters in a search coordinate (log10 of a positive physical value)::

    e --> [PID] --> [lead-lag] --> ... --> [biquad] --> ... --> u

Parts and the physical values behind their coordinates:

``PID(Kp, Ki, Kd, Tf)``
    ``Kp + Ki/s + Kd s / (1 + Tf s)``, Tustin at ``h`` (the form of the
    benchmark's reference PID, BENCHMARK.md "Reference controller").
``LeadLag(fz, fp)``
    ``(1 + s/wz) / (1 + s/wp)``, ``w = 2 pi f``: a real zero/pole pair.
``Biquad(fz, zeta_z, fp, zeta_p)``
    ``(s^2/wz^2 + 2 zeta_z s/wz + 1) / (s^2/wp^2 + 2 zeta_p s/wp + 1)``: a
    complex pair (a notch for small ``zeta_z``; a damping filter in general).
``Gain(k)`` and ``Integrator(ki)``
    A static gain; ``ki h z / (z - 1)``, the forward-Euler integrator.
``Fixed(controller)``
    Any given controller, no parameters (to tune around another design).

Lead-lags and biquads are mapped to the z-plane by the matched pole-zero
transformation ``z = exp(s h)`` (Franklin, Powell & Workman, *Digital Control
of Dynamic Systems*, section 6.3.3), scaled to unit gain at DC.  With
positive frequencies and dampings every pole lies strictly inside the unit
circle, so every parameter vector gives a stable controller (apart from the
integrator the 10 Nm step needs); the series state-space realization keeps
each section's coefficients separate, which conditions it far better than
one expanded polynomial.  A biquad whose zero equals its pole is the
identity: a structure can start exactly at a given controller.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..analysis.convert import cascade, tustin_polynomial
from ..controller import DiscreteController

__all__ = ["Part", "PID", "LeadLag", "Biquad", "Gain", "Integrator", "Fixed", "Structure",
           "pid_structure", "pid_notch_structure", "augmented_structure", "order_n_structure"]

#: Default search range of section frequencies (Hz): up to 0.8 Nyquist at h = 0.5 ms.
FREQ_RANGE = (0.2, 800.0)
#: Default search range of section dampings.
ZETA_RANGE = (2e-3, 3.0)


class Part:
    """One block of a :class:`Structure`: named parameters in log10 coordinates.

    Subclasses set ``names``, ``values`` (the physical starting values),
    ``lower`` and ``upper`` (physical bounds) and implement :meth:`tf`.
    """

    names: tuple[str, ...] = ()
    values: tuple[float, ...] = ()
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    order = 0

    def __post_init__(self):
        for n, v in zip(self.names, self.values):
            if not (isinstance(v, (int, float)) and 0 < v < math.inf):
                raise ValueError(f"{type(self).__name__}: {n} must be a positive finite "
                                 f"number, got {v!r}")

    @property
    def x0(self) -> np.ndarray:
        """Starting search coordinates (log10 of the values)."""
        return np.log10(np.asarray(self.values, dtype=float))

    def tf(self, values: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Discrete ``(num, den)`` in descending powers of z for physical ``values``."""
        raise NotImplementedError

    def moved(self, values) -> "Part":
        """This part starting at the physical ``values`` (its other settings kept).

        Examples
        --------
        >>> Gain(2.0, sign=-1.0).moved([3.0])
        Gain(k=3.0, lower_k=0.001, upper_k=1000.0, sign=-1.0)
        """
        return dataclasses.replace(self, **dict(zip(self.names, map(float, values))))

    def controller(self, values: np.ndarray, h: float) -> DiscreteController:
        """This part alone as a controller."""
        num, den = self.tf(values, h)
        return DiscreteController.from_tf(num, den, h, type(self).__name__)


@dataclass(frozen=True)
class PID(Part):
    """``Kp + Ki/s + Kd s/(1 + Tf s)``, Tustin at h (two states).

    Examples
    --------
    The reference PID of the benchmark, from its four gains:

    >>> num, den = PID(100.0, 500.0, 1.5, 5e-4).tf(np.array([100.0, 500.0, 1.5, 5e-4]), 5e-4)
    >>> np.round(num, 4).tolist(), np.round(den, 4).tolist()
    ([2100.125, -4133.25, 2033.2917], [1.0, -1.3333, 0.3333])
    """

    Kp: float
    Ki: float
    Kd: float
    Tf: float
    names = ("Kp", "Ki", "Kd", "Tf")
    lower = (1.0, 1.0, 1e-3, 1e-4)
    upper = (1e4, 1e5, 1e2, 0.1)
    order = 2

    @property
    def values(self):
        return (self.Kp, self.Ki, self.Kd, self.Tf)

    def tf(self, values, h):
        Kp, Ki, Kd, Tf = values
        # C(s) = ((Kp Tf + Kd) s^2 + (Kp + Ki Tf) s + Ki) / (Tf s^2 + s); s = c (z-1)/(z+1)
        c = 2.0 / h
        b = np.array([Kp * Tf + Kd, Kp + Ki * Tf, Ki])
        a = np.array([Tf, 1.0, 0.0])
        return _bilinear2(b, a, c)


def _bilinear2(b: np.ndarray, a: np.ndarray, c: float):
    """Tustin of a second-order ``b(s)/a(s)`` (coefficients of s^2, s, 1), monic in z."""
    num, den = tustin_polynomial(b, a, c)
    return num / den[0], den / den[0]


def _second_order(f: float, zeta: float, h: float) -> np.ndarray:
    """Monic ``z^2 + a1 z + a2`` with roots ``exp(s h)`` of ``s^2 + 2 zeta w s + w^2``."""
    w = 2.0 * math.pi * f
    r = math.exp(-zeta * w * h)
    q = w * h * math.sqrt(abs(1.0 - zeta * zeta))
    c = math.cos(q) if zeta < 1.0 else math.cosh(q)
    return np.array([1.0, -2.0 * r * c, r * r])


@dataclass(frozen=True)
class LeadLag(Part):
    """Real zero/pole pair ``(1 + s/wz)/(1 + s/wp)``, matched at h, unit DC gain (one state).

    Examples
    --------
    >>> num, den = LeadLag(10.0, 100.0).tf(np.array([10.0, 100.0]), 5e-4)
    >>> bool(np.isclose(np.polyval(num, 1.0) / np.polyval(den, 1.0), 1.0))
    True
    """

    fz: float
    fp: float
    lower_f: float = FREQ_RANGE[0]
    upper_f: float = FREQ_RANGE[1]
    names = ("fz", "fp")
    order = 1

    @property
    def values(self):
        return (self.fz, self.fp)

    @property
    def lower(self):
        return (self.lower_f, self.lower_f)

    @property
    def upper(self):
        return (self.upper_f, self.upper_f)

    def tf(self, values, h):
        fz, fp = values
        zz, zp = math.exp(-2 * math.pi * fz * h), math.exp(-2 * math.pi * fp * h)
        return np.array([1.0, -zz]) * (1.0 - zp) / (1.0 - zz), np.array([1.0, -zp])


@dataclass(frozen=True)
class Biquad(Part):
    """Complex zero/pole pair, matched at h, unit DC gain (two states).

    Examples
    --------
    A notch at 12 Hz: the gain there is the damping ratio ``zeta_z / zeta_p``.

    >>> b = Biquad(12.0, 0.01, 12.0, 0.5)
    >>> c = b.controller(np.array(b.values), 5e-4)
    >>> round(float(abs(c.freqresp([2 * np.pi * 12.0])[0])), 3)
    0.02
    """

    fz: float
    zeta_z: float
    fp: float
    zeta_p: float
    lower_f: float = FREQ_RANGE[0]
    upper_f: float = FREQ_RANGE[1]
    names = ("fz", "zeta_z", "fp", "zeta_p")
    order = 2

    @property
    def values(self):
        return (self.fz, self.zeta_z, self.fp, self.zeta_p)

    @property
    def lower(self):
        return (self.lower_f, ZETA_RANGE[0], self.lower_f, ZETA_RANGE[0])

    @property
    def upper(self):
        return (self.upper_f, ZETA_RANGE[1], self.upper_f, ZETA_RANGE[1])

    def tf(self, values, h):
        fz, zz, fp, zp = values
        num, den = _second_order(fz, zz, h), _second_order(fp, zp, h)
        return num * (den.sum() / num.sum()), den


@dataclass(frozen=True)
class Gain(Part):
    """A static gain ``sign * k`` (no state; ``sign`` is fixed, ``k`` tuned)."""

    k: float
    lower_k: float = 1e-3
    upper_k: float = 1e3
    sign: float = 1.0
    names = ("k",)

    @property
    def values(self):
        return (self.k,)

    @property
    def lower(self):
        return (self.lower_k,)

    @property
    def upper(self):
        return (self.upper_k,)

    def tf(self, values, h):
        return np.array([self.sign * values[0]]), np.array([1.0])


@dataclass(frozen=True)
class Integrator(Part):
    """``ki h z / (z - 1)`` (one state): forward-Euler integral action."""

    ki: float
    names = ("ki",)
    lower = (1e-2,)
    upper = (1e6,)
    order = 1

    @property
    def values(self):
        return (self.ki,)

    def tf(self, values, h):
        return np.array([values[0] * h, 0.0]), np.array([1.0, -1.0])


@dataclass(frozen=True)
class Fixed(Part):
    """A given controller, not tuned (its order adds to the structure's)."""

    given: DiscreteController

    @property
    def order(self):
        return self.given.order

    def controller(self, values, h):
        self.given.check_sample_time(h)
        return self.given


@dataclass(frozen=True)
class Structure:
    """A series of :class:`Part` objects and the map from coordinates to a controller.

    Parameters
    ----------
    parts : sequence of Part
        In signal order, from the error e to the torque u.
    h : float
        Sample time (s).
    name : str
        Label of the controllers it makes.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> s = pid_structure(h=5e-4)
    >>> s.n_params, s.order, s.names
    (4, 2, ('PID.Kp', 'PID.Ki', 'PID.Kd', 'PID.Tf'))
    >>> c = s.controller(s.x0)
    >>> bool(np.allclose(c.freqresp([10.0, 1e3]), reference_pid().freqresp([10.0, 1e3])))
    True
    """

    parts: tuple[Part, ...]
    h: float
    name: str = "tuned"

    def __post_init__(self):
        object.__setattr__(self, "parts", tuple(self.parts))
        if not self.parts:
            raise ValueError("a structure needs at least one part")

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names, ``Part.name`` (numbered when a kind repeats)."""
        kinds = [type(p).__name__ for p in self.parts]
        out = []
        for i, p in enumerate(self.parts):
            k = kinds[i]
            label = k if kinds.count(k) == 1 else f"{k}{kinds[:i + 1].count(k)}"
            out.extend(f"{label}.{n}" for n in p.names)
        return tuple(out)

    @property
    def n_params(self) -> int:
        """Length of the coordinate vector."""
        return sum(len(p.names) for p in self.parts)

    @property
    def order(self) -> int:
        """Number of controller states."""
        return sum(p.order for p in self.parts)

    @property
    def x0(self) -> np.ndarray:
        """Starting coordinates (log10 of the parts' values)."""
        return np.concatenate([p.x0 for p in self.parts] + [np.zeros(0)])

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper coordinate bounds (widened to include the start)."""
        trip = [(v, lo, hi) for p in self.parts for v, lo, hi in zip(p.values, p.lower, p.upper)]
        lo = np.log10([min(v, lo) for v, lo, _ in trip] + [1.0])[:self.n_params]
        hi = np.log10([max(v, hi) for v, _, hi in trip] + [1.0])[:self.n_params]
        return lo, hi

    def values(self, x: np.ndarray) -> list[np.ndarray]:
        """Physical values per part for coordinates ``x``."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_params,):
            raise ValueError(f"expected {self.n_params} coordinates, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("coordinates must be finite")
        out, i = [], 0
        for p in self.parts:
            out.append(10.0 ** x[i:i + len(p.names)])
            i += len(p.names)
        return out

    def controller(self, x: np.ndarray, name: str | None = None) -> DiscreteController:
        """The discrete controller at coordinates ``x``."""
        blocks = [p.controller(v, self.h) for p, v in zip(self.parts, self.values(x))]
        c = blocks[0]
        for b in blocks[1:]:
            c = cascade(c, b)
        return c.with_name(name or self.name)

    def describe(self, x: np.ndarray) -> dict[str, float]:
        """``{parameter name: physical value}`` at coordinates ``x``."""
        return dict(zip(self.names, np.concatenate(self.values(x) + [np.zeros(0)]).tolist()))

    def with_parts(self, *parts: Part) -> "Structure":
        """This structure followed by more parts."""
        return Structure(self.parts + tuple(parts), self.h, self.name)


def pid_structure(Kp: float = 100.0, Ki: float = 500.0, Kd: float = 1.5, Tf: float = 5e-4,
                  h: float = 5e-4) -> Structure:
    """A PID with derivative filter; the defaults are the reference PID's gains.

    Examples
    --------
    >>> pid_structure(h=5e-4).describe(pid_structure(h=5e-4).x0)["PID.Kd"]
    1.5
    """
    return Structure((PID(Kp, Ki, Kd, Tf),), h, "tuned PID")


def pid_notch_structure(pid: PID, sections: Sequence[tuple[float, float, float, float]],
                        h: float) -> Structure:
    """PID followed by biquads ``(fz, zeta_z, fp, zeta_p)``: order ``2 + 2 len(sections)``.

    Examples
    --------
    >>> s = pid_notch_structure(PID(100, 500, 1.5, 5e-4), [(12, 0.05, 12, 0.5)], 5e-4)
    >>> s.order, s.n_params
    (4, 8)
    """
    return Structure((pid,) + tuple(Biquad(*s) for s in sections), h, "tuned PID+notch")


def augmented_structure(start: DiscreteController, freqs: Sequence[float] = (),
                        zeta: float = 0.5, gain: bool = True) -> Structure:
    """A given controller, a tuned gain and biquads that start as the identity.

    Each frequency in ``freqs`` adds a biquad with ``fz = fp = f`` and
    ``zeta_z = zeta_p = zeta``, so the structure's start is ``start`` itself.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> pid = reference_pid()
    >>> s = augmented_structure(pid, freqs=[10.0, 20.0])
    >>> s.order, bool(np.allclose(s.controller(s.x0).freqresp([5.0, 500.0]),
    ...                           pid.freqresp([5.0, 500.0])))
    (6, True)
    """
    parts: list[Part] = [Fixed(start)]
    if gain:
        parts.append(Gain(1.0))
    parts += [Biquad(f, zeta, f, zeta) for f in freqs]
    return Structure(tuple(parts), start.dt, f"tuned {start.name}")


def order_n_structure(order: int, pid: PID, h: float, band: tuple[float, float] = (5.0, 50.0),
                      zeta: float = 0.3) -> Structure:
    """A general order-``order`` controller: ``pid`` and identity sections filling the order.

    ``(order - 2) // 2`` biquads and, for an odd order, one lead-lag, all
    starting as the identity at frequencies spread log-evenly over ``band``
    (Hz): the start is ``pid`` itself, every candidate is stable but for the
    integrator.

    Examples
    --------
    >>> s = order_n_structure(7, PID(100.0, 500.0, 1.5, 5e-4), 5e-4)
    >>> s.order, [type(p).__name__ for p in s.parts]
    (7, ['PID', 'Biquad', 'Biquad', 'LeadLag'])
    """
    if not (isinstance(order, int) and order >= 2):
        raise ValueError(f"order must be an integer >= 2 (the PID's two states), got {order!r}")
    n_bq, n_ll = divmod(order - 2, 2)
    f = np.geomspace(band[0], band[1], n_bq + n_ll) if n_bq + n_ll else []
    parts: list[Part] = [pid] + [Biquad(float(fi), zeta, float(fi), zeta) for fi in f[:n_bq]]
    parts += [LeadLag(float(fi), float(fi)) for fi in f[n_bq:]]
    return Structure(tuple(parts), h, f"order-{order} PID + sections")
