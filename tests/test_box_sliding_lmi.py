"""The box promise of the sliding-mode and LMI C2s, checked by an independent path.

Both designs screen the corners of the M1 and M2 uncertainty boxes
(BENCHMARK.md, "Uncertainty boxes") with the batched eigenvalues of
``analysis.robust.BoxLoop``.  Here the members are built one at a time
(``UncertaintyBox.members``: ``Plant.linear`` then ``FamilyMember``, its own
ZOH and delay line) and their closed-loop poles computed by
``FamilyMember.closed_loop_poles``, at every gear slope, on a grid of the face
of the M2 box where every M2 failure of the pre-box designs lay: ``k1``, ``k2``,
``k3`` at the top of their range (130 Nm/rad, the stiffest gear slope), the
dampers and the arm friction at the bottom, the motor friction at the top,
``Jm`` at both ends and the three arm inertias on three levels (corners and
the midpoints between them, which the designs never saw).  The shipped C2s
must keep every pole inside the radius their design promises.

The LMI design's box screen is checked on a small box against the same
member-by-member poles: the worst point it reports, and the vertices it adds
(the worst violating corner of every gear slope that leaves the region).
"""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.registry import get

ROOT = Path(__file__).resolve().parent.parent


def face_points(box: UncertaintyBox) -> list[np.ndarray]:
    """The grid of the stiff, weakly damped face of ``box`` (module docstring)."""
    idx = {n: i for i, n in enumerate(box.names)}
    out = []
    for jm, arms in itertools.product((-1.0, 1.0), itertools.product((-1.0, 0.0, 1.0), repeat=3)):
        t = np.zeros(box.dim)
        t[[idx["k1"], idx["k2"], idx["k3"], idx["fm"]]] = 1.0
        t[[idx["d1"], idx["d2"], idx["d3"], idx["fa"]]] = -1.0
        t[idx["Jm"]] = jm
        t[[idx["Ja1"], idx["Ja2"], idx["Ja3"]]] = arms
        out.append(t)
    return out


@pytest.mark.parametrize("method", ["sliding", "lmi"])
def test_shipped_c2_keeps_its_promised_radius_on_the_stiff_face_of_m2(method, bench):
    spec = get(method).defaults()["C2"]
    m2 = next(b for b in spec.boxes if b.name == "M2")
    promised = m2.radius
    c2 = rd.load_controller(ROOT / "designs" / "controllers" / f"{method}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    worst, where = 0.0, None
    for t in face_points(box):
        members = box.members(t)
        assert members[-1].k1 == pytest.approx(box["k1"].upper * bench.gear.slopes[-1])
        for m in members:
            r = float(np.abs(m.closed_loop_poles(c2)).max())
            if r > worst:
                worst, where = r, m.name
    assert worst < promised, f"{method} C2: spectral radius {worst:.6f} at {where}"


def test_lmi_box_screen_adds_the_worst_violating_corner_of_each_slope(bench, pid):
    # the screen (batched BoxLoop eigenvalues) against the corners' members built
    # one by one, for a region that some corners violate and others keep
    from robustdesign.design.lmi import Region
    from robustdesign.design.lmi.fixed_order import _box_screen

    box = UncertaintyBox.from_ranges({"k1": 0.3, "d1": 0.5, "Ja1": 0.2}, bench, name="small")
    corners = box.corners()
    radius = np.array([[float(np.abs(m.closed_loop_poles(pid)).max()) for m in box.members(t)]
                       for t in corners])                      # (corner, slope)
    region = Region(0.0, float(np.median(radius)))
    worst, add = _box_screen(pid, [(box, corners)], region, per_box=radius.shape[1])
    ratio, point, seg = worst["small"]
    i, s = np.unravel_index(np.argmax(radius), radius.shape)
    assert ratio == pytest.approx(radius[i, s] / region.radius, rel=1e-9)
    assert (seg, list(point)) == (s, list(corners[i]))
    violated = [s for s in range(radius.shape[1]) if radius[:, s].max() >= region.radius]
    assert 0 < len(violated) == len(add)
    for m in add:                # each: the worst corner of its slope, outside the region
        r = float(np.abs(m.closed_loop_poles(pid)).max())
        assert r >= region.radius
        assert r == pytest.approx(radius[:, m.segment].max(), rel=1e-9)
