"""Imported by the local pool's fork server (:class:`~robustdesign.parallel.ProcessBackend`).

Importing it loads the simulation kernels from numba's cache, once, in the
server process; every worker forked from the server inherits them loaded,
so a pool starts in milliseconds instead of a second per worker.  Nothing
here starts a thread: the server must stay single-threaded to fork safely.
A failure here leaves the server running: each worker's initializer loads
the kernels again and reports the error where it can be seen.
"""
import contextlib

with contextlib.suppress(Exception):
    from .simulate.simulator import warm_up

    warm_up()
