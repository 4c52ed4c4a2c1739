"""The closed loop of the benchmark: plant, delay, noise, saturation, ZOH.

The loop (BENCHMARK.md, "Control loop")::

    m_j = qm(t_j) + nu_j,   e_k = -m_{k-d},   u_k = sat(g * C(z) e_k),
    plant driven by (u_k, w_k, v_k) held over [t_k, t_{k+1})

with ``d`` the delay in samples (1 nominally, 4 in the delay test) and ``g``
the loop-gain factor (1, or 2.5 in the gain test).
"""
from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable, Iterable, Union

import numpy as np

from ..benchmark import Benchmark, load_benchmark
from ..controller import ControllerError, DiscreteController, NonlinearController
from ..plant import Plant
from ..threads import one_blas_thread
from .segments import segment_maps
from .sequence import Sequence, build_sequence

__all__ = ["Run", "RunResult", "Simulator", "Z_DIVERGED", "U_DIVERGED", "INTEGRATORS"]

#: A run has diverged once the tool is this far (m) from rest: a thousand
#: times the errors of any working controller.
Z_DIVERGED = 1.0
#: ... or once the controller asks for this much torque (Nm) before saturation.
U_DIVERGED = 1e12

#: Plant integrators: ``"exact"`` (the sampled map of the gear segment the state is in
#: at the start of each sample, :mod:`.segments`) and ``"rk4"`` (the reference:
#: classical Runge-Kutta, ``substeps`` steps per sample).
INTEGRATORS = ("exact", "rk4")

Controller = Union[DiscreteController, NonlinearController]


@dataclass(frozen=True)
class Run:
    """One closed-loop simulation: a model, a controller, a gain and a delay."""

    model: str
    controller: Controller
    gain: float = 1.0
    delay: int | None = None


@dataclass(frozen=True, eq=False)
class RunResult:
    """Sampled tool position ``z`` (m) and saturated torque ``u`` (Nm) of a run.

    ``diverged_at`` is the sample where the run left the bounds of
    :data:`Z_DIVERGED` / :data:`U_DIVERGED` (the signals are NaN from there),
    or None.
    """

    run: Run
    z: np.ndarray
    u: np.ndarray
    diverged_at: int | None
    h: float

    @property
    def diverged(self) -> bool:
        """True when the run was stopped early."""
        return self.diverged_at is not None

    @property
    def time_diverged(self) -> float | None:
        """Time (s) at which the run diverged, or None."""
        return None if self.diverged_at is None else self.diverged_at * self.h


