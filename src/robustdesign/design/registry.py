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
from .result import DesignError, DesignResult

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
    "robustdesign.design.tune.polished",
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
    ['hinf', 'loopshape', 'qft', 'sliding', 'lmi', 'tuned', 'mu', 'polished']
    """
    return list(METHODS)


def get(name: str) -> Method:
    """The registered method ``name`` (a clear error naming the known ones).

    Examples
    --------
    >>> get("mixsyn")
    Traceback (most recent call last):
    ...
    KeyError: "no design method 'mixsyn'; registered: hinf, loopshape, qft, sliding, lmi, tuned, mu, polished"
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
            types = method.spec_type if isinstance(method.spec_type, tuple) else \
                (method.spec_type,)
            raise ValueError(f"{path.name}: SPECS[{key!r}] must be a "
                             f"{' or '.join(k.__name__ for k in types)}, "
                             f"got {type(spec).__name__}")
        if spec.target != key:
            raise ValueError(f"{path.name}: SPECS[{key!r}] has target {spec.target!r}")
    return {**method.defaults(), **specs}


def spec_members(spec) -> list[tuple[str, str, tuple]]:
    """The family members and models a spec names: ``(field, kind, names)``.

    Fields called ``member`` (one member's name) and ``models`` (model
    names), also inside nested specs (an LMI spec's ``start``).

    Examples
    --------
    >>> [(f, k) for f, k, _ in spec_members(get("lmi").defaults()["C1"])]
    [('start.member', 'member'), ('models', 'model')]
    """
    import dataclasses

    out = []
    if not dataclasses.is_dataclass(spec):
        return out
    for f in dataclasses.fields(spec):
        v = getattr(spec, f.name)
        if f.name == "member" and isinstance(v, str) and v:
            out.append((f.name, "member", (v,)))
        elif f.name == "models" and isinstance(v, tuple) and all(isinstance(x, str) for x in v):
            out.append((f.name, "model", v))
        elif dataclasses.is_dataclass(v) and not isinstance(v, type):
            out += [(f"{f.name}.{g}", k, n) for g, k, n in spec_members(v)]
    return out


def check_spec(name: str, key: str, spec, family) -> None:
    """Refuse a spec that names a member or model ``family`` lacks, listing the valid ones.

    Raises
    ------
    DesignError
    """
    members, models = set(family.names), family.models
    for field, kind, names in spec_members(spec):
        valid = members if kind == "member" else set(models)
        missing = [n for n in names if n not in valid]
        if missing:
            listed = sorted(valid) if kind == "member" else models
            shown = ", ".join(map(repr, listed[:12])) + (f", ... ({len(listed)} in all)"
                                                          if len(listed) > 12 else "")
            raise DesignError(f"{name} {key}: spec field {field!r} names {kind} "
                              f"{missing[0]!r}, which the family lacks; its {kind}s: {shown}")


def design_pair(name: str, specs: dict | None = None, bench=None, family=None,
                progress: Callable[[str], None] | None = None,
                verify: bool = True) -> dict[str, DesignResult]:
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
    verify : bool
        Check each design's promise on ``family`` (``result.verify``) and
        raise when it fails, so that no design its own check rejects is
        returned.

    Returns
    -------
    dict
        ``{"C1": DesignResult, "C2": DesignResult}``.

    Raises
    ------
    DesignError
        A spec naming a member or model the family lacks (before any
        design, the valid names listed), a design that fails, or with
        ``verify`` a design whose verification fails (the failed checks named).
    """
    from ..analysis.family import PlantFamily
    from ..benchmark import load_benchmark

    method = get(name)
    bench = bench if bench is not None else load_benchmark()
    family = family if family is not None else PlantFamily.from_benchmark(bench)
    specs = specs if specs is not None else method.defaults()
    own = any(m.set == "own" for m in family)       # members of the user's plant
    if own and method.benchmark_only and not all(isinstance(s, method.own_specs)
                                                 for s in specs.values()):
        others = [n for n in names() if not get(n).benchmark_only]
        raise DesignError(f"{name}: {method.benchmark_only}; for a plant of your own use one "
                          f"of {', '.join(others)}")
    for key in TARGETS:
        check_spec(name, key, specs[key], family)
    say = progress or (lambda text: None)
    out: dict[str, DesignResult] = {}
    for key in TARGETS:
        t0 = time.perf_counter()
        say(f"{name} {key}: designing")
        try:
            out[key] = method.design(family, specs[key], partner=out.get("C1"), bench=bench,
                                     progress=progress)
        except KeyError as exc:          # a member the method itself looks up
            raise DesignError(f"{name} {key}: {exc.args[0] if exc.args else exc}") from exc
        except (DesignError, KeyboardInterrupt):
            raise
        except Exception as exc:
            if not own:
                raise
            raise DesignError(f"{name} {key}: the method failed on this family "
                              f"({type(exc).__name__}: {exc}); its spec's defaults are made "
                              "for the benchmark's four-mass arm: give a spec for your "
                              "plant") from exc
        say(f"{name} {key}: order {out[key].controller.order}, {out[key].bound} "
            f"({time.perf_counter() - t0:.1f} s)")
        if verify:
            check = out[key].verify(family)
            if not check.ok:
                failed = check.failures
                raise DesignError(f"{name} {key}: the design fails its own verification "
                                  f"({len(failed)} check(s); {str(failed[0]).strip()}); "
                                  "no controller is returned")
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
