"""Shipped C2s designed for the M2 box (the box requirement), checked on the box by other means.

The box search of :mod:`robustdesign.analysis.robust` (batched ZOH models)
found the loops closest to instability on the face of the M2 box where the
gear is at its stiffest and every damping factor at its lower end
(``d1 d2 d3 fm fa``).  Here each design's shipped C2 is closed around the
models of that face, built one by one through ``Plant.linear`` and
``FamilyMember.closed_loop_poles`` (eigenvalues of the sampled loop with its
delay line): the face's 64 corners (Jm, Ja1..Ja3, k2, k3 free) and 64 seeded
interior points of it, at every gear slope, and the corners of the opposite
face of the gear (at its softest).  Every closed-loop pole must lie inside the
circle the design promises.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robustdesign import load_controller
from robustdesign.analysis.uncertainty import UncertaintyBox

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"
DAMPERS = ("d1", "d2", "d3", "fm", "fa")


def face_points(box, fixed: dict[str, float], n_inner: int, seed: int) -> np.ndarray:
    """Every corner of the face with the ``fixed`` coordinates held, then ``n_inner``
    seeded uniform points of it."""
    free = [i for i, n in enumerate(box.names) if n not in fixed]
    corners = np.zeros((2 ** len(free), box.dim))
    for k, i in enumerate(free):
        corners[:, i] = np.where((np.arange(len(corners)) >> k) & 1, 1.0, -1.0)
    inner = np.random.default_rng(seed).uniform(-1, 1, (n_inner, box.dim))
    pts = np.vstack([corners, inner])
    for n, v in fixed.items():
        pts[:, box.names.index(n)] = v
    return pts


def loopshape_bound():
    from robustdesign.design.shipped import shipped_specs

    return shipped_specs("loopshape")["C2"].box.radius


def qft_bound():
    """The radius the QFT C2's box loops are held to, ``exp(-decay_rate["M2 box"] h)``."""
    from robustdesign.benchmark import load_benchmark
    from robustdesign.design.qft.design import _box_target
    from robustdesign.design.shipped import shipped_specs

    return _box_target(shipped_specs("qft")["C2"], load_benchmark().h)


@pytest.mark.parametrize("name, bound", [("loopshape", loopshape_bound), ("qft", qft_bound)])
@pytest.mark.parametrize("k1", [1.0, -1.0])
def test_shipped_c2_holds_on_the_least_damped_faces_of_the_m2_box(bench, name, bound, k1):
    ctrl = load_controller(SHIPPED / f"{name}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    pts = face_points(box, {"k1": k1, **{n: -1.0 for n in DAMPERS}}, 64 if k1 > 0 else 0,
                      seed=12)
    radii = [np.abs(m.closed_loop_poles(ctrl)).max() for p in pts for m in box.members(p)]
    assert len(radii) == len(pts) * 5
    assert max(radii) <= bound()


def test_face_points_are_the_face():
    box = UncertaintyBox.from_benchmark(set="M2")
    pts = face_points(box, {"k1": 1.0, "d1": -1.0}, 8, seed=0)
    assert pts.shape == (2 ** 10 + 8, 12)
    assert np.all(pts[:, box.names.index("k1")] == 1.0)
    assert np.all(pts[:, box.names.index("d1")] == -1.0)
    assert len({tuple(p) for p in pts[:1024]}) == 1024
    assert np.all(np.abs(pts) <= 1)


def test_shipped_qft_c2_keeps_its_decay_rate_at_the_box_template_points(bench):
    """The QFT C2's promise over the box: every loop of its box templates
    (:func:`box_family`) decays at ``decay_rate["M2 box"]`` at least, i.e. its
    closed-loop poles lie in ``|z| <= exp(-rate h)``; recomputed here by
    ``FamilyMember.closed_loop_poles`` (the shaper uses batched matrices).
    The shipped design's adversarial search found no point outside that
    radius, so its box templates are :func:`box_family` alone."""
    from robustdesign.design.qft.design import box_family
    from robustdesign.design.shipped import shipped_specs

    spec = shipped_specs("qft")["C2"]
    ctrl = load_controller(SHIPPED / "qft_C2.json")
    fam = box_family(spec.box.resolve(bench), spec.box_samples)
    rate = spec.decay_rate[f"{spec.box.name} box"]
    worst = max(np.abs(m.closed_loop_poles(ctrl)).max() for m in fam)
    assert len(fam) == 48 * 5
    assert worst <= np.exp(-rate * bench.h)


# -- the QFT design's adversarial box rounds --------------------------------------------
def _quick_box_spec(rate):
    import dataclasses

    from robustdesign.design import registry

    q = registry.get("qft").quick()
    return dataclasses.replace(q, target="C2", box="M2", box_rounds=1, box_search=8,
                               decay_rate={"M2 box": rate})


@pytest.mark.parametrize("rate", [5.0, 0.0])
def test_qft_box_round_adds_the_worst_point_it_finds(bench, rate):
    """A round searches the box for the shaped C2's worst radius; above the target
    ``exp(-rate h)`` that point joins the templates and the shaper runs again.
    The round's radius is re-computed here member by member at the point an
    independent search of the round's controller (``res.box_rounds``) finds,
    and the reshaped controller must be better there.  Without a point added
    the design is the round's controller (the shaper is deterministic:
    ``test_qft_shaping``)."""
    from robustdesign.analysis.family import PlantFamily
    from robustdesign.analysis.robust import robust_stability
    from robustdesign.design import registry

    qft = registry.get("qft")
    fam = PlantFamily.from_benchmark(bench, sets=("nom",))
    spec = _quick_box_spec(rate)
    res = qft.design(fam, spec, bench=bench)
    assert len(res.box_rounds) == 1
    before = res.box_rounds[0][0]
    box = UncertaintyBox.from_benchmark(bench, "M2")
    worst = robust_stability(before, box, samples=8, seed=0, margins=False,
                             certify=False).worst["radius"]

    def radius(ctrl):
        members = box.members(worst.point)
        return max(float(np.abs(m.closed_loop_poles(ctrl)).max()) for m in members)

    assert res.info["box rounds"] == 1
    assert res.info["box worst radius per round"][0] == pytest.approx(radius(before), abs=1e-7)
    added = radius(before) > np.exp(-rate * bench.h)
    assert res.info["box points added"] == int(added)
    assert added == (rate > 0)               # 0.9998 is above exp(-5 h), below 1
    if added:
        assert radius(res.controller) < radius(before)
    else:
        assert res.controller.to_dict() == before.to_dict()      # nothing added, same design