class Simulator:
    """Simulate controllers on the benchmark's models.

    Parameters
    ----------
    bench : Benchmark, optional
        The definition (default: the shipped one).
    sequence : Sequence, optional
        Disturbances and noise (default: the benchmark's sequence).
    integrator : {"exact", "rk4"}
        ``"exact"`` advances each sample with the exact sampled map of the gear
        segment the state starts it in (:mod:`robustdesign.simulate.segments`);
        ``"rk4"`` integrates with RK4, the reference the accuracy tests use.
    substeps : int
        RK4 steps per sample (2 meets the definition's 0.1 % accuracy); unused
        by the exact integrator.
    workers : int, optional
        Threads for :meth:`run_many` (default: the number of cores).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> sim = Simulator()
    >>> res = sim.run("nom", reference_pid())
    >>> res.z.shape, res.diverged
    ((94000,), False)
    >>> ref = Simulator(integrator="rk4").run("nom", reference_pid())
    >>> bool(abs(ref.z - res.z).max() < 1e-4 * abs(ref.z).max())
    True
    """

    def __init__(self, bench: Benchmark | None = None, sequence: Sequence | None = None,
                 substeps: int = 2, workers: int | None = None, integrator: str = "exact"):
        self.bench = bench if bench is not None else load_benchmark()
        self.sequence = sequence if sequence is not None else build_sequence(self.bench)
        if self.sequence.h != self.bench.control.h:
            raise ValueError("the sequence's sample time differs from the benchmark's h")
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, "
                             f"got {integrator!r}")
        self.substeps = substeps
        self.integrator = integrator
        self.workers = workers or os.cpu_count() or 1
        self._plants: dict[str, Plant] = {}
        self._registered: set[str] = set()

    def plant(self, name: str) -> Plant:
        """The nonlinear model ``name``, built once."""
        if name not in self._plants:
            self._plants[name] = Plant.from_benchmark(self.bench, name)
        return self._plants[name]

    def register(self, plant: Plant) -> str:
        """Make ``plant`` (any model, e.g. a point of an uncertainty box) simulable.

        Runs then name it by ``plant.name``; a registered name replaces the
        definition's model of that name.

        Examples
        --------
        >>> sim = Simulator()
        >>> from robustdesign import Plant
        >>> p = Plant.from_benchmark(sim.bench, "M2:1")
        >>> sim.register(p) == "M2:1" and sim.plant("M2:1") is p
        True
        """
        self._plants[plant.name] = plant
        self._registered.add(plant.name)
        return plant.name

    def run(self, model: str, controller: Controller, gain: float = 1.0,
            delay: int | None = None) -> RunResult:
        """Simulate one closed loop from rest over the whole sequence."""
        return self.run_many([Run(model, controller, gain, delay)])[0]

    def run_many(self, runs: Iterable[Run],
                 progress: Callable[[int, int], None] | None = None) -> list[RunResult]:
        """Simulate several runs; results in the order given.

        Runs of linear controllers go to the compiled kernel in a few batches
        (one compiled call each, in parallel threads); runs of controller
        objects one after the other (a controller object carries state and its
        Python loop holds the GIL).  ``progress(done, total)`` is called as
        runs finish.  The numbers do not depend on the batching or the threads.
        """
        return self.map_runs(runs, None, progress)

    def map_runs(self, runs: Iterable[Run], fn: Callable[[RunResult], Any] | None,
                 progress: Callable[[int, int], None] | None = None) -> list:
        """``[fn(r) for r in self.run_many(runs)]``, the signals not kept.

        ``fn`` is called, in the simulating thread, on each result as soon as its
        batch is done; the result's ``z`` and ``u`` live in a buffer that the
        thread's next batch overwrites, so ``fn`` must keep numbers, not the
        arrays (the evaluator and the tuner keep metrics).  This saves the
        memory of all the signals (1.5 MB a run) and the time to fault it in.
        ``fn=None`` keeps every result: that is :meth:`run_many`.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> sim = Simulator()
        >>> peaks = sim.map_runs([Run(m, reference_pid()) for m in ("nom", "M1:1")],
        ...                      lambda r: float(abs(r.z).max()))
        >>> peaks == [float(abs(sim.run(m, reference_pid()).z).max()) for m in ("nom", "M1:1")]
        True
        """
        runs = list(runs)
        for r in runs:
            self._check(r)
        with one_blas_thread():        # the segment maps' expm: small matrices
            return self._map(runs, fn, progress)

    def _map(self, runs: list[Run], fn, progress) -> list:
        total, done = len(runs), 0
        out: list = [None] * total
        finished = [False] * total
        linear = [i for i, r in enumerate(runs) if isinstance(r.controller, DiscreteController)]
        if linear:
            batch = self._batch([runs[i] for i in linear], keep=fn is None)
            chunks = _chunks(len(linear), self.workers, None if fn is None else STREAM_BATCH)
            for (a, b), part in batch.simulate(chunks, self.workers, fn):
                for j, value in zip(range(a, b), part):
                    out[linear[j]], finished[linear[j]] = value, True
                done += b - a
                if progress:
                    progress(done, total)
        for i, r in enumerate(runs):
            if not finished[i]:
                res = self._simulate_object(r)
                out[i] = res if fn is None else fn(res)
                done += 1
                if progress:
                    progress(done, total)
        return out

    # -- internals -----------------------------------------------------------
    def _check(self, run: Run) -> None:
        c = run.controller
        if isinstance(c, DiscreteController):
            c.check_sample_time(self.bench.control.h)
        elif not isinstance(c, NonlinearController):
            raise ControllerError(
                f"cannot simulate a {type(c).__name__}: give a DiscreteController or an "
                "object with reset() and step(e) -> u")
        delay = self._delay(run)
        if not (isinstance(delay, (int, np.integer)) and delay >= 0):
            raise ValueError(f"delay must be a whole number of samples >= 0, got {delay!r}")
        if not np.isfinite(run.gain):
            raise ValueError(f"loop gain factor must be finite, got {run.gain!r}")

    def _delay(self, run: Run) -> int:
        return self.bench.control.delay_samples if run.delay is None else run.delay

    def _batch(self, runs: list[Run], keep: bool = True) -> "_Batch":
        """Pack runs of linear controllers into the arrays of ``_kernel.simulate_batch``."""
        models = list(dict.fromkeys(r.model for r in runs))
        ctrls = list({id(r.controller): r.controller for r in runs}.values())
        plants = [self.plant(m) for m in models]
        # the definition's models' maps are stored for later processes (segments.segment_maps)
        maps = [segment_maps(p, self.bench.control.h, store=m not in self._registered)
                for m, p in zip(models, plants)]
        # each controller's A, B, C, D row by row, one after the other (_kernel.simulate_batch)
        parts = [np.concatenate([np.ravel(m) for m in (c.A, c.B, c.C, c.D)]) for c in ctrls]
        offset = np.cumsum([0] + [len(x) for x in parts[:-1]]).astype(np.int64)
        where = {id(c): k for k, c in enumerate(ctrls)}
        return _Batch(self, runs, np.stack([p.kernel_parameters() for p in plants]),
                      np.stack([m.maps for m in maps]), np.stack([m.breakpoints for m in maps]),
                      (np.concatenate(parts), offset,
                       np.array([c.order for c in ctrls], dtype=np.int64)),
                      np.array([models.index(r.model) for r in runs], dtype=np.int64),
                      np.array([where[id(r.controller)] for r in runs], dtype=np.int64),
                      np.array([float(r.gain) for r in runs]),
                      np.array([self._delay(r) for r in runs], dtype=np.int64), keep)

    def _simulate_object(self, run: Run) -> RunResult:
        plant = self.plant(run.model)
        seq = self.sequence
        z = np.empty(seq.n_samples)
        u = np.empty(seq.n_samples)
        ctl = self.bench.control
        k = _simulate_object(plant.kernel_parameters(), segment_maps(plant, ctl.h),
                             self.integrator == "exact", run.controller, seq.w, seq.v,
                             seq.noise, float(run.gain), int(self._delay(run)), ctl.u_max, ctl.h,
                             self.substeps, z, u)
        return RunResult(run, z, u, None if k < 0 else int(k), ctl.h)


