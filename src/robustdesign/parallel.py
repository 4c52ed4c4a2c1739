"""Ordered parallel map over candidates: in-process, a local process pool, or Dask.

All backends share one contract: ``backend.map(fn, items)`` returns
``[fn(item) for item in items]`` in the order of ``items``, whatever order the
workers finish in; ``backend.map_batches(fn, items)`` returns the same list
from a ``fn`` that takes a list of items and returns their results (each
worker gets a few contiguous batches, so that per-item overhead, like the
tuner's compiled simulation calls, is paid once per batch).  With a
deterministic ``fn`` the three give identical results, so a computation's
outcome never depends on where it ran.

``fn`` must be picklable for the process pool (a module-level function or an
instance of a module-level class); Dask pickles it with cloudpickle.  Workers
live as long as the backend: open it once (a ``with`` block) and map many
times, so start-up and the numba kernels' cache load are paid once per
worker, not once per call.

Forking a process whose numba or BLAS threads are running can deadlock the
child, so the local pool never forks the caller.  By default it starts its
workers from a fork server (``"forkserver"``, where the platform has it): a
fresh single-threaded process, started with the pool's single-threaded
environment the first time a pool is opened, that loads the simulation
kernels once (:mod:`robustdesign._pool_start`) and forks every later worker
with them loaded, so that the second and later pools of a process start in
milliseconds.  ``"spawn"`` starts each worker as a new interpreter (about a
second each, for the imports and the kernels' cache load).  At exit the
fork server is stopped and waited for, so that its workers' CPU time counts
among the process's children, as spawned workers' does.

A worker, spawned or forked by the server, normally re-imports the parent's
``__main__`` (to find
functions defined there), which re-runs a script written without an
``if __name__ == "__main__":`` guard, and that script's own pool start then
fails ("An attempt has been made to start a new process before the current
process has finished its bootstrapping phase").  The pool's workers need
nothing from ``__main__`` (the tuner's objective and the worker start-up live
in this package), so by default the workers start without it
(``import_main=False``): the README's examples run as plain scripts, as
``python -m`` modules and in notebooks alike.
"""
from __future__ import annotations

import contextlib
import functools
import multiprocessing
import os
import threading
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterable, Sequence

__all__ = ["Backend", "SerialBackend", "ProcessBackend", "DaskBackend", "get_backend", "beside",
           "side_process"]


