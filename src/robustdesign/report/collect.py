"""Find the shipped designs, evaluate each pair and gather what the report shows.

A design is a pair of files ``<name>_C1.json`` and ``<name>_C2.json`` in the
designs folder (either alone serves as both); the reference PID is always
the first entry.  Everything the report draws or tabulates is computed here,
once, so that the figures and the HTML only format it.  A design that cannot
be read or evaluated (a malformed file, a wrong sample time) is kept as a
:class:`SkippedDesign` naming the file and the problem, and the rest of the
report is built; margins that cannot be computed (the zero controller has no
loop) are reported as such in the design's ``margin_error``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

from ..benchmark import Benchmark, load_benchmark
from ..controller import (REFERENCE_NAME, ControllerError, DiscreteController, load_controller,
                          reference_pid)
from ..analysis import MarginReport, PlantFamily, margins
from ..evaluation import Evaluation, Evaluator, set_cost

__all__ = ["DesignEntry", "SkippedDesign", "ReportData", "discover_designs", "collect", "load_published",
           "worst_margins", "design_figures"]

#: Quantities of the margin table: key of ``MarginReport.worst()`` -> (label, scale).
MARGIN_COLUMNS = {"gm_lower": ("GM lower [dB]", "db"), "gm_upper": ("GM upper [dB]", "db"),
                  "pm": ("PM [deg]", 1.0), "dm": ("DM [ms]", 1e3),
                  "disk_alpha": ("disk alpha [-]", 1.0), "ms": ("Ms [-]", 1.0),
                  "mt": ("Mt [-]", 1.0)}

_PAIR = re.compile(r"^(?P<name>.+)_(?P<which>C[12])\.(json|mat)$")


@dataclass(frozen=True, eq=False)
class DesignEntry:
    """One design of the report: its controllers, files and evaluation."""

    name: str
    c1: DiscreteController
    c2: DiscreteController
    files: dict[str, str]
    evaluation: Evaluation
    worst_model: str
    margins: MarginReport | None = None
    nominal_margins: MarginReport | None = None
    margin_error: str | None = None

    @property
    def orders(self) -> dict[str, int]:
        """Orders of C1 and C2."""
        return {"C1": self.c1.order, "C2": self.c2.order}


@dataclass(frozen=True)
class SkippedDesign:
    """A design the report could not evaluate: its files and the one-line reason."""

    name: str
    files: dict[str, str]
    error: str


@dataclass(frozen=True, eq=False)
class ReportData:
    """Everything the report shows, computed once."""

    bench: Benchmark
    designs: list[DesignEntry]
    published: dict
    frequency_hz: np.ndarray
    c2_response: dict[str, np.ndarray]
    family: PlantFamily
    design_figures: dict[str, list[Path]]
    skipped: tuple = ()
    designs_dir: str = ""

    def results(self) -> dict:
        """The ``results.json`` document: per design the ``evaluate --json`` shape."""
        return {
            "definition": self.bench.definition,
            "designs": {d.name: {"files": d.files, "orders": d.orders,
                                 "worst_model": d.worst_model,
                                 "margins": worst_margins(d.margins),
                                 **({"margin_error": d.margin_error} if d.margin_error
                                    else {}),
                                 "evaluation": d.evaluation.to_dict()}
                        for d in self.designs},
            "skipped": {s.name: {"files": s.files, "error": s.error} for s in self.skipped},
            "published": self.published,
        }


def discover_designs(folder: str | Path) -> list[tuple[str, dict[str, Path]]]:
    """Pairs ``<name>_C1`` / ``<name>_C2`` in ``folder``, sorted by name.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> for f in ("a_C1.json", "a_C2.json", "b_C2.json", "notes.txt"):
    ...     _ = (d / f).write_text("{}")
    >>> [(n, sorted(p)) for n, p in discover_designs(d)]
    [('a', ['C1', 'C2']), ('b', ['C2'])]
    """
    folder = Path(folder)
    found: dict[str, dict[str, Path]] = {}
    if folder.is_dir():
        for path in sorted(folder.iterdir()):
            m = _PAIR.match(path.name)
            if m:
                found.setdefault(m["name"], {})[m["which"]] = path
    return sorted(found.items())


def design_figures(designs_dir: str | Path, names) -> dict[str, list[Path]]:
    """PNG figures that design scripts wrote beside the controllers.

    ``designs/figures/<name>_*.png`` for each design ``name`` (e.g. the QFT
    script's templates and Nichols charts with their bounds); an SVG of the
    same stem, when there is one, is shown in its place.
    """
    folder = Path(designs_dir).parent / "figures"
    return {n: sorted(folder.glob(f"{n}_*.png")) for n in names
            if folder.is_dir() and any(folder.glob(f"{n}_*.png"))}


def load_published() -> dict:
    """The paper's Tables 2 and 3 for the four published solutions (data file)."""
    path = resources.files("robustdesign.report") / "data" / "published.toml"
    return tomllib.loads(path.read_text())


def worst_margins(report: MarginReport | None) -> dict | None:
    """Worst margins over the family in the report's units, with the members.

    ``{quantity label: {"value": float | None, "member": str}}``; gain
    margins in dB (None where there is none: 0 or infinite factor).
    """
    if report is None:
        return None
    worst, out = report.worst(), {}
    for key, (label, scale) in MARGIN_COLUMNS.items():
        value, member = worst[key]
        if scale == "db":
            value = 20 * np.log10(value) if 0 < value < np.inf else None
        else:
            value = value * scale
        out[label] = {"value": None if value is None or np.isnan(value) else float(value),
                      "member": member}
    return out


def _worst_model(ev: Evaluation, bench: Benchmark) -> str:
    """The C2 model (M1 or M2) whose own cost ``V_set`` is the highest."""
    scored = [(set_cost(m.metrics, bench) if m.metrics else np.inf, name)
              for name, m in ev.models.items() if name != "nom"]
    return max(scored)[1] if scored else "nom"


def collect(designs_dir: str | Path, bench: Benchmark | None = None,
            progress: Callable[[str, int, int], None] | None = None,
            cache=None, workers: int = 1) -> ReportData:
    """Evaluate the reference PID and every design found in ``designs_dir``.

    Parameters
    ----------
    designs_dir : path
        Folder of ``<name>_C1.json`` / ``<name>_C2.json`` files (it must
        exist; an empty one gives the reference PID alone).
    bench : Benchmark, optional
        The definition (default: the shipped one).
    progress : callable, optional
        ``progress(text, done, total)`` after each design's evaluation, then
        after each design's margins.
    cache : BoxCache, optional
        Keeps each C2's margins between runs (:mod:`.cache`).
    workers : int
        Processes computing the margins (the same numbers wherever they run).

    Each C2 gets its margins over the whole family (every model x every
    gear slope) and over Mnom's extreme gear slopes (for the Nichols charts).
    """
    if not Path(designs_dir).is_dir():
        raise FileNotFoundError(f"{designs_dir}: no such designs folder")
    bench = bench if bench is not None else load_benchmark()
    pid = reference_pid(bench)
    pairs: list[tuple[str, DiscreteController, DiscreteController, dict]] = [
        (REFERENCE_NAME, pid, pid, {"C1": "built-in", "C2": "built-in"})]
    skipped = []
    for name, paths in discover_designs(designs_dir):
        files = {k: str(p) for k, p in paths.items()}
        try:
            c1, c2 = _load_pair(name, paths, bench)
        except ControllerError as exc:
            skipped.append(SkippedDesign(name, files, str(exc)))
            continue
        pairs.append((name, c1, c2, files))
    evaluator = Evaluator(bench, keep_signals=True)
    evaluated = []
    for i, (name, c1, c2, files) in enumerate(pairs):
        try:
            ev = evaluator.evaluate(c1, c2)
        except ControllerError as exc:
            skipped.append(SkippedDesign(name, files, f"{files.get('C2', files.get('C1'))}: "
                                         f"{exc}"))
            continue
        evaluated.append((name, c1, c2, files, ev))
        if progress:
            progress(name, i + 1, len(pairs))
    found = _all_margins([e[2] for e in evaluated], [e[0] for e in evaluated], bench, cache,
                         workers, progress)
    family = _family(bench)
    entries = [DesignEntry(name, c1, c2, files, ev, _worst_model(ev, bench), *m)
               for (name, c1, c2, files, ev), m in zip(evaluated, found)]
    f = np.logspace(-1, np.log10(0.5 / bench.h), 600)
    response = {d.name: d.c2.freqresp(2 * np.pi * f) for d in entries}
    return ReportData(bench, entries, load_published(), f, response, family,
                      design_figures(designs_dir, [d.name for d in entries]), tuple(skipped),
                      str(designs_dir))


def _load_pair(name: str, paths: dict[str, Path], bench: Benchmark):
    """C1 and C2 of a design (one file serves as both), each file checked on its own,
    so that an error names the file it is in."""
    loaded = {}
    for which, path in paths.items():
        c = load_controller(path)
        try:
            c.check_sample_time(bench.h)
        except ControllerError as exc:
            raise ControllerError(f"{path}: {exc}") from None
        loaded[which] = c
    c1 = loaded.get("C1", loaded.get("C2"))
    c2 = loaded.get("C2", c1)
    return c1.with_name(f"{name} C1"), c2.with_name(f"{name} C2")


_FAMILIES: dict = {}


def _family(bench: Benchmark) -> PlantFamily:
    """The definition's family (every model x every gear slope), built once per process."""
    k = repr(bench)
    if k not in _FAMILIES:
        _FAMILIES.clear()
        _FAMILIES[k] = PlantFamily.from_benchmark(bench)
    return _FAMILIES[k]


class _MarginJob:
    """Picklable task: a C2's margins over the family and over Mnom's extreme slopes.

    Returns ``(full, nominal, error)``; a loop without margins (e.g. the
    zero controller) gives ``(None, None, "margins not computed: ...")``.
    """

    def __init__(self, bench: Benchmark):
        self.bench = bench

    def __call__(self, c2):
        family = _family(self.bench)
        try:
            return (margins(c2, family, check=False),
                    margins(c2, family.nominal().k1_extremes(), check=False), None)
        except ValueError as exc:
            return None, None, f"margins not computed: {exc}"


def _all_margins(ctrls: list, names: list, bench: Benchmark, cache, workers: int, progress):
    """:class:`_MarginJob` of each controller: read back from ``cache`` or computed."""
    from .cache import key
    from .robustness import map_jobs

    keys = [key(c, bench, "margins") if cache is not None else None for c in ctrls]
    out = [cache.get(k) if cache is not None else None for k in keys]
    out = [m if isinstance(m, tuple) and len(m) == 3 else None for m in out]
    done = 0
    for i in [i for i, m in enumerate(out) if m is not None]:
        done += 1
        if progress:
            progress(f"{names[i]} margins (read back from the cache)", done, len(ctrls))
    todo = [i for i, m in enumerate(out) if m is None]
    for i, m in zip(todo, map_jobs(_MarginJob(bench), [ctrls[i] for i in todo], workers)):
        out[i] = m
        if cache is not None:
            cache.put(keys[i], m)
        done += 1
        if progress:
            progress(f"{names[i]} margins (computed)", done, len(ctrls))
    return out