class _Batch:
    """Runs of linear controllers packed for ``_kernel.simulate_batch``; each
    :meth:`run` call simulates a contiguous range of them in one compiled call,
    into arrays kept for the results (``keep``) or into the thread's buffers."""

    def __init__(self, sim: Simulator, runs, P, maps, bp, ctrl, model, which, gain, delay,
                 keep: bool):
        self.sim, self.runs = sim, runs
        self.P, self.maps, self.bp, self.ctrl = P, maps, bp, ctrl
        self.model, self.which, self.gain, self.delay = model, which, gain, delay
        self.kernel = _batch_kernel()
        n = sim.sequence.n_samples
        if keep:
            self.out = (np.empty((len(runs), n)), np.empty((len(runs), n)),
                        np.full(len(runs), -1, dtype=np.int64))
        else:
            self.out = None

    def run(self, a: int, b: int, fn=None) -> list:
        """Simulate runs ``a`` to ``b - 1``; their results (or ``fn`` of them)."""
        sim, seq, ctl = self.sim, self.sim.sequence, self.sim.bench.control
        if self.out is not None:
            z, u, stop = (x[a:b] for x in self.out)
        else:
            z, u, stop = (x[:b - a] for x in _buffers(b - a, seq.n_samples))
        F, offset, order = self.ctrl
        self.kernel(self.P, self.maps, self.bp, sim.integrator == "exact", F, offset, order,
                    self.model[a:b], self.which[a:b], self.gain[a:b], self.delay[a:b], seq.w,
                    seq.v, seq.noise, ctl.u_max, ctl.h, sim.substeps, Z_DIVERGED, U_DIVERGED,
                    z, u, stop)
        res = [RunResult(self.runs[j], z[j - a], u[j - a],
                         None if stop[j - a] < 0 else int(stop[j - a]), ctl.h)
               for j in range(a, b)]
        return res if fn is None else [fn(r) for r in res]

    def simulate(self, chunks: list[tuple[int, int]], workers: int, fn=None):
        """Run the chunks (in ``workers`` threads); yields ``((a, b), results)`` in order."""
        if workers == 1 or len(chunks) == 1:
            for a, b in chunks:
                yield (a, b), self.run(a, b, fn)
            return
        with ThreadPoolExecutor(max_workers=min(workers, len(chunks))) as pool:
            yield from zip(chunks, pool.map(lambda ab: self.run(*ab, fn), chunks))


@lru_cache(maxsize=1)
def _batch_kernel():
    """``simulate_batch``: compiled ahead of time if built for this kernel (:mod:`.aot`;
    the same numbers, without starting numba), else the JIT kernel."""
    from . import aot

    fn = aot.load()
    if fn is None:
        from . import _kernel

        fn = _kernel.simulate_batch
    return fn


