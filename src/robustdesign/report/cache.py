"""The report's costly results kept between runs: box analyses and margins of each design.

A box analysis (:func:`robustdesign.evaluation.boxcheck.check_box`) is a
function of the controller, the definition, the box, the settings, the
design's name and the code and libraries that compute it; a design's margins
over the family (:func:`robustdesign.analysis.margins.margins`) of the
controller, the definition and the code.  A file here is named by a digest
of all of them (:func:`key`): the controller's matrices and
sample time as stored bits, the definition as parsed (``repr`` of the
:class:`~robustdesign.benchmark.Benchmark`: every number, the model sets and
the boxes), the :class:`~robustdesign.evaluation.boxcheck.BoxSettings`, the
package version, a digest of the package's analysis sources (everything but
the report's page, the plots, the designs and the command line), the numpy
and scipy versions and the processor.  A changed input gives another name,
so a stale file is never read; a file is read back only when its header and
its payload's digest match, otherwise it is reported (one line) and
recomputed.

The folder is ``$ROBUSTDESIGN_REPORT_CACHE`` when set (empty: no cache),
else ``$XDG_CACHE_HOME/robustdesign/report``, else
``~/.cache/robustdesign/report``; never the repository.  Files are pickles
of the results, written by this package into the user's own folder (a file someone else can write there is
as trusted as the user's own code).
"""
from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from dataclasses import astuple, is_dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["folder", "key", "BoxCache"]

#: Changes whenever the layout of a file changes.
FORMAT = b"robustdesign box analysis 1\n"

#: Parts of the package that do not change a box analysis' numbers.
_NOT_ANALYSIS = ("report", "plotting", "design", "cli")


def folder() -> Path | None:
    """The cache folder (module docstring), or None when disabled.

    Examples
    --------
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {"ROBUSTDESIGN_REPORT_CACHE": ""}):
    ...     folder() is None
    True
    >>> with mock.patch.dict(os.environ, {"ROBUSTDESIGN_REPORT_CACHE": "/tmp/c"}):
    ...     str(folder())
    '/tmp/c'
    >>> env = {k: v for k, v in os.environ.items() if k != "ROBUSTDESIGN_REPORT_CACHE"}
    >>> with mock.patch.dict(os.environ, dict(env, XDG_CACHE_HOME="/tmp/x"), clear=True):
    ...     str(folder())
    '/tmp/x/robustdesign/report'
    """
    env = os.environ.get("ROBUSTDESIGN_REPORT_CACHE")
    if env is not None:
        return Path(env) if env else None
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "robustdesign" / "report"


@lru_cache(maxsize=1)
def _code_digest() -> bytes:
    """Digest of the package's version, analysis sources, numpy, scipy and processor."""
    from importlib import metadata

    import scipy

    from ..simulate import mapstore

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    try:
        h.update(metadata.version("robustdesign").encode())
    except metadata.PackageNotFoundError:
        h.update(b"unknown version")
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel.split("/")[0] in _NOT_ANALYSIS:
            continue
        h.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(f"numpy {np.__version__} scipy {scipy.__version__}".encode())
    h.update(mapstore.processor())
    return h.digest()


def _array_bytes(a) -> bytes:
    a = np.ascontiguousarray(a, dtype=float)
    return repr(a.shape).encode() + a.tobytes()


def key(ctrl, bench, *parts) -> str:
    """The digest naming one result of ``ctrl`` on ``bench`` (module docstring): 64 hex digits.

    ``ctrl`` None: a result of the definition alone.  ``parts`` are whatever
    else the result depends on (for a box analysis:
    the box, the set, the settings and the design's name), by their ``repr``.

    Examples
    --------
    >>> from robustdesign import load_benchmark, reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> from robustdesign.evaluation.boxcheck import BoxSettings
    >>> b = load_benchmark()
    >>> box = UncertaintyBox.from_benchmark(b, "M1")
    >>> k = key(reference_pid(b), b, box.parameters, "M1", BoxSettings(), "pid")
    >>> k == key(reference_pid(b), b, box.parameters, "M1", BoxSettings(samples=255), "pid")
    False
    >>> k == key(reference_pid(b), b, box.parameters, "M1", BoxSettings(), "pid")
    True
    """
    h = hashlib.sha256(FORMAT + _code_digest())
    if ctrl is not None:
        for m in (ctrl.A, ctrl.B, ctrl.C, ctrl.D):
            h.update(_array_bytes(m))
        h.update(repr((float(ctrl.dt), str(ctrl.name))).encode())
    h.update(repr(bench).encode())
    h.update(repr(tuple(astuple(p) if is_dataclass(p) and not isinstance(p, type) else p
                        for p in parts)).encode())
    return h.hexdigest()


class BoxCache:
    """Read and write the report's results in :func:`folder` (or ``root``), by :func:`key`.

    ``notice(text)`` receives one line for each file found unreadable (then
    recomputed).  :meth:`get` returns the stored result or None.
    """

    def __init__(self, root: str | Path | None = None,
                 notice: Callable[[str], None] | None = None):
        self.root = Path(root) if root is not None else folder()
        self.notice = notice

    def _path(self, k: str) -> Path:
        return self.root / f"{k}.pickle"

    def get(self, k: str):
        """The stored result of key ``k``, or None."""
        if self.root is None:
            return None
        path = self._path(k)
        try:
            blob = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError as exc:
            return self._bad(path, f"cannot be read ({exc.strerror or exc})")
        head = len(FORMAT) + 64
        digest = hashlib.sha256(blob[head:]).hexdigest().encode()
        if not blob.startswith(FORMAT) or blob[len(FORMAT):head] != digest:
            return self._bad(path, "damaged (its digest does not match)")
        try:
            stored_key, result = pickle.loads(blob[head:])
        except Exception as exc:  # a payload this version cannot rebuild
            return self._bad(path, f"cannot be loaded ({type(exc).__name__})")
        if stored_key != k:
            return self._bad(path, "holds another result")
        return result

    def put(self, k: str, result) -> None:
        """Store ``result`` under ``k`` (atomically; a folder that cannot be written is skipped)."""
        if self.root is None:
            return
        try:
            payload = pickle.dumps((k, result), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # a result holding what pickle cannot store
            if self.notice:
                self.notice(f"box analysis cache: a result cannot be stored "
                            f"({type(exc).__name__}: {exc}); it is not kept")
            return
        blob = FORMAT + hashlib.sha256(payload).hexdigest().encode() + payload
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=self.root, prefix=".tmp-")
            with os.fdopen(fd, "wb") as fh:
                fh.write(blob)
            os.replace(tmp, self._path(k))
        except OSError as exc:
            if self.notice:
                self.notice(f"box analysis cache: cannot write in {self.root} "
                            f"({exc.strerror or exc}); the analysis is not kept")

    def _bad(self, path: Path, why: str):
        if self.notice:
            self.notice(f"box analysis cache: {path} is {why}; recomputed")
        return None
