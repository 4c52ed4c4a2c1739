"""Every shipped C2 with room to spare, at box points no search of the design or the
report saw (issue 28: every requirement at most 0.95 of its limit over both boxes,
corners included; a robust stability margin of at least 1.1 on M2).

The points are drawn by ``designs/room_check.py``'s generator (the README's
96,000-model check, here at a few points and another seed), seeded apart from
every search: a few uniform points, and corner-biased ones (each coordinate
at one of its ends with probability 0.7, uniform otherwise), since the
settling times are worst at or near corners.  The requirement ratios come from the nonlinear
evaluator's runs of each model; the margin from python-control's closed-loop
poles of each linearized, sampled model (every gear slope) of M2 grown x1.1
about its nominal, at its weakly damped corners and at corner-biased points:
a path the robustness analysis does not use.  Each check is shown to fail a
controller without the room: the reference PID on M1, and the loopshape C2
shipped before issue 28 (destabilized by M2 grown x1.044).
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.evaluation.worstcase import judge_many
from robustdesign.simulate import Simulator

from conftest import python_control_radius, weakly_damped_corners

ROOT = Path(__file__).resolve().parent.parent
PAIRS = sorted(p.name[:-len("_C2.json")] for p in (ROOT / "designs" / "controllers").glob("*_C2.json"))
#: The room issue 28 asks of every requirement, and the stability margin on M2.
RATIO, MARGIN = 0.95, 1.1


def _room_check():
    spec = importlib.util.spec_from_file_location("room_check", ROOT / "designs" / "room_check.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)      # not on sys.path: designs/ holds hinf.py, mu.py ...
    return module


ROOM_CHECK = _room_check()


def points(dim: int, uniform: int, biased: int, seed: tuple) -> np.ndarray:
    """The script's points: ``uniform`` uniform ones, then ``biased`` corner-biased."""
    return ROOM_CHECK.draw(dim, uniform, biased, ("test",) + seed)


def test_every_shipped_pair_is_checked():
    assert {"hinf", "lmi", "loopshape", "mu", "polished", "qft", "sliding", "tuned"} <= set(PAIRS)


def test_corner_biased_points_reach_the_corners():
    p = points(12, 4, 200, (1,))
    assert np.all(np.abs(p) <= 1.0)
    assert 0.6 < np.mean(np.abs(p[4:]) == 1.0) < 0.8


@pytest.fixture(scope="module")
def simulator(bench):
    return Simulator(bench, workers=2)


def worst_ratio(ctrl, set: str, bench, simulator) -> tuple[float, str, list]:
    """Largest requirement ratio at the set's box points, the point's label, the failures."""
    box = UncertaintyBox.from_benchmark(bench, set)
    pts = points(box.dim, 8, 40, (2027, set))
    plants = [box.plant(p, name=f"{set} point {i}") for i, p in enumerate(pts)]
    verdicts = judge_many(bench, simulator, plants, ctrl, set, pts)
    ratios = np.array([v.ratio(bench) for v in verdicts])
    k = int(np.argmax(ratios))
    return float(ratios[k]), box.label(pts[k]), [(v.name, v.failures) for v in verdicts
                                                 if not v.met]


@pytest.mark.parametrize("set", ["M1", "M2"])
@pytest.mark.parametrize("name", PAIRS)
def test_every_requirement_keeps_five_percent_room_on_the_box(name, set, bench, simulator):
    ctrl = rd.load_controller(ROOT / "designs" / "controllers" / f"{name}_C2.json")
    ratio, where, failing = worst_ratio(ctrl, set, bench, simulator)
    assert not failing, failing
    assert ratio <= RATIO, (where, ratio)


def test_the_reference_pid_has_no_room_on_m1(bench, simulator):
    """The same check fails a C2 that breaks M1's settling time (the PID: 1.667 in the report)."""
    ratio, _, failing = worst_ratio(rd.reference_pid(bench), "M1", bench, simulator)
    assert ratio > 1.0 and failing


def grown_radius(ctrl, bench) -> float:
    """Largest closed-loop pole modulus on M2 grown by the margin: its weakly damped
    corners and corner-biased points, every gear slope."""
    grown = UncertaintyBox.from_benchmark(bench, "M2").scaled(MARGIN)
    pts = np.vstack(weakly_damped_corners(grown) + list(points(grown.dim, 4, 20, (2028,))))
    return max(python_control_radius(ctrl, m) for p in pts for m in grown.members(p))


@pytest.mark.parametrize("name", PAIRS)
def test_m2_grown_by_the_margin_stays_stable(name, bench):
    ctrl = rd.load_controller(ROOT / "designs" / "controllers" / f"{name}_C2.json")
    assert grown_radius(ctrl, bench) < 1.0


def test_the_loopshape_c2_of_margin_1044_is_unstable_on_the_grown_box(bench):
    """The loopshape C2 shipped before issue 28, destabilized by M2 grown x1.044."""
    old = rd.load_controller(ROOT / "tests" / "data" / "margin_1044_loopshape_C2.json")
    assert grown_radius(old, bench) > 1.0


def test_the_room_check_script_exits_1_when_a_ratio_is_over_its_limit(capsys):
    """``designs/room_check.py`` (the README's 96,000-model check), at a few points."""
    main = ROOM_CHECK.main
    few = ["--uniform", "3", "--biased", "3", "--pairs", "tuned", "--workers", "1"]
    assert main(few) == 0
    assert main(few + ["--limit", "0.3"]) == 1
    out = capsys.readouterr().out
    assert out.count("tuned      M1") == 2 and out.count("tuned      M2") == 2
