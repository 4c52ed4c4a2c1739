"""The trade-off front's specs: polished's C2 re-tuned at other robust-stability margins.

Each point of the front is the direct tuner (:class:`TunedDesign`) started
from the shipped polished C2 (order 10, pole/zero coordinates, nothing
appended), on beta_1 V_1 + beta_2 V_2 over the twenty listed models, with the
tuned pair's box requirements (``designs/specs/tuned.py``: radius 0.9998 and
ratio 0.95 over M1 and M2) except the robust stability margin asked on M2:
the box M2 grown by ``margin`` about its nominal must stay stable.  ``None``
is the point with no box requirement at all (the listed models only).  The
shipped polished C2 is the front's point at margin 1.1.

How the numbers were found: ``designs/front.py`` (the record).
"""
from dataclasses import replace

from robustdesign.design.shipped import shipped_value
from robustdesign.design.tune import TunedDesign

#: The tuned pair's boxes (robust stability margin 1.1 on M2).
BOX = shipped_value("tuned", "BOX")

#: The robust stability margins on M2 of the front's points (None: no box).
MARGINS = (None, 1.3, 1.5, 1.8)


def box_with_margin(margin: float):
    """The tuned pair's boxes with ``margin`` asked on M2 instead of 1.1."""
    return tuple(replace(b, margin=margin) if b.name == "M2" else b for b in BOX)


def spec(margin: float | None) -> TunedDesign:
    """The tuner's spec of the front point at ``margin`` (None: no box)."""
    common = dict(sigma=0.03, start="polished", integrator="exact", seed=2005)
    if margin is None:
        return TunedDesign("C2", budget=2000, **common)
    return TunedDesign("C2", budget=1000, box=box_with_margin(margin), rounds=5, add=8,
                       round_budget=600, polish=(1000, 0.02), **common)
