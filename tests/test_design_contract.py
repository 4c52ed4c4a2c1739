"""One contract test over every registered design method.

Each method of :mod:`robustdesign.design.registry` runs at its quick setting
on a small family (the nominal model at its five gear slopes) and must give
a :class:`~robustdesign.design.result.DesignResult` with a discrete
controller at the benchmark's h, closed loops that are stable on every
member it was designed for (checked here on an independent construction of
the loop: python-control's series and feedback of the sampled plant with its
delay), a stated bound, and a ``verify()`` that holds.  A result corrupted so
that its promise is false (a bound that lies, or a controller that is not
the one designed) must fail ``verify()``.

The command line's ``design`` writes a pair that reproduces the shipped one to
the method's stated tolerance (``tests/test_reproduction.py`` for the rest).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import control
import numpy as np
import pytest

from robustdesign.analysis.family import PlantFamily
from robustdesign.cli import main
from robustdesign.controller import DiscreteController, load_controller
from robustdesign.design import registry
from robustdesign.design.reproduce import comparison_error
from robustdesign.design.result import DesignBound, DesignResult

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"
NAMES = registry.names()


@pytest.fixture(scope="module")
def small(bench):
    return PlantFamily.from_benchmark(bench, sets=("nom",))


@pytest.fixture(scope="module")
def results(bench, small):
    """Every registered method at its quick setting (C1 on the small family)."""
    return {name: registry.get(name).design(small, registry.get(name).quick(), bench=bench)
            for name in NAMES}


def _loop_poles(member, ctrl: DiscreteController) -> np.ndarray:
    """Poles of u = C e, e = -y around the sampled plant (delay included), by python-control."""
    d = member.discrete
    G = control.ss(d.A, d.B[:, :1], d.C[:1], d.D[:1, :1], d.dt)
    C = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt) if ctrl.order else \
        control.ss([], [], [], ctrl.D, ctrl.dt)
    return control.feedback(control.series(C, G), 1, sign=-1).poles()


def test_registry_lists_every_method_with_its_parts():
    assert NAMES == ["hinf", "loopshape", "qft", "sliding", "lmi", "tuned", "mu",
                     "polished"]
    for name in NAMES:
        m = registry.get(name)
        specs = m.defaults()
        assert set(specs) == {"C1", "C2"}
        assert all(isinstance(s, m.spec_type) and s.target == k for k, s in specs.items())
        assert isinstance(m.quick(), m.spec_type) and m.summary


@pytest.mark.parametrize("name", NAMES)
def test_contract(name, results, small, bench):
    res = results[name]
    assert isinstance(res, DesignResult) and res.method == name
    assert isinstance(res.controller, DiscreteController)
    assert res.controller.dt == bench.h
    assert res.designed_for and set(res.designed_for) <= set(small.names)
    for member in res.designed_for:
        assert np.abs(_loop_poles(small[member], res.controller)).max() < 1, member
    assert isinstance(res.bound, DesignBound) and np.isfinite(res.bound.value)
    check = res.verify(small)
    assert check.ok, check.table()
    assert res.controller.name in res.table()


@pytest.mark.parametrize("name", NAMES)
def test_plot(name, results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = results[name].plot()
    assert fig.axes
    plt.close(fig)


def _lying_bound(res):
    """The same design with its promise made false (a bound it does not reach)."""
    r = dataclasses.replace
    if res.method == "hinf":
        return r(res, gamma=0.5 * res.gamma)
    if res.method == "loopshape":
        return r(res, synthesis=r(res.synthesis, achieved=2 * res.synthesis.achieved))
    if res.method == "qft":               # a loop 3 dB higher than the one shaped
        c = res.controller
        return r(res, controller=DiscreteController(c.A, c.B, 1.41 * c.C, 1.41 * c.D, c.dt))
    if res.method == "sliding":
        return r(res, sliding_poles=0.5 * res.sliding_poles)
    if res.method == "lmi":
        return r(res, mu=0.5 * res.mu)
    if res.method in ("tuned", "polished"):
        return r(res, score=r(res.score, cost=0.9 * res.score.cost))
    if res.method == "mu":                # the best iteration's bound and the level halved
        steps = list(res.dk.steps)
        best = steps[res.dk.best]
        steps[res.dk.best] = r(best, mu=r(best.mu, upper=0.5 * best.mu.upper))
        assert res.level is not None      # the registered method reports the refined level
        return r(res, dk=r(res.dk, steps=steps),
                 level=r(res.level, upper=0.5 * res.level.upper))
    raise AssertionError(f"no corruption written for {res.method}: add one")


@pytest.mark.parametrize("name", NAMES)
def test_verify_catches_a_lying_bound(name, results, small):
    bad = _lying_bound(results[name])
    assert not bad.verify(small).ok


@pytest.mark.parametrize("name", NAMES)
def test_verify_catches_a_destabilizing_controller(name, results, small):
    res = results[name]
    c = res.controller                    # the sign flipped: positive feedback
    flipped = DiscreteController(c.A, c.B, -c.C, -c.D, c.dt, c.name)
    bad = dataclasses.replace(res, controller=flipped)
    v = bad.verify(small)
    assert not v.ok
    assert any("spectral radius" in f.name or "|z - c|" in f.name or "bound" in f.name
               for f in v.failures), v.table()


def test_cli_design_writes_a_pair_that_reproduces_the_shipped_one(tmp_path, capsys):
    """``robustdesign design sliding --out DIR``: the files it writes are the shipped
    designs to the method's stated tolerance (``tests/test_reproduction.py`` judges
    every property; here the command's files, output and progress)."""
    rc = main(["design", "sliding", "--out", str(tmp_path)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    tol = registry.get("sliding").reproducibility.freqresp_rtol
    for key in ("C1", "C2"):
        name = f"sliding_{key}.json"
        fresh, shipped = load_controller(tmp_path / name), load_controller(SHIPPED / name)
        assert fresh.order == shipped.order
        assert comparison_error(fresh, shipped) <= tol, name
    assert "sliding verification: holds" in out.out
    assert "sliding C1: designing" in out.err           # progress on stderr


def test_cli_design_spec_file(tmp_path, capsys):
    spec = tmp_path / "spec.py"
    spec.write_text("from robustdesign.design.registry import get\n"
                    "SPECS = {'C1': get('sliding').defaults()['C2']}\n")
    rc = main(["design", "sliding", "--spec", str(spec), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("robustdesign: error:") and "target 'C2'" in err
    assert "Traceback" not in err


def test_cli_design_help_lists_every_method(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["design", "--help"])
    out = capsys.readouterr().out
    assert exc.value.code == 0
    lines = out.split("methods:")[1].strip().splitlines()
    assert [ln.split()[0] for ln in lines] == NAMES
    assert all(registry.get(n).summary in out for n in NAMES)


def test_cli_design_unknown_method_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["design", "mixsyn"])
    assert exc.value.code == 2 and "invalid choice: 'mixsyn'" in capsys.readouterr().err
