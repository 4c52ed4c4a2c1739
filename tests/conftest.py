"""Shared fixtures: the definition, the reference PID, one full evaluation, the redesigns.

The expensive objects are session-scoped so that the whole suite simulates
the reference PID's 25 runs once per worker, and designs each method of
:data:`REDESIGNED` once in all (``redesigned_<method>``: the registry's
``design_pair`` from the shipped specs).  The suite runs on every core
(pytest-xdist, ``--dist loadgroup``): :func:`pytest_collection_modifyitems`
puts the tests of one file in one group, so that a module's fixtures are
built once, and every test that uses a method's redesign (by its fixture, or
the mark ``redesigns(name)``) in that method's group, so that the redesign
is made once.
"""
from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

from robustdesign import DiscreteController, load_benchmark, reference_pid
from robustdesign.analysis.family import PlantFamily
from robustdesign.design import registry
from robustdesign.evaluation import Evaluator

DATA = Path(__file__).parent / "data"

#: The methods whose shipped pairs the suite designs again (each once).
REDESIGNED = ("sliding", "loopshape", "mu")


def _redesign_group(item) -> str | None:
    for name in REDESIGNED:
        if f"redesigned_{name}" in getattr(item, "fixturenames", ()):
            return f"redesign-{name}"
    mark = item.get_closest_marker("redesigns")
    return f"redesign-{mark.args[0]}" if mark else None


def pytest_configure(config):
    config.addinivalue_line("markers", "redesigns(name): the test designs the shipped pair "
                            "of method `name` again (grouped with its other users)")


#: The groups that take longest (``make test``'s ``--durations``, CPU per file), longest
#: first: the scheduler hands groups out in collection order, so these start first and
#: the short ones fill in around them (longest-processing-time first).  The order moves
#: the suite's wall time only; no result depends on it.
LONGEST_FIRST = ("redesign-mu", "tests/test_report_cache.py", "tests/test_readme.py",
                 "tests/test_report.py", "redesign-loopshape", "tests/test_tune.py",
                 "tests/test_simulator_accuracy.py", "tests/test_box_loopshape_qft.py",
                 "tests/test_robust_cli.py", "tests/test_robust.py",
                 "tests/test_report_verdict.py", "tests/test_report_robustness.py",
                 "tests/test_design_contract.py", "tests/test_tune_robust.py",
                 "tests/test_qft_shaping.py", "tests/test_exact_kernel.py")


def pytest_collection_modifyitems(config, items):
    """One xdist group per file, and one per redesigned method (see the module docstring);
    the groups of :data:`LONGEST_FIRST` first, the others in collection order."""
    groups = {}
    for item in items:
        mark = item.get_closest_marker("xdist_group")
        if mark is None:
            group = _redesign_group(item) or item.nodeid.split("::")[0]
            item.add_marker(pytest.mark.xdist_group(group))
        else:
            group = mark.args[0] if mark.args else mark.kwargs.get("name", "")
        groups[item.nodeid] = group
    rank = {g: i for i, g in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(groups[item.nodeid], len(rank)))


def python_control_radius(ctrl, member) -> float:
    """Largest closed-loop pole modulus of ``ctrl`` on a family member (``e = -y``), by
    python-control's ``feedback`` and ``poles``: a path the analysis layer does not use."""
    import control

    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    return float(np.abs(control.poles(control.feedback(K * member.discrete[0, 0], 1))).max())


def weakly_damped_corners(box) -> list[np.ndarray]:
    """A benchmark box's corners with every damper and friction factor at its lower end
    (where every M2 instability of the pre-box designs lay), every other factor at either
    end: ``2 ** (dim - 5)`` points."""
    import itertools

    low = {"d1", "d2", "d3", "fm", "fa"}
    free = [n for n in box.names if n not in low]
    out = []
    for signs in itertools.product((-1.0, 1.0), repeat=len(free)):
        t = -np.ones(box.dim)
        for n, s in zip(free, signs):
            t[box.names.index(n)] = s
        out.append(t)
    return out


def shipped_data_dir() -> Path:
    """Folder of the definition shipped inside the package."""
    return Path(str(resources.files("robustdesign.benchmark") / "data"))


@pytest.fixture(scope="session")
def bench():
    return load_benchmark()


@pytest.fixture(scope="session")
def pid(bench):
    return reference_pid(bench)


@pytest.fixture(scope="session")
def flipped_pid(bench):
    """The reference PID with its sign flipped: positive feedback, unstable."""
    ref = bench.reference_controller
    return DiscreteController.from_tf(-np.array(ref.num_z), ref.den_z, bench.h,
                                      "flipped PID")


@pytest.fixture(scope="session")
def benchmark_family(bench):
    """Every model of the definition at every gear slope."""
    return PlantFamily.from_benchmark(bench)


def _redesigned(name, bench, family):
    """The pair unverified: ``compare_pair`` runs each ``verify()`` once and reports it."""
    return registry.design_pair(name, bench=bench, family=family, verify=False)


@pytest.fixture(scope="session")
def redesigned_sliding(bench, benchmark_family):
    """``{"C1": result, "C2": result}`` of the sliding method from its shipped specs."""
    return _redesigned("sliding", bench, benchmark_family)


@pytest.fixture(scope="session")
def redesigned_loopshape(bench, benchmark_family):
    """``{"C1": result, "C2": result}`` of loopshape from its shipped specs."""
    return _redesigned("loopshape", bench, benchmark_family)


@pytest.fixture(scope="session")
def redesigned_mu(bench, benchmark_family):
    """``{"C1": result, "C2": result}`` of mu-synthesis from its shipped specs."""
    return _redesigned("mu", bench, benchmark_family)


@pytest.fixture(scope="session")
def evaluator(bench):
    return Evaluator(bench)


@pytest.fixture(scope="session")
def pid_evaluation(evaluator, pid):
    """The full evaluation (21 models + 4 checks) of the reference PID as C1 and C2."""
    return evaluator.evaluate(pid)


@pytest.fixture(scope="session")
def published():
    """Published scores of the reference PID, with their sources (tests/data)."""
    with open(DATA / "reference_pid.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture
def definition_copy(tmp_path):
    """A writable copy of the shipped benchmark.toml and model_sets.csv."""
    src = shipped_data_dir()
    for name in ("benchmark.toml", "model_sets.csv"):
        shutil.copy(src / name, tmp_path / name)
    return tmp_path / "benchmark.toml"


@pytest.fixture(scope="session", autouse=True)
def report_cache(tmp_path_factory, worker_id):
    """The report's cache (robustdesign.report.cache) in a temporary folder, never the user's.

    One folder for the whole run, shared by the xdist workers (the cache writes each file
    atomically): an analysis one test made is read back by the others.  The cache's own
    tests (``test_report_cache.py``) point it to an empty folder of their own.
    """
    import os

    if worker_id == "master":
        folder = tmp_path_factory.mktemp("report-cache")
    else:
        folder = tmp_path_factory.getbasetemp().parent / "report-cache"
        folder.mkdir(exist_ok=True)
    saved = os.environ.get("ROBUSTDESIGN_REPORT_CACHE")
    os.environ["ROBUSTDESIGN_REPORT_CACHE"] = str(folder)
    yield folder
    if saved is None:
        os.environ.pop("ROBUSTDESIGN_REPORT_CACHE", None)
    else:
        os.environ["ROBUSTDESIGN_REPORT_CACHE"] = saved
