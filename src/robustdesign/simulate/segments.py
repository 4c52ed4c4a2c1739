"""Exact sampled maps of the plant, one per gear segment.

Within gear segment ``i`` (``b_i <= |delta| < b_{i+1}``, ``delta = qm - qa1``)
the gear torque is affine in the deflection::

    g(delta) = k_i delta + sign(delta) o_i,    o_i = tq_i - k_i b_i

(``tq_i`` the torque at breakpoint ``b_i``, ``k_i`` the slope), so between
two samples the plant is the linear system ``x' = A_i x + B [u + w, v]``
plus the constant force ``sign(delta) o_i`` on the gear, with ``A_i`` the
linearization at slope ``k_i`` (:meth:`robustdesign.plant.Plant.linear`).
With the inputs held over the sample (ZOH) its exact solution over one
sample is::

    x_{k+1} = Phi_i x_k + G_i [u_k + w_k, v_k, sign(delta_k)]

with ``[Phi_i, G_i]`` the top rows of ``expm([[A_i, B_i], [0, 0]] h)``
(Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
eq. 4.58; the offset is a third held input).  The simulator picks the
segment from ``delta_k`` at the start of each sample.  A sample whose end
state lies in another segment crossed a breakpoint; it is split where the
deflection, interpolated linearly between its start and end values, meets
the breakpoint, rounded to ``h / FRACTIONS``: the map of the first segment
over ``m h / FRACTIONS``, then that of the next over the rest.  Without the
split the reference PID's ringing run on M2:1 misses the definition's 0.1 %
accuracy (e4 off by 1.1 % from a converged integration); with it every metric
of every shipped design stays far inside (``tests/test_exact_kernel.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..plant import Plant
from . import mapstore

__all__ = ["SegmentMaps", "segment_maps", "FRACTIONS"]

#: Resolution of the split of a sample that crosses a breakpoint: h / FRACTIONS.
FRACTIONS = 16


@dataclass(frozen=True, eq=False)
class SegmentMaps:
    """The per-segment sampled maps of one plant at one sample time.

    Attributes
    ----------
    maps : ndarray, shape (S, Q, 8, 11)
        ``maps[i, k]`` is ``[Phi_i, G_i]`` of gear segment ``i`` over
        ``(k + 1) h / Q`` (``Q = FRACTIONS``; ``maps[i, Q - 1]`` is the whole
        sample): columns 0-7 act on the state, 8 on ``u + w``, 9 on ``v``, 10
        on ``sign(qm - qa1)``.
    breakpoints : ndarray, shape (S,)
        ``|qm - qa1|`` where each segment starts (the first is 0).
    h : float
        Sample time (s).
    """

    maps: np.ndarray
    breakpoints: np.ndarray
    h: float

    def segment(self, delta: float) -> int:
        """Index of the gear segment of the deflection ``delta`` (rad).

        Examples
        --------
        >>> from robustdesign import Plant, load_benchmark
        >>> m = segment_maps(Plant.from_benchmark(load_benchmark()), 5e-4)
        >>> m.segment(0.0), m.segment(-0.02), m.segment(0.064), m.segment(1.0)
        (0, 1, 4, 4)
        """
        return int(np.searchsorted(self.breakpoints, abs(delta), side="right") - 1)

    def step(self, x: np.ndarray, u: float, w: float = 0.0, v: float = 0.0) -> np.ndarray:
        """The state one sample after ``x`` with ``u, w, v`` held (the kernel's step).

        Examples
        --------
        At rest with no input the plant stays at rest; a held motor torque
        first moves the motor:

        >>> from robustdesign import Plant, load_benchmark
        >>> m = segment_maps(Plant.from_benchmark(load_benchmark()), 5e-4)
        >>> x = m.step(np.zeros(8), 1.0)
        >>> bool(np.all(m.step(np.zeros(8), 0.0) == 0)), bool(x[4] > abs(x[5]))
        (True, True)
        """
        from . import _kernel

        out = np.array(x, dtype=float)
        _kernel.advance_exact(self.maps, self.breakpoints, out, float(u), float(w), float(v))
        return out


def segment_maps(plant: Plant, h: float, store: bool = False) -> SegmentMaps:
    """The exact ZOH maps of ``plant`` per gear segment (module docstring), cached.

    Computed once per process and plant; maps stored on disk by an earlier
    process (:mod:`.mapstore`) are read back instead of computed, bit for
    bit the same numbers.  ``store`` writes them there if they are not yet
    (the simulator does so for the definition's models, not for the points
    of a box search, of which there can be thousands).

    Examples
    --------
    >>> from robustdesign import Plant, load_benchmark
    >>> m = segment_maps(Plant.from_benchmark(load_benchmark()), 5e-4)
    >>> m.maps.shape, m.breakpoints.tolist()
    ((5, 16, 8, 11), [0.0, 0.016, 0.032, 0.048, 0.064])
    """
    seg, inputs, stored = _maps(plant, float(h))
    if store and not stored and inputs not in _SAVED:
        mapstore.save(inputs, _SOURCES, seg.maps)
        _SAVED.add(inputs)
    return seg


#: The code the stored maps' bits depend on (part of their digest, :mod:`.mapstore`).
_SOURCES = (Path(__file__),)
#: Inputs of the maps this process has written.
_SAVED: set[bytes] = set()


def _generators(plant: Plant) -> np.ndarray:
    """``[[A_i, B_i], [0, 0]]`` of every gear segment (module docstring), (S, 11, 11)."""
    g, p = plant.gear, plant.params
    gear_force = np.zeros(8)
    gear_force[4], gear_force[5] = -1.0 / p.Jm, 1.0 / p.Ja1     # +g acts -1 on Jm, +1 on Ja1
    M = np.zeros((len(g.slopes), 11, 11))
    for i, (k, b, tq) in enumerate(zip(g.slopes, g.breakpoints, g.torque_at_breakpoints)):
        lin = plant.linear(k)
        M[i, :8, :8] = lin.A
        M[i, :8, 8] = lin.B[:, 0]                 # u + w (both act on the motor)
        M[i, :8, 9] = lin.B[:, 2]                 # v (on the last inertia)
        M[i, :8, 10] = gear_force * (tq - k * b)  # sign(delta) o_i
    return M


@lru_cache(maxsize=256)
def _maps(plant: Plant, h: float) -> tuple[SegmentMaps, bytes, bool]:
    """The maps, the bytes that name them in the store, and whether they came from it."""
    M, q = _generators(plant), FRACTIONS
    inputs = np.array([h, q], dtype="<f8").tobytes() + M.astype("<f8").tobytes()
    shape = (M.shape[0], q, 8, 11)
    out = mapstore.load(inputs, _SOURCES, shape)
    stored = out is not None
    if not stored:
        out = _compute(M, h)
    out.setflags(write=False)
    bp = np.array(plant.gear.breakpoints, dtype=float)
    bp.setflags(write=False)
    return SegmentMaps(out, bp, h), inputs, stored


def _compute(M: np.ndarray, h: float) -> np.ndarray:
    """The maps over ``k h / Q``, k = 1..Q, from the generators ``M`` (S, 11, 11)."""
    import scipy.linalg   # here, not at the top: a stored map needs no scipy

    from ..threads import one_blas_thread

    q = FRACTIONS
    with one_blas_thread():     # scipy's BLAS, loaded just now, gets one thread too
        # over h / q, then its powers: the maps over k h / q (the last one: the whole sample)
        E = scipy.linalg.expm(M * (h / q))
        out = np.empty((M.shape[0], q, 8, 11))
        Ek = E
        for k in range(q):
            out[:, k] = Ek[:, :8]
            Ek = Ek @ E
    return out
