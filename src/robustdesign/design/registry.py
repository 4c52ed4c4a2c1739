"""The registry of design methods: name -> :class:`~robustdesign.design.method.Method`.

Adding a method: write its module (a spec dataclass, an entry point that
returns a :class:`~robustdesign.design.result.DesignResult` subclass with
``bound`` and ``verify``, ``METHOD = Method(...)``) and add it to
:data:`MODULES` below.  ``tests/test_design_contract.py`` then runs it.
"""
from __future__ import annotations

import importlib
import time
from pathlib import Path
from typing import Callable

from .method import TARGETS, Method
from .result import DesignResult

__all__ = ["MODULES", "METHODS", "get", "names", "design_pair", "load_specs", "save_pair"]

#: The modules that register a method (each defines ``METHOD``), in display order.
MODULES = (
    "robustdesign.design.hinf",
    "robustdesign.design.loopshape",
    "robustdesign.design.qft.design",
    "robustdesign.design.sliding",
    "robustdesign.design.lmi.design",
    "robustdesign.design.tune",
    "robustdesign.design.mu",
)

METHODS: dict[str, Method] = {}
for _module in MODULES:
    _m = importlib.import_module(_module).METHOD
    METHODS[_m.name] = _m


def names() -> list[str]:
    """The registered methods' names.

    Examples
    --------
    >>> names()
    ['hinf', 'loopshape', 'qft', 'sliding', 'lmi', 'tuned', 'mu']
    """
    return list(METHODS)


def get(name: str) -> Method:
    """The registered method ``name`` (a clear error naming the known ones).

    Examples
    --------
    >>> get("mixsyn")
    Traceback (most recent call last):
    ...
    KeyError: "no design method 'mixsyn'; registered: hinf, loopshape, qft, sliding, lmi, tuned, mu"
    """
    if name not in METHODS:
        raise KeyError(f"no design method {name!r}; registered: {', '.join(METHODS)}")
    return METHODS[name]


def load_specs(method: Method, path) -> dict:
    """The ``SPECS`` dict of a Python spec file, checked against ``method.spec_type``.

    The file defines ``SPECS = {"C1": spec, "C2": spec}`` (either may be
    missing: the default is used).  A Python file rather than a table,
    because a spec holds weights that are transfer functions.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "spec.py"
    >>> _ = f.write_text("SPECS = {'C1': 3}")
    >>> load_specs(get("hinf"), f)
    Traceback (most recent call last):
    ...
    ValueError: spec.py: SPECS['C1'] must be a HinfDesign, got int
    """
    import runpy

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such spec file")
    try:
        ns = runpy.run_path(str(path))
    except Exception as exc:  # the user's file: name it, whatever it raised
        raise ValueError(f"{path}: the spec file failed ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())})") from exc
    specs = ns.get("SPECS")
    if not isinstance(specs, dict) or not set(specs) <= set(TARGETS) or not specs:
        raise ValueError(f"{path.name}: the file must define SPECS = {{'C1': spec, 'C2': spec}}")
    for key, spec in specs.items():
        if not isinstance(spec, method.spec_type):
            raise ValueError(f"{path.name}: SPECS[{key!r}] must be a "
                             f"{method.spec_type.__name__}, got {type(spec).__name__}")
        if spec.target != key:
            raise ValueError(f"{path.name}: SPECS[{key!r}] has target {spec.target!r}")
    return {**method.defaults(), **specs}


def design_pair(name: str, specs: dict | None = None, bench=None, family=None,
                progress: Callable[[str], None] | None = None) -> dict[str, DesignResult]:
    """Design C1, then C2 (with C1 as its partner), as the shipped designs were made.

    Parameters
    ----------
    name : str
        A registered method.
    specs : dict, optional
        ``{"C1": spec, "C2": spec}`` (default: the method's defaults).
    bench : Benchmark, optional
    family : PlantFamily, optional
        Default: every model of the benchmark at every gear slope.
    progress : callable, optional
        Receives one line of text per step.

    Returns
    -------
    dict
        ``{"C1": DesignResult, "C2": DesignResult}``.
    """
    from ..analysis.family import PlantFamily
    from ..benchmark import load_benchmark

    method = get(name)
    bench = bench if bench is not None else load_benchmark()
    family = family if family is not None else PlantFamily.from_benchmark(bench)
    specs = specs if specs is not None else method.defaults()
    say = progress or (lambda text: None)
    out: dict[str, DesignResult] = {}
    for key in TARGETS:
        t0 = time.perf_counter()
        say(f"{name} {key}: designing")
        out[key] = method.design(family, specs[key], partner=out.get("C1"), bench=bench,
                                 progress=progress)
        say(f"{name} {key}: order {out[key].controller.order}, {out[key].bound} "
            f"({time.perf_counter() - t0:.1f} s)")
    return out


def save_pair(name: str, results: dict[str, DesignResult], folder) -> list[Path]:
    """Write ``folder/name_{C1,C2}.json``; the paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for key, res in results.items():
        paths.append(folder / f"{name}_{key}.json")
        res.save(paths[-1])
    return paths