class Backend:
    """Base of the backends: an ordered ``map`` and a lifetime (context manager)."""

    #: Short name ("serial", "local", "dask").
    kind = "base"

    @property
    def workers(self) -> int:
        """Number of workers evaluating in parallel."""
        raise NotImplementedError

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list:
        """``[fn(x) for x in items]``, computed by the workers, in input order."""
        raise NotImplementedError

    def map_batches(self, fn: Callable[[list], list], items: Iterable[Any],
                    size: int | None = None) -> list:
        """``fn(items)`` computed in contiguous batches of ``size`` items by the workers.

        ``fn`` maps a list of items to the list of their results; the batches
        are joined in input order.  Default ``size``: two batches per worker.

        Examples
        --------
        >>> SerialBackend().map_batches(lambda xs: [x * x for x in xs], [1, 2, 3])
        [1, 4, 9]
        """
        items = list(items)
        if not items:
            return []
        if size is None:
            size = -(-len(items) // (2 * self.workers))
        batches = [items[a:a + size] for a in range(0, len(items), size)]
        out = []
        for part, batch in zip(self.map(fn, batches), batches):
            if len(part) != len(batch):
                raise ValueError(f"a batch function returned {len(part)} results for "
                                 f"{len(batch)} items")
            out.extend(part)
        return out

    def close(self) -> None:
        """Release the workers (idempotent)."""

    def __enter__(self) -> "Backend":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(workers={self.workers})"


class SerialBackend(Backend):
    """Evaluate in the calling process, one item after the other.

    Examples
    --------
    >>> SerialBackend().map(abs, [-1, 2, -3])
    [1, 2, 3]
    """

    kind = "serial"

    @property
    def workers(self) -> int:
        return 1

    def map(self, fn, items):
        return [fn(x) for x in items]

    def map_batches(self, fn, items, size=None):
        items = list(items)
        if size is None:                  # one batch: nothing runs in parallel here
            return list(fn(items)) if items else []
        return super().map_batches(fn, items, size)


def _warm_worker() -> None:
    """Pool initializer: load the compiled simulation kernels from numba's cache."""
    from .simulate.simulator import warm_up

    warm_up()


#: Thread counts for the workers' math libraries.  Each worker evaluates one
#: candidate on one core; OpenBLAS's own threads on the small eigenvalue
#: problems of the stability checks would only compete with the other workers.
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                   "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
_ENV_LOCK = threading.Lock()


@contextlib.contextmanager
def _without_main():
    """Hide ``__main__``'s file and spec while workers start, so that the spawned
    children do not re-import (and re-run) the parent's script (module docstring)."""
    import sys

    main = sys.modules.get("__main__")
    saved = {k: getattr(main, k) for k in ("__file__", "__spec__") if hasattr(main, k)}
    try:
        for k in saved:
            if k == "__spec__":
                main.__spec__ = None
            else:
                delattr(main, k)
        yield
    finally:
        for k, v in saved.items():
            setattr(main, k, v)


@contextlib.contextmanager
def _single_threaded_environment():
    """Set :data:`SINGLE_THREADED` in ``os.environ`` while worker processes start."""
    with _ENV_LOCK:
        saved = {k: os.environ.get(k) for k in SINGLE_THREADED}
        os.environ.update(SINGLE_THREADED)
        try:
            yield
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


#: The local pool's start method: a fork server where the platform has one.
DEFAULT_CONTEXT = ("forkserver" if "forkserver" in multiprocessing.get_all_start_methods()
                   else "spawn")


def _context(name: str):
    """The multiprocessing context ``name``; a fork server preloads the kernels."""
    ctx = multiprocessing.get_context(name)
    if name == "forkserver":
        # read when the server starts (the first pool of the process); later calls
        # leave the running server as it is
        ctx.set_forkserver_preload(["robustdesign._pool_start"])
        _stop_server_at_exit()
    return ctx


@functools.cache
def _stop_server_at_exit() -> None:
    """Stop the fork server at exit and wait for it (registered once per process).

    The workers are the server's children, not this process's: waiting for
    the server is what makes their CPU time count among this process's
    children (``resource.getrusage``, ``time``), as a spawned worker's does.
    """
    import atexit
    from multiprocessing import forkserver

    def stop():
        with contextlib.suppress(OSError, AttributeError, ChildProcessError):
            forkserver._forkserver._stop()

    atexit.register(stop)


def _check_picklable(fn) -> None:
    """Raise a TypeError naming ``fn`` if it cannot be sent to a worker process.

    The pool would fail in its feeder thread instead, item by item, and can
    hang when several fail at once.
    """
    from multiprocessing.reduction import ForkingPickler

    try:
        ForkingPickler.dumps(fn)
    except Exception as exc:
        raise TypeError(f"{fn!r} cannot be sent to the pool's worker processes ({exc}); "
                        "map a module-level function or an instance of a module-level "
                        "class") from None


class ProcessBackend(Backend):
    """A pool of worker processes on this machine, kept alive between calls.

    Parameters
    ----------
    workers : int, optional
        Number of processes (default: the number of cores).
    context : str, optional
        Multiprocessing start method, ``"forkserver"`` (the default where the
        platform has it) or ``"spawn"`` (the default elsewhere); ``"fork"`` is
        refused (see the module docstring).
    import_main : bool
        Let the workers import the parent's ``__main__`` (needed only to map a
        function defined in a script; the script then needs an
        ``if __name__ == "__main__":`` guard).  Default False.

    Examples
    --------
    >>> with ProcessBackend(workers=2) as pool:
    ...     pool.map(abs, [-1, 2, -3])
    [1, 2, 3]
    """

    kind = "local"

    def __init__(self, workers: int | None = None, context: str | None = None,
                 import_main: bool = False):
        n = (os.cpu_count() or 1) if workers is None else workers
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
        if context is None:
            context = DEFAULT_CONTEXT
        if context not in ("spawn", "forkserver"):
            raise ValueError(f"context must be 'spawn' or 'forkserver', got {context!r} "
                             "(forking a process with running threads can deadlock)")
        self._n = n
        hide = contextlib.nullcontext() if import_main else _without_main()
        with _single_threaded_environment(), hide:
            self._pool = ProcessPoolExecutor(max_workers=n, mp_context=_context(context),
                                             initializer=_warm_worker)
            # the pool spawns workers on demand: n tasks submitted at once start all n
            # now, while the environment asks for single-threaded BLAS
            for fut in [self._pool.submit(os.getpid) for _ in range(n)]:
                fut.result()

    @property
    def workers(self) -> int:
        return self._n

    def map(self, fn, items):
        if self._pool is None:
            raise RuntimeError("the process pool is closed")
        _check_picklable(fn)
        return list(self._pool.map(fn, list(items), chunksize=1))

    def imap(self, fn, items):
        """``fn(x)`` for each item, yielded in input order as soon as each is done.

        Examples
        --------
        >>> with ProcessBackend(workers=2) as pool:
        ...     list(pool.imap(abs, [-1, 2, -3]))
        [1, 2, 3]
        """
        if self._pool is None:
            raise RuntimeError("the process pool is closed")
        _check_picklable(fn)
        yield from self._pool.map(fn, list(items), chunksize=1)

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskBackend(Backend):
    """Evaluate on a Dask distributed cluster.

    Parameters
    ----------
    address : str or distributed.Client or distributed.LocalCluster, optional
        A scheduler address (``"tcp://host:8786"``), a client, or a cluster.
        None starts a ``LocalCluster`` of ``workers`` single-threaded worker
        processes, closed again by :meth:`close`.
    workers : int, optional
        Worker count of that local cluster (default: the number of cores).

    Examples
    --------
    >>> from distributed import LocalCluster
    >>> with LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
    ...                   dashboard_address=":0") as cluster:
    ...     with DaskBackend(cluster) as dask:
    ...         dask.map(abs, [-1, 2, -3])
    [1, 2, 3]
    """

    kind = "dask"

    def __init__(self, address: Any = None, workers: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("the Dask backend needs the 'distributed' package: "
                              "pip install robustdesign[dask]") from None
        self._own: list = []
        if address is None:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                   threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            self._own.append(cluster)
            address = cluster
        if isinstance(address, Client):
            self.client = address
        else:
            self.client = Client(address)
            self._own.insert(0, self.client)

    @property
    def workers(self) -> int:
        info = self.client.scheduler_info()["workers"]
        return sum(w.get("nthreads", 1) for w in info.values()) or 1

    def map(self, fn, items):
        items = list(items)
        futures = self.client.map(fn, items, pure=False)
        return self.client.gather(futures)

    def close(self):
        while self._own:
            self._own.pop(0).close()


def get_backend(backend: str | Backend = "local", workers: int | None = None,
                address: Any = None) -> Backend:
    """A backend by name: ``"serial"``, ``"local"`` (process pool) or ``"dask"``.

    A :class:`Backend` instance is returned as it is.

    Examples
    --------
    >>> get_backend("serial").map(len, ["ab", "c"])
    [2, 1]
    """
    if isinstance(backend, Backend):
        return backend
    if backend == "serial":
        return SerialBackend()
    if backend == "local":
        return ProcessBackend(workers)
    if backend == "dask":
        return DaskBackend(address, workers)
    raise ValueError(f"unknown backend {backend!r}: use 'serial', 'local' or 'dask'")



def beside(threads: int, fn: Callable, *args):
    """``fn(*args)`` on a thread of its own when ``threads > 1``, else now; its future.

    For work that waits mostly outside the interpreter (worker processes,
    numpy's linear algebra) while the caller goes on with something else.

    Examples
    --------
    >>> beside(2, sum, [1, 2, 3]).result(), beside(1, max, [4, 5]).result()
    (6, 5)
    """
    from concurrent.futures import Future, ThreadPoolExecutor

    if threads > 1:
        pool = ThreadPoolExecutor(1, thread_name_prefix="robustdesign-side")
        future = pool.submit(fn, *args)
        pool.shutdown(wait=False)
        return future
    future = Future()
    future.set_result(fn(*args))
    return future


def side_process(warm: Callable | None = None) -> ProcessPoolExecutor:
    """One worker process, started now without waiting for it; its executor.

    For work a process can take off the caller's core (drawing figures while
    the caller draws others).  The worker starts as the pool's do (from the
    fork server, or spawned, without the parent's ``__main__``) and runs
    ``warm()`` first if given, so that its imports overlap the caller's work.
    Shut it down when done.
    """
    with _single_threaded_environment(), _without_main():
        pool = ProcessPoolExecutor(max_workers=1, mp_context=_context(DEFAULT_CONTEXT))
        pool.submit(warm if warm is not None else os.getpid)
    return pool
