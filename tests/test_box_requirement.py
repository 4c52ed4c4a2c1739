"""The box requirement every box-designing spec carries, and the shared adversarial loop.

The loop's promise (the chosen order's radius over the box at most the
requirement's) is checked by python-control's closed-loop poles at the box's
corners and at random points, not by the loop's own screen or search.
"""
import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis import UncertaintyBox
from robustdesign.analysis.multilinear import MultilinearTF
from robustdesign.design import registry
from robustdesign.design.box import BoxDesignError, BoxRequirement, design_for_box
from robustdesign.design.hinf import HinfDesign, HinfError, MixedSensitivitySpec, hinf_mixsyn
from robustdesign.design.lmi.design import LMIDesign
from robustdesign.design.loopshape import LoopShapeDesign
from robustdesign.design.method import BOX_RADIUS, target_members
from robustdesign.design.shipped import shipped_value
from robustdesign.design.sliding import SlidingDesign, spec_from_log10
from robustdesign.design.weights import constant, high_pass, shaping

from conftest import python_control_radius

J1, J2, H = 1e-3, 2e-3, 1e-3
SERVO = MultilinearTF(num={"": [J2, 0, 0], "c": [1, 0], "k": [1]},
                      den={"": [J1 * J2, 0, 0, 0, 0], "c": [J1 + J2, 0, 0, 0],
                           "k": [J1 + J2, 0, 0]})
WEIGHTS = MixedSensitivitySpec(Wp=constant(1e-3), Wu=high_pass(1e-3, 30.0, 10.0),
                               integral=1.0, Wn=1e-3, shift=0.1)


@pytest.fixture(scope="module")
def box():
    return UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H,
                                     delay=1, name="servo")


@pytest.mark.parametrize("kwargs, message", [
    (dict(radius=1.01), "radius must lie in"), (dict(radius=float("nan")), "radius must lie"),
    (dict(ratio=0.0), "ratio must lie"), (dict(samples=-1), "samples must be an integer"),
    (dict(rounds=-1), "rounds must be an integer >= 0"), (dict(runs=-2), "runs must be"), (dict(samples=2.5), "samples")])
def test_bad_requirements_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BoxRequirement("M2", **kwargs)


def test_a_box_must_be_a_name_or_a_box():
    with pytest.raises(TypeError, match="box must be a box's name"):
        BoxRequirement(3.0)


def test_every_box_spec_carries_a_requirement():
    """The older ``box_*`` fields become the requirement; the shipped specs carry one."""
    spec = HinfDesign("C2", "nom / k1=79.17", WEIGHTS, box="M1", box_radius=0.9995)
    assert spec.box == BoxRequirement("M1", radius=0.9995, samples=256, rounds=4)
    assert LoopShapeDesign("C2", "M1:2 / k1=110", shaping(1, 1, 10, 100), box="M2").box \
        == BoxRequirement("M2", radius=0.9999, samples=64, rounds=1)
    sliding = SlidingDesign("C2", spec_from_log10(shipped_value("sliding", "LOG10_WEIGHTS")["C2"]), boxes=("M1", "M2"))
    assert [b.name for b in sliding.boxes] == ["M1", "M2"]
    assert {b.radius for b in sliding.boxes} == {BOX_RADIUS}
    with pytest.raises(ValueError, match="one radius"):
        SlidingDesign("C2", spec_from_log10(shipped_value("sliding", "LOG10_WEIGHTS")["C2"]),
                      boxes=(BoxRequirement("M1", 0.999), BoxRequirement("M2", 0.9999)))
    with pytest.raises(ValueError, match="the region's"):
        LMIDesign("C2", rd.reference_pid(), 0.9995, boxes=(BoxRequirement("M2", 0.9999),))
    for name in ("hinf", "loopshape", "qft"):
        assert isinstance(registry.get(name).defaults()["C2"].box, BoxRequirement)
    tuned = registry.get("tuned").defaults()["C2"]
    settings, boxes = tuned.box_check()
    assert boxes == ("M1", "M2") and all(isinstance(b, BoxRequirement) for b in tuned.box)
    for req in tuned.box:
        s = settings[req.name]
        assert (s.radius_limit, s.ratio_limit, s.samples, s.runs, s.stability_scale,
                s.nonlinear_corners) == (req.radius, req.ratio, req.samples, req.runs,
                                         req.margin, req.corners)
    for name in ("sliding", "lmi"):
        assert all(isinstance(b, BoxRequirement) for b in registry.get(name).defaults()["C2"].boxes)


def test_shared_loop_holds_on_a_box_of_ones_own(box):
    fam = box.family(box.corners())
    member = fam["servo k=40 c=0.02"]
    req = BoxRequirement(box, radius=0.9999, samples=32, rounds=3)

    def make(order=None):
        return hinf_mixsyn(member, WEIGHTS, order=order, name="hinf")

    full = make(None)
    res, rounds = design_for_box(make, full, target_members(fam, "C2"), req, lambda c: True)
    assert res.controller.order < full.controller.order
    assert rounds and rounds[-1].radius <= req.radius and rounds[-1].order == res.controller.order
    assert rounds[-1].check(res.controller, req.radius).ok          # the worst point, afresh
    pts = np.vstack([box.corners(), np.random.default_rng(7).uniform(-1, 1, (48, 2))])
    worst = max(python_control_radius(res.controller, m) for t in pts for m in box.members(t))
    assert worst <= req.radius + 1e-6
    # an order whose box radius exceeds the requirement is not the one chosen
    lower = make(res.controller.order - 1).controller
    assert max(python_control_radius(lower, m) for t in pts for m in box.members(t)) > req.radius \
        or not req.holds_on(lower, box, req.scenarios(box))


def test_an_unreachable_requirement_is_an_error(box):
    fam = box.family(box.corners())
    with pytest.raises(HinfError, match="no order of the design holds on box servo"):
        registry.get("hinf").design(fam, HinfDesign(
            "C2", "servo k=40 c=0.02", WEIGHTS, box=BoxRequirement(box, radius=0.99, samples=8,
                                                                     rounds=2)))
    member = fam["servo k=40 c=0.02"]
    full = hinf_mixsyn(member, WEIGHTS)
    with pytest.raises(BoxDesignError, match="change the design's spec"):
        design_for_box(lambda n=None: hinf_mixsyn(member, WEIGHTS, order=n), full,
                       target_members(fam, "C2"), BoxRequirement(box, radius=0.99, samples=0),
                       lambda c: True, reduce=False)
