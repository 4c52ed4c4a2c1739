"""Stability verdicts of one run: divergence, limit cycle, linearized loop.

"Stable" (BENCHMARK.md, "Requirements"): the run stays finite, has no limit
cycle, and, for a linear controller, the linearized loop is stable at every
gear slope (all closed-loop poles strictly inside the unit circle, the
measurement delay included).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sampled import closed_loop_matrix
from ..benchmark import Benchmark
from ..controller import DiscreteController
from ..plant import Plant
from ..simulate import RunResult
from ..simulate.segments import segment_maps
from .metrics import has_limit_cycle, peak_to_peak

__all__ = ["Stability", "linearized_radii", "stability_of"]


@dataclass(frozen=True)
class Stability:
    """Why a run is or is not stable.

    Attributes
    ----------
    diverged_at : float or None
        Time (s) at which the run left the divergence bounds.
    limit_cycle_pp : float or None
        z's peak-to-peak (m) over the late window when it is a limit cycle.
    radius : float or None
        Largest closed-loop pole modulus of the linearized loop over the gear
        slopes (None for a nonlinear controller).
    radius_k1 : float or None
        The gear slope (Nm/rad) where that radius is attained.
    """

    diverged_at: float | None
    limit_cycle_pp: float | None
    radius: float | None
    radius_k1: float | None

    @property
    def stable(self) -> bool:
        """True when none of the three failures applies."""
        return (self.diverged_at is None and self.limit_cycle_pp is None
                and (self.radius is None or self.radius < 1.0))

    def reason(self) -> str:
        """Short text of the failures ("" when stable)."""
        parts = []
        if self.diverged_at is not None:
            parts.append(f"diverged at t = {self.diverged_at:.3f} s")
        if self.limit_cycle_pp is not None:
            parts.append(f"limit cycle of {1e6 * self.limit_cycle_pp:.1f} um peak-to-peak")
        if self.radius is not None and self.radius >= 1.0:
            parts.append(f"linearized loop unstable at k1 = {self.radius_k1:.4g} Nm/rad "
                         f"(pole modulus {self.radius:.7g})")
        return ", ".join(parts)


def linearized_radii(plant: Plant, ctrl: DiscreteController, h: float, gain: float = 1.0,
                     delay: int = 1) -> list[tuple[float, float]]:
    """``(k1, spectral radius)`` of the sampled closed loop at every gear slope.

    Examples
    --------
    >>> from robustdesign import load_benchmark, reference_pid
    >>> b = load_benchmark()
    >>> radii = linearized_radii(Plant.from_benchmark(b), reference_pid(b), b.h)
    >>> [k for k, _ in radii] == list(b.gear.slopes), all(r < 1 for _, r in radii)
    (True, True)
    """
    seg = segment_maps(plant, h)            # the exact sampled maps: ZOH per gear slope
    Cy = np.zeros((1, 8))
    Cy[0, 0] = 1.0                          # the measured motor angle
    loops = np.stack([closed_loop_matrix(seg.maps[i, -1, :, :8], seg.maps[i, -1, :, 8:9], Cy,
                                         ctrl, gain, delay)
                      for i in range(len(plant.gear.slopes))])
    radii = np.abs(np.linalg.eigvals(loops)).max(axis=1)
    return [(k1, float(r)) for k1, r in zip(plant.gear.slopes, radii)]


def stability_of(result: RunResult, plant: Plant, bench: Benchmark) -> Stability:
    """The stability verdict of a finished run."""
    m = bench.metrics
    lc = None
    if result.diverged_at is None and has_limit_cycle(
            result.z, m.limit_cycle_window, m.limit_cycle_ref_window,
            m.limit_cycle_max, m.limit_cycle_decay):
        lc = peak_to_peak(result.z, *m.limit_cycle_window)
    radius = k1 = None
    run = result.run
    if isinstance(run.controller, DiscreteController):
        delay = bench.control.delay_samples if run.delay is None else run.delay
        k1, radius = max(linearized_radii(plant, run.controller, bench.h, run.gain, delay),
                         key=lambda kr: kr[1])
    return Stability(result.time_diverged, lc, radius, k1)
