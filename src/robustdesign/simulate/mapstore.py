"""The segment maps of the definition's models kept on disk between processes.

Computing a model's exact sampled maps (:mod:`.segments`) takes well under a
millisecond, but it needs ``scipy.linalg.expm``, and importing
``scipy.linalg`` costs a command-line evaluation about 0.15 s of CPU, more
than its 25 simulations.  (The JIT kernel's first call imports it anyway;
the kernel compiled ahead of time, :mod:`.aot`, does not.)  So the maps of
the models a :class:`~robustdesign.simulate.Simulator` builds from the
definition are written once, as the bytes computed, and later processes
read them back: the same numbers bit for bit, without scipy.

A file is named by its inputs (the sample time and the block matrices whose
exponential gives the maps) and starts with a digest of everything else the
bits depend on (this package's source of the maps, the numpy and scipy
versions, the processor); a file whose digest does not match is ignored and
rewritten.  The folder (also that of the :mod:`.aot` kernel) is
``$ROBUSTDESIGN_CACHE_DIR`` when set (empty: keep nothing), else the
``__pycache__`` folder beside this module (where numba keeps its compiled
kernels), else ``~/.cache/robustdesign`` when the package folder is
read-only.  Nothing here is needed for correctness: a file that cannot be
read or written is recomputed.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import platform
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["folder", "load", "save", "processor", "version_file"]

#: Changes whenever the layout of a file changes.
FORMAT = b"robustdesign segment maps 1\n"


def folder() -> Path | None:
    """The folder of the stored maps (module docstring), or None when disabled.

    Examples
    --------
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {"ROBUSTDESIGN_CACHE_DIR": ""}):
    ...     folder() is None
    True
    >>> with mock.patch.dict(os.environ, {"ROBUSTDESIGN_CACHE_DIR": "/tmp/maps"}):
    ...     str(folder())
    '/tmp/maps'
    """
    env = os.environ.get("ROBUSTDESIGN_CACHE_DIR")
    if env is not None:
        return Path(env) if env else None
    here = Path(__file__).parent
    if os.access(here, os.W_OK):
        return here / "__pycache__"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "robustdesign"


def load(inputs: bytes, sources: tuple[Path, ...], shape: tuple[int, ...]) -> np.ndarray | None:
    """The stored float64 array of ``shape`` for ``inputs`` (a new array), or None.

    ``sources`` are the files of the code that computes the array (their
    bytes are part of the digest).

    Examples
    --------
    >>> from unittest import mock
    >>> a = np.arange(6.0).reshape(2, 3) / 7
    >>> with tempfile.TemporaryDirectory() as d, mock.patch.dict(
    ...         os.environ, {"ROBUSTDESIGN_CACHE_DIR": d}):
    ...     before = load(b"x", (), a.shape)
    ...     save(b"x", (), a)
    ...     after, other = load(b"x", (), a.shape), load(b"y", (), a.shape)
    >>> before is None, after.tobytes() == a.tobytes(), other is None
    (True, True, True)
    """
    path = _path(inputs)
    if path is None:
        return None
    size = 8 * int(np.prod(shape))
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if len(data) != 32 + size or data[:32] != _digest(inputs, sources):
        return None
    return np.frombuffer(data, dtype="<f8", offset=32).reshape(shape).astype(float)


def save(inputs: bytes, sources: tuple[Path, ...], array: np.ndarray) -> None:
    """Store ``array`` (float64) for ``inputs``; silently nothing if the folder is unwritable.

    The file is written under a temporary name and renamed, so that a
    process reading it meanwhile sees the old file or the new one, never half.
    """
    path = _path(inputs)
    if path is None:
        return
    data = _digest(inputs, sources) + np.ascontiguousarray(array, dtype="<f8").tobytes()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:
        pass


def _path(inputs: bytes) -> Path | None:
    where = folder()
    if where is None:
        return None
    return where / f"segment_maps-{hashlib.sha256(inputs).hexdigest()[:32]}.bin"


def _digest(inputs: bytes, sources: tuple[Path, ...]) -> bytes:
    return hashlib.sha256(_environment(sources) + inputs).digest()


@lru_cache(maxsize=8)
def _environment(sources: tuple[Path, ...]) -> bytes:
    """What the stored bits depend on besides the inputs: code, libraries, processor."""
    parts = [FORMAT, np.__version__.encode(), version_file("scipy", "version.py"),
             processor()]
    parts += [hashlib.sha256(Path(s).read_bytes()).digest() for s in sources]
    return b"\n".join(parts)


@lru_cache(maxsize=None)
def version_file(package: str, name: str) -> bytes:
    """The bytes of an installed package's version file, found without importing the
    package (importing scipy costs more than the maps); b"" if there is none.

    Examples
    --------
    >>> b"version" in version_file("scipy", "version.py"), version_file("no_such", "v.py")
    (True, b'')
    """
    spec = importlib.util.find_spec(package)
    for where in (spec.submodule_search_locations or []) if spec else []:
        path = Path(where) / name
        if path.is_file():
            return path.read_bytes()
    return b""


@lru_cache(maxsize=1)
def processor() -> bytes:
    """The machine, and the processor's model and feature flags where Linux tells them
    (BLAS kernels and compiled code depend on them).

    Examples
    --------
    >>> processor().startswith(platform.machine().encode())
    True
    """
    try:
        with open("/proc/cpuinfo", "rb") as f:
            lines = f.read().split(b"\n\n")[0].splitlines()
    except OSError:
        lines = []
    return b"\n".join([platform.machine().encode()]
                      + [x for x in lines if x.startswith((b"model name", b"flags"))])
