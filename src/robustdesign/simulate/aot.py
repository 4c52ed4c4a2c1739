"""The batch kernel compiled ahead of time, so that an evaluation need not start numba.

A command-line evaluation of a linear controller pair spends most of its
time not simulating but starting numba: importing it (~0.2 s here) and, at
the first call of a cached kernel, building numba's typing and lowering
registries (~0.2 s, and they import ``scipy.linalg``, ~0.15 s more), against
~0.1 s of CPU for the 25 simulations themselves.  The same Python function,
:func:`._kernel.simulate_batch` with the callees it inlines, compiled once by
numba's ahead-of-time compiler (:mod:`numba.pycc`) into an extension
module, loads in a millisecond without numba and computes the same numbers
bit for bit (``tests/test_fast_start.py``): same numba, same source, same options
(``fastmath`` off, numpy's error model, the GIL released so that the
simulator's threads run in parallel) and the same processor target as the
JIT kernel.

``python -m robustdesign.simulate.aot`` builds it (``make setup`` does, in
about 15 s) into :func:`~robustdesign.simulate.mapstore.folder`.  Its name
carries a digest of everything its code depends on (the kernel's and this
module's source, the numba and numpy versions, the processor), so a stale
module is never loaded: without a module for the current digest (or with
``ROBUSTDESIGN_AOT=0``) the simulator calls the JIT kernel, as before.
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import sys
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np

from . import mapstore

__all__ = ["SIGNATURE", "build", "load", "module_name"]

#: Arguments of ``_kernel.simulate_batch`` as (dtype, ndim); every array C-contiguous
#: (what the simulator passes; numba's JIT types it ``array(..., C)`` the same way).
SIGNATURE = (("f8", 2), ("f8", 5), ("f8", 2), ("b1", 0), ("f8", 1), ("i8", 1), ("i8", 1),
             ("i8", 1), ("i8", 1), ("f8", 1), ("i8", 1), ("f8", 1), ("f8", 1), ("f8", 1),
             ("f8", 0), ("f8", 0), ("i8", 0), ("f8", 0), ("f8", 0), ("f8", 2), ("f8", 2),
             ("i8", 1))
_DTYPES = {"f8": np.dtype(np.float64), "i8": np.dtype(np.int64)}


def module_name() -> str:
    """The extension module's name for the current kernel, libraries and processor.

    Examples
    --------
    >>> module_name().startswith("_kernel_aot_"), len(module_name())
    (True, 36)
    """
    return "_kernel_aot_" + _digest()[:24]


def load() -> Callable | None:
    """The compiled ``simulate_batch`` (its arguments checked), or None if not built.

    Examples
    --------
    >>> fn = load()
    >>> fn is None or callable(fn)
    True
    """
    if os.environ.get("ROBUSTDESIGN_AOT", "1") == "0":
        return None
    where = mapstore.folder()
    if where is None:
        return None
    path = where / (module_name() + importlib.machinery.EXTENSION_SUFFIXES[0])
    if not path.is_file():
        return None
    name = f"{__package__}.{module_name()}"
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[name] = module
    return _checked(module.simulate_batch)


def build(folder: Path | None = None) -> Path:
    """Compile the kernel into ``folder`` (default :func:`mapstore.folder`); its path.

    Older builds in the folder are removed.  Needs numba, setuptools and a C
    compiler (numba.pycc links the module).
    """
    import warnings

    folder = Path(folder or mapstore.folder())
    folder.mkdir(parents=True, exist_ok=True)
    name = module_name()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # pycc's pending-deprecation notice
        from numba.pycc import CC, compiler

    from . import _kernel

    options = _kernel._OPTS
    if options["fastmath"] or not options["nogil"] or options["error_model"] != "numpy":
        raise RuntimeError(f"the JIT kernel's options changed ({options}): make build() "
                           "compile with the same ones")

    class Flags(compiler.Flags):                 # the JIT kernel's options (_kernel._OPTS)
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.release_gil = True
            self.error_model = "numpy"

    cc = CC(name)
    cc.output_dir = str(folder)
    cc.target_cpu = "host"                       # as the JIT compiles
    cc.export("simulate_batch", _numba_signature())(_kernel.simulate_batch.py_func)
    plain, compiler.Flags = compiler.Flags, Flags
    try:
        cc.compile()
    finally:
        compiler.Flags = plain
    out = folder / (name + importlib.machinery.EXTENSION_SUFFIXES[0])
    for old in folder.glob("_kernel_aot_*"):
        if old != out:
            old.unlink(missing_ok=True)
    return out


def _numba_signature() -> str:
    def one(dtype: str, ndim: int) -> str:
        return dtype if ndim == 0 else f"{dtype}[{', '.join([':'] * (ndim - 1) + ['::1'])}]"

    return f"void({', '.join(one(*a) for a in SIGNATURE)})"


def _checked(fn: Callable) -> Callable:
    """``fn`` behind a check of its arrays: a compiled module trusts its caller, so an
    array of the wrong type or layout is refused here rather than misread."""
    arrays = [(i, _DTYPES[d], n) for i, (d, n) in enumerate(SIGNATURE) if n > 0]

    def simulate_batch(*args):
        for i, dtype, ndim in arrays:
            a = args[i]
            if not (isinstance(a, np.ndarray) and a.dtype == dtype and a.ndim == ndim
                    and a.flags.c_contiguous and a.flags.aligned):
                raise TypeError(f"simulate_batch: argument {i} must be a C-contiguous "
                                f"{dtype} array of {ndim} dimensions")
        return fn(*args)

    return simulate_batch


@lru_cache(maxsize=1)
def _digest() -> str:
    """What the compiled code depends on: sources, numba and numpy, processor."""
    here = Path(__file__).parent
    parts = [(here / "_kernel.py").read_bytes(), Path(__file__).read_bytes(),
             mapstore.version_file("numba", "_version.py"), np.__version__.encode(),
             sys.implementation.cache_tag.encode(), mapstore.processor()]
    return hashlib.sha256(b"\0".join(parts)).hexdigest()


if __name__ == "__main__":      # python -m robustdesign.simulate.aot
    if load() is None or "--force" in sys.argv[1:]:
        print(f"robustdesign: compiling the simulation kernel ahead of time -> {build()}")
