"""The QFT controller: a product of normalized s-plane factors, discretized by Tustin.

The controller is written in the s-plane as a product of normalized factors
(unit gain at DC, so that moving one does not change the low-frequency loop)::

    C(s) = k / s^ni * prod_j Z_j(s) / prod_l P_l(s),
    real factor     1 + s / w,
    complex factor  s^2 / w^2 + 2 zeta s / w + 1

and discretized with Tustin at the benchmark's ``h`` (optionally pre-warped)
by :func:`robustdesign.analysis.convert.c2d`.  Its discrete response is
computed exactly from the s-plane factors: under Tustin,
``C_d(e^{j omega h}) = C(j alpha tan(omega h / 2))`` with ``alpha = 2 / h``
(``omega_0 / tan(omega_0 h / 2)`` pre-warped; Franklin, Powell & Workman,
*Digital Control of Dynamic Systems*, eq. 6.15 and 6.29).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ...analysis.convert import c2d, tustin_alpha, tustin_polynomial
from ...controller import DiscreteController

__all__ = ["LoopController"]

def _check_factor(f, what: str):
    f = tuple(float(v) for v in (f if np.ndim(f) else (f,)))
    if len(f) not in (1, 2):
        raise ValueError(f"{what} must be (w,) (real) or (w, zeta) (complex), got {f}")
    if not f[0] > 0 or not math.isfinite(f[0]):
        raise ValueError(f"{what}: frequency must be positive and finite, got {f[0]}")
    if len(f) == 2 and not f[1] > 0:
        raise ValueError(f"{what}: damping must be positive, got {f[1]}")
    return f


def _factor(f, s):
    w = f[0]
    return 1 + s / w if len(f) == 1 else (s / w) ** 2 + 2 * f[1] * s / w + 1


def _poly(f):
    w = f[0]
    return np.array([1 / w, 1.0]) if len(f) == 1 else np.array([1 / w ** 2, 2 * f[1] / w, 1.0])



@dataclass(frozen=True)
class LoopController:
    """A controller as gain, integrators and normalized real/complex zeros and poles.

    Parameters
    ----------
    gain : float
        ``k`` in ``C(s) = k / s^ni * ...`` (module doc).
    h : float
        Sample time of the discrete controller (s).
    integrators : int
        Number of poles at ``s = 0`` (``z = 1``).
    zeros, poles : tuple of tuples
        ``(w,)`` for a real factor ``1 + s/w``, ``(w, zeta)`` for a complex pair.
    prewarp : float, optional
        Tustin pre-warping frequency (rad/s).

    Examples
    --------
    A PID with a filter: ``k (1 + s/2)(1 + s/60) / (s (1 + s/1000))``.

    >>> c = LoopController(100.0, 0.0005, zeros=((2.0,), (60.0,)), poles=((1000.0,),))
    >>> c.order, round(float(abs(c.s_response(1e-4j) * 1e-4)), 3)
    (2, 100.0)
    >>> d = c.add_notch(80.0, 0.05, 0.5)  # manual shaping returns a new controller
    >>> d.order, len(d.zeros)
    (4, 3)
    >>> bool(np.isclose(c.freqresp([100.0])[0], c.to_controller().freqresp([100.0])[0]))
    True
    """

    gain: float
    h: float
    integrators: int = 1
    zeros: tuple = ()
    poles: tuple = ()
    prewarp: float | None = None

    def __post_init__(self):
        if not (math.isfinite(self.gain) and self.gain != 0):
            raise ValueError(f"gain must be finite and non-zero, got {self.gain}")
        if not self.h > 0:
            raise ValueError(f"sample time must be positive, got {self.h}")
        if not (isinstance(self.integrators, (int, np.integer)) and self.integrators >= 0):
            raise ValueError(f"integrators must be a whole number >= 0, got {self.integrators}")
        z = tuple(_check_factor(f, f"zero {i}") for i, f in enumerate(self.zeros))
        p = tuple(_check_factor(f, f"pole {i}") for i, f in enumerate(self.poles))
        if sum(map(len, z)) > sum(map(len, p)) + self.integrators:
            raise ValueError("improper controller: more zeros than poles")
        object.__setattr__(self, "zeros", z)
        object.__setattr__(self, "poles", p)
        object.__setattr__(self, "gain", float(self.gain))

    # -- manual shaping ---------------------------------------------------------
    def add_zero(self, w: float, zeta: float | None = None) -> "LoopController":
        """A new controller with one more real (``zeta`` None) or complex zero.

        Examples
        --------
        >>> LoopController(1.0, 0.0005).add_zero(5.0).add_pole(50.0).zeros
        ((5.0,),)"""
        return replace(self, zeros=self.zeros + ((w,) if zeta is None else (w, zeta),))

    def add_pole(self, w: float, zeta: float | None = None) -> "LoopController":
        """A new controller with one more real or complex pole.

        Examples
        --------
        >>> LoopController(1.0, 0.0005).add_pole(80.0, 0.3).poles
        ((80.0, 0.3),)"""
        return replace(self, poles=self.poles + ((w,) if zeta is None else (w, zeta),))

    def add_lead(self, w: float, ratio: float) -> "LoopController":
        """Lead (``ratio > 1``) or lag (``ratio < 1``) centred on ``w``: zero at ``w/sqrt(ratio)``.

        Examples
        --------
        >>> c = LoopController(1.0, 0.0005).add_lead(100.0, 4.0)
        >>> c.zeros, c.poles
        (((50.0,),), ((200.0,),))"""
        r = math.sqrt(ratio)
        return replace(self, zeros=self.zeros + ((w / r,),), poles=self.poles + ((w * r,),))

    def add_notch(self, w: float, zeta_zero: float, zeta_pole: float) -> "LoopController":
        """Notch (``zeta_zero < zeta_pole``) or peak filter at ``w`` (unit gain far from it).

        Examples
        --------
        >>> c = LoopController(1.0, 0.0005, integrators=0).add_notch(60.0, 0.05, 0.5)
        >>> round(float(abs(c.s_response(60j))), 6)  # zeta_zero / zeta_pole at the centre
        0.1"""
        return replace(self, zeros=self.zeros + ((w, zeta_zero),),
                       poles=self.poles + ((w, zeta_pole),))

    def move_zero(self, i: int, w: float | None = None, zeta: float | None = None):
        """A new controller with zero ``i`` at a new frequency and/or damping.

        Examples
        --------
        >>> LoopController(1.0, 0.0005, zeros=((5.0, 0.5),), poles=((9.0,),)).move_zero(0, zeta=0.7).zeros
        ((5.0, 0.7),)"""
        return replace(self, zeros=_moved(self.zeros, i, w, zeta))

    def move_pole(self, i: int, w: float | None = None, zeta: float | None = None):
        """A new controller with pole ``i`` at a new frequency and/or damping.

        Examples
        --------
        >>> LoopController(1.0, 0.0005, poles=((900.0,),)).move_pole(0, w=700.0).poles
        ((700.0,),)"""
        return replace(self, poles=_moved(self.poles, i, w, zeta))

    def with_gain(self, gain: float) -> "LoopController":
        """A new controller with gain ``gain``.

        Examples
        --------
        >>> LoopController(1.0, 0.0005).with_gain(3.0).gain
        3.0"""
        return replace(self, gain=gain)

    # -- responses --------------------------------------------------------------
    @property
    def order(self) -> int:
        """Number of poles (states of the discrete controller).

        Examples
        --------
        >>> LoopController(1.0, 0.0005, poles=((9.0, 0.2),)).order
        3"""
        return self.integrators + sum(map(len, self.poles))

    def s_response(self, s) -> np.ndarray:
        """``C(s)`` of the continuous prototype at complex ``s``.

        Examples
        --------
        >>> complex(LoopController(2.0, 0.0005, integrators=0, zeros=((1.0,),), poles=((1.0, 1.0),)).s_response(0j))
        (2+0j)"""
        s = np.asarray(s, dtype=complex)
        out = self.gain / s ** self.integrators
        for f in self.zeros:
            out = out * _factor(f, s)
        for f in self.poles:
            out = out / _factor(f, s)
        return out

    def warped(self, omega) -> np.ndarray:
        """``j alpha tan(omega h / 2)``: the s-plane point Tustin maps to ``e^{j omega h}``.

        Examples
        --------
        >>> c = LoopController(1.0, 0.0005)
        >>> bool(np.isclose(c.warped([1.0])[0], 1j, rtol=1e-6))  # no warping far below Nyquist
        True"""
        return 1j * self.alpha() * np.tan(np.asarray(omega, dtype=float) * self.h / 2)

    def freqresp(self, omega) -> np.ndarray:
        """Discrete response ``C(e^{j omega h})`` of the Tustin controller (exact).

        Examples
        --------
        >>> c = LoopController(1.0, 0.0005)  # Tustin integrator: h/2 (z+1)/(z-1), zero at Nyquist
        >>> abs(complex(c.freqresp([0.999999 * np.pi / 0.0005])[0])) < 1e-6
        True"""
        return self.s_response(self.warped(omega))

    def transfer_function(self):
        """``(num, den)`` of the continuous prototype, descending powers of s.

        Examples
        --------
        >>> LoopController(10.0, 0.0005, zeros=((2.0,),)).transfer_function()
        (array([ 5., 10.]), array([1., 0.]))"""
        num, den = np.array([self.gain]), np.concatenate([[1.0], np.zeros(self.integrators)])
        for f in self.zeros:
            num = np.convolve(num, _poly(f))
        for f in self.poles:
            den = np.convolve(den, _poly(f))
        return num, den

    def alpha(self) -> float:
        """Tustin's ``s = alpha (z - 1) / (z + 1)``: ``2 / h``, or pre-warped.

        Examples
        --------
        >>> LoopController(1.0, 0.0005).alpha()
        4000.0"""
        return tustin_alpha(self.h, self.prewarp)

    def discrete_tf(self) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` of ``C(z)``, descending powers of z: the prototype with
        ``s = alpha (z - 1) / (z + 1)`` substituted, both multiplied by ``(z + 1)^n``
        (:func:`robustdesign.analysis.convert.tustin_polynomial`).

        Equals :func:`robustdesign.analysis.convert.c2d` with Tustin (tested);
        the polynomial form because the shaper calls it thousands of times.

        Examples
        --------
        >>> num, den = LoopController(1.0, 0.0005).discrete_tf()  # 1/s -> (h/2)(z+1)/(z-1)
        >>> num, den / 4000
        (array([1., 1.]), array([ 1., -1.]))
        """
        num, den = self.transfer_function()
        return tustin_polynomial(num, den, self.alpha())

    def to_controller(self, name: str = "QFT controller", fast: bool = False) -> DiscreteController:
        """The discrete controller: Tustin of the prototype.

        The balanced bilinear realization of
        :func:`robustdesign.analysis.convert.c2d`, or with ``fast`` the
        canonical form of :meth:`discrete_tf` (the shaper's inner loop).

        Examples
        --------
        >>> c = LoopController(100.0, 0.0005, zeros=((5.0,),), poles=((900.0,),)).to_controller()
        >>> c.order, c.dt
        (2, 0.0005)
        """
        if fast:
            num, den = self.discrete_tf()
            return DiscreteController.from_tf(num, den, self.h, name)
        return c2d(self.transfer_function(), self.h, "tustin", self.prewarp, name)

    # -- parameter vector (the shaper's variables) ------------------------------
    def parameters(self) -> np.ndarray:
        """``[log10 k, log10 w, (log10 zeta), ...]`` over zeros then poles.

        Examples
        --------
        >>> LoopController(100.0, 0.0005, zeros=((10.0, 0.1),), poles=((1000.0,),)).parameters()
        array([ 2.,  1., -1.,  3.])"""
        x = [math.log10(abs(self.gain))]
        for f in self.zeros + self.poles:
            x += [math.log10(f[0])] + ([math.log10(f[1])] if len(f) == 2 else [])
        return np.array(x)

    def damping_mask(self) -> np.ndarray:
        """Which entries of :meth:`parameters` are (log10) dampings.

        Examples
        --------
        >>> LoopController(100.0, 0.0005, zeros=((10.0, 0.1),), poles=((1000.0,),)).damping_mask()
        array([False, False,  True, False])"""
        m = [False]
        for f in self.zeros + self.poles:
            m += [False] + ([True] if len(f) == 2 else [])
        return np.array(m)

    def from_parameters(self, x) -> "LoopController":
        """The controller of the same structure with parameters ``x`` (see :meth:`parameters`).

        Examples
        --------
        >>> c = LoopController(100.0, 0.0005, zeros=((10.0,),), poles=((1000.0,),))
        >>> c.from_parameters([1.0, 0.0, 2.0]).gain, c.from_parameters([1.0, 0.0, 2.0]).poles
        (10.0, ((100.0,),))"""
        x = list(np.asarray(x, dtype=float))
        gain = math.copysign(10 ** x.pop(0), self.gain)

        def take(factors):
            out = []
            for f in factors:
                out.append(tuple(10 ** x.pop(0) for _ in f))
            return tuple(out)

        return replace(self, gain=gain, zeros=take(self.zeros), poles=take(self.poles))

    def table(self) -> str:
        """The factors, one per line.

        Examples
        --------
        >>> print(LoopController(5.0, 0.0005, poles=((80.0, 0.3),)).table().splitlines()[1])
          pole pair  w = 80 rad/s, zeta = 0.3"""
        def fmt(f):
            return f"real  w = {f[0]:.5g} rad/s" if len(f) == 1 else \
                f"pair  w = {f[0]:.5g} rad/s, zeta = {f[1]:.4g}"
        lines = [f"C(s) = {self.gain:.6g} / s^{self.integrators} * zeros / poles "
                 f"(order {self.order}, Tustin at h = {self.h:g} s)"]
        lines += [f"  zero {fmt(f)}" for f in self.zeros]
        lines += [f"  pole {fmt(f)}" for f in self.poles]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def _moved(factors, i, w, zeta):
    f = list(factors[i])
    if w is not None:
        f[0] = w
    if zeta is not None:
        if len(f) == 1:
            raise ValueError(f"factor {i} is real; it has no damping to move")
        f[1] = zeta
    return factors[:i] + (tuple(f),) + factors[i + 1:]
