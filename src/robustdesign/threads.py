"""One BLAS thread while the package computes.

Every matrix the evaluator hands to BLAS is small (``expm`` of 11 x 11, the
eigenvalues of closed loops of order ~20); a multi-threaded OpenBLAS makes
these many times slower, most of all on a busy machine, where its threads
wait for cores (a single 11 x 11 ``expm`` was measured at 16 ms instead of
50 us).  The simulator runs its own threads, so BLAS gets one each:
:func:`one_blas_thread` limits every loaded BLAS library to one thread for
the duration of a ``with`` block (threadpoolctl), and restores it after, so
that Python API users get the speed without setting ``OPENBLAS_NUM_THREADS``.

Only the libraries already loaded are limited (an evaluation whose segment
maps are stored never loads scipy's); a block entered after a module import
looks again, so that a BLAS loaded inside an outer block (scipy's, for a map
computed there) is limited by the inner one until the outermost block ends.
"""
from __future__ import annotations

import contextlib
import sys
import threading

__all__ = ["one_blas_thread"]

_CONTROLLER = None      # (threadpoolctl.ThreadpoolController, len(sys.modules) when made)
_LOCK = threading.Lock()
_DEPTH = 0
_LIMITERS: list = []


def _controller(fresh: bool = False):
    """The libraries' controller; None when nothing was imported since the last one
    and ``fresh`` is asked (no new library can have been loaded)."""
    global _CONTROLLER
    known = len(sys.modules)
    if _CONTROLLER is not None and _CONTROLLER[1] == known:
        return None if fresh else _CONTROLLER[0]
    import numpy  # noqa: F401  (load numpy's BLAS before the libraries are inspected)
    from threadpoolctl import ThreadpoolController

    _CONTROLLER = (ThreadpoolController(), len(sys.modules))
    return _CONTROLLER[0]


@contextlib.contextmanager
def one_blas_thread():
    """Limit BLAS to one thread inside the block; blocks may nest and run in several
    threads at once (the limit holds until the last of them ends).

    Examples
    --------
    >>> import numpy as np
    >>> with one_blas_thread():
    ...     float(np.linalg.eigvals(np.diag([1.0, 2.0])).max())
    2.0
    """
    global _DEPTH
    with _LOCK:
        ctl = _controller() if _DEPTH == 0 else _controller(fresh=True)
        if ctl is not None:
            _LIMITERS.append(ctl.limit(limits=1, user_api="blas"))
        _DEPTH += 1
    try:
        yield
    finally:
        with _LOCK:
            _DEPTH -= 1
            if _DEPTH == 0:
                while _LIMITERS:       # the last first: each restores what it found
                    _LIMITERS.pop().restore_original_limits()
