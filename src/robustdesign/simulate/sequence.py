"""The disturbance sequence and the measurement noise as sample arrays."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..benchmark.definition import Benchmark, Event

__all__ = ["Sequence", "build_sequence"]


@dataclass(frozen=True, eq=False)
class Sequence:
    """Inputs of one closed-loop run, one value per sample.

    Attributes
    ----------
    w, v : ndarray
        Motor and tool torque disturbances (Nm), held over each sample.
    noise : ndarray
        Measurement noise added to the motor angle (rad).
    holding : ndarray
        The held step level of ``w + v`` (Nm), taken out of TRMS.
    h : float
        Sample time (s).
    """

    w: np.ndarray
    v: np.ndarray
    noise: np.ndarray
    holding: np.ndarray
    h: float

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return self.w.shape[0]

    @property
    def time(self) -> np.ndarray:
        """Sample instants ``t_k = k h`` (s)."""
        return np.arange(self.n_samples) * self.h

    def slice(self, start: int, stop: int) -> "Sequence":
        """The samples ``[start, stop)`` as a sequence of their own."""
        return Sequence(*(a[start:stop].copy() for a in (self.w, self.v, self.noise,
                                                          self.holding)), self.h)

    def without_noise(self) -> "Sequence":
        """The same disturbances with the measurement noise set to zero."""
        return Sequence(self.w, self.v, np.zeros_like(self.noise), self.holding, self.h)


def _event_signal(e: Event, seq, h: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The signal one event adds to its channel, and its held-step part."""
    sig = np.zeros(n)
    if e.kind == "step":
        sig[e.start:] = e.amplitude
    elif e.kind == "release":
        sig[e.start:] = -e.amplitude
    elif e.kind == "pulse":
        sig[e.start:e.start + seq.pulse_samples] = e.amplitude
    else:  # chirp, BENCHMARK.md: phase 2 pi (f0 tau + (f1 - f0) tau^2 / (2 Tc))
        tau = np.arange(e.active) * h
        tc = e.active * h
        phase = 2 * np.pi * (seq.chirp_f0 * tau + (seq.chirp_f1 - seq.chirp_f0) * tau ** 2
                             / (2 * tc))
        sig[e.start:e.start + e.active] = e.amplitude * np.sin(phase)
    held = sig if e.kind in ("step", "release") else np.zeros(n)
    return sig, held


def build_sequence(bench: Benchmark) -> Sequence:
    """The benchmark's disturbance sequence and noise (BENCHMARK.md).

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> s = build_sequence(load_benchmark())
    >>> s.n_samples, float(s.w[2000]), float(s.v[38000]), float(s.holding[40000])
    (94000, 10.0, 5.0, 5.0)
    """
    seq, h = bench.sequence, bench.control.h
    n = seq.n_samples
    channels = {"w": np.zeros(n), "v": np.zeros(n)}
    holding = np.zeros(n)
    for e in seq.events:
        sig, held = _event_signal(e, seq, h, n)
        channels[e.channel] += sig
        holding += held
    noise = np.random.default_rng(bench.noise.seed).standard_normal(n) * bench.noise.sigma
    return Sequence(channels["w"], channels["v"], noise, holding, h)