#: Runs per compiled call when the signals are not kept (:meth:`Simulator.map_runs`):
#: the thread's buffer (1.5 MB a run) stays in cache between calls.
STREAM_BATCH = 8
_LOCAL = threading.local()


def _buffers(runs: int, n: int):
    """This thread's reusable ``(z, u, stop)`` buffers for ``runs`` runs of n samples."""
    buf = getattr(_LOCAL, "buf", None)
    if buf is None or buf[0].shape[0] < runs or buf[0].shape[1] != n:
        buf = _LOCAL.buf = (np.empty((runs, n)), np.empty((runs, n)),
                            np.empty(runs, dtype=np.int64))
    return buf


def _chunks(n: int, workers: int, size: int | None = None) -> list[tuple[int, int]]:
    """``[a, b)`` ranges of ``size`` runs (default: about 4 batches per worker thread)."""
    if size is None:
        size = max(1, -(-n // (4 * workers))) if workers > 1 else n
    return [(a, min(n, a + size)) for a in range(0, n, size)]


def _simulate_object(p, seg, exact, ctrl, w, v, noise, gain, delay, u_max, h, substeps,
                     z_out, u_out):
    """The loop of ``_kernel.simulate_linear`` for any ``reset()/step(e)`` object."""
    from . import _kernel

    ctrl.reset()
    x = np.zeros(8)
    buf = np.zeros(delay + 1)
    n = w.shape[0]
    for k in range(n):
        z = _kernel.tool_position(p, x)
        buf[k % (delay + 1)] = x[0] + noise[k]
        e = -buf[(k - delay) % (delay + 1)] if k >= delay else 0.0
        try:
            out = ctrl.step(e)
        except (OverflowError, FloatingPointError):
            out = np.inf
        y = gain * _torque(ctrl, out, k * h)
        if not (abs(z) <= Z_DIVERGED and abs(y) <= U_DIVERGED):
            z_out[k:] = np.nan
            u_out[k:] = np.nan
            return k
        u = min(max(y, -u_max), u_max)
        z_out[k], u_out[k] = z, u
        if exact:
            _kernel.advance_exact(seg.maps, seg.breakpoints, x, u, w[k], v[k])
        else:
            _kernel.advance(p, x, u, w[k], v[k], h, substeps)
    return -1


def _torque(ctrl, out, t: float) -> float:
    """The number a controller object's ``step(e)`` returned, checked.

    A real number (int, float, a numpy scalar or one-element array) is the
    torque; text, booleans, several outputs and NaN are errors of the
    controller (inf counts as a diverging run: it asks for unbounded torque).
    """
    if isinstance(out, np.ndarray) and out.size == 1 and out.dtype.kind in "iuf":
        out = out.reshape(()).item()
    if isinstance(out, (bool, np.bool_)) or not isinstance(
            out, (int, float, np.integer, np.floating)):
        raise ControllerError(
            f"controller {type(ctrl).__name__}: step(e) must return one number (a SISO "
            f"torque), got {out!r}"[:300])
    try:
        y = float(out)
    except OverflowError:  # e.g. a huge Python int
        return math.inf
    if math.isnan(y):
        raise ControllerError(f"controller {type(ctrl).__name__}: step(e) returned NaN at "
                              f"t = {t:.4f} s")
    return y


def warm_up() -> None:
    """Compile (or load from cache) the kernels of :mod:`._kernel` on a tiny problem."""
    from . import _kernel

    plant = Plant.from_benchmark(load_benchmark())
    p = plant.kernel_parameters()
    seg = segment_maps(plant, 5e-4)
    z = np.zeros(4)
    out = np.zeros((1, 4))
    maps, bp = np.array(seg.maps[None]), np.array(seg.breakpoints[None])   # writable, as
    one = np.zeros(1, np.int64)                                            # the Simulator's
    for exact in (True, False):
        _kernel.simulate_batch(p[None], maps, bp, exact, np.array([0.5, 1.0, 1.0, 1.0]),
                               one, one + 1, one, one, np.ones(1), one + 1, z, z, z, 20.0,
                               5e-4, 2, 1.0, 1e12, out, out.copy(), one.copy())
    x = np.zeros(8)
    _kernel.advance(p, x, 0.0, 0.0, 0.0, 5e-4, 2)
    _kernel.advance_exact(seg.maps, seg.breakpoints, x, 0.0, 0.0, 0.0)
    _kernel.tool_position(p, x)
