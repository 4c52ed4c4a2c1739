"""QFT templates: the family's sampled frequency responses at the design frequencies.

References: python-control's own evaluation of each member's discrete
state-space model at ``z = e^{j omega h}`` (independent of the batched solve
the family uses), and the definitions of the loop-gain and delay checks.
"""
from __future__ import annotations

import numpy as np
import pytest

from robustdesign.analysis.family import PlantFamily
from robustdesign.design.qft import CHANNELS, Templates, gear_grid_family

OMEGA = np.array([0.7, 18.0, 31.0, 78.0, 300.0, 3000.0])


@pytest.fixture(scope="module")
def family():
    return PlantFamily.from_benchmark(sets=("nom", "M1", "M2"))


@pytest.fixture(scope="module")
def templates(family):
    return Templates.from_family(family, OMEGA, nominal="nom / k1=16.7")


def test_template_points_are_the_family_responses(family, templates):
    assert templates.points.shape == (len(family), OMEGA.size)
    np.testing.assert_array_equal(templates.points, family.freqresp(OMEGA))
    for key, (out, inp) in CHANNELS.items():
        np.testing.assert_array_equal(templates.channels[key],
                                      family.freqresp(OMEGA, output=out, input=inp))
    assert templates.names == tuple(family.names)
    assert templates.names[templates.nominal] == "nom / k1=16.7"


@pytest.mark.parametrize("name", ["nom / k1=16.7", "M1:1 / k1=90", "M2:7 / k1=94.53"])
def test_template_points_match_python_control(family, templates, name):
    """Each point is the member's discrete model (ZOH + delay) evaluated by python-control."""
    m = family[name]
    i = templates.names.index(name)
    z = np.exp(1j * OMEGA * m.h)
    ref = np.array([m.discrete(zk)[0, 0] for zk in z])   # u -> y
    np.testing.assert_allclose(templates.points[i], ref, rtol=1e-9)
    ref_zv = np.array([m.discrete(zk)[1, 2] for zk in z])   # v -> z
    np.testing.assert_allclose(templates.channels["zv"][i], ref_zv, rtol=1e-9)


def test_nichols_coordinates_reproduce_points(templates):
    for k in range(OMEGA.size):
        ph, db = templates.nichols(k)
        back = 10 ** (db / 20) * np.exp(1j * np.radians(ph))
        np.testing.assert_allclose(back, templates.points[:, k], rtol=1e-12)
        assert -360.0 <= ph[templates.nominal] < 0.0


def test_template_spread_is_largest_near_the_arm_modes(templates):
    """The soft/stiff gear moves the first antiresonance from 18 to 33 rad/s (Mnom)."""
    spread = [np.ptp(templates.nichols(k)[1]) for k in range(OMEGA.size)]
    assert spread[1] > 5 * spread[0] and spread[1] > 5 * spread[-1]  # rigid body: inertia only


def test_scaled_and_delayed_templates(templates):
    s = templates.scaled(2.5)
    np.testing.assert_array_equal(s.points[0], templates.p0)   # nominal kept, unscaled
    np.testing.assert_allclose(s.points[1:], 2.5 * templates.points, rtol=1e-15)
    d = templates.delayed(3)
    np.testing.assert_allclose(d.points[1:], templates.points
                               * np.exp(-3j * OMEGA * templates.h), rtol=1e-12)
    np.testing.assert_array_equal(d.p0, templates.p0)
    assert len(templates.union(s)) == 2 * len(templates) + 1


def test_bad_input(family):
    with pytest.raises(ValueError, match="pi/h"):
        Templates.from_family(family, [10.0, 7000.0])
    with pytest.raises(ValueError, match="ascending"):
        Templates.from_family(family, [10.0, 5.0])
    with pytest.raises(ValueError, match="not a member"):
        Templates.from_family(family, [10.0], nominal="nom / k1=1")
    with pytest.raises(ValueError, match="unknown channel"):
        Templates.from_family(family, [10.0], channels=("zz",))
    with pytest.raises(ValueError, match="whole number"):
        Templates.from_family(family, [10.0]).delayed(1.5)


def test_finer_gear_grid_contains_the_segment_slopes(family):
    """Slopes are evenly spaced, so a 9-point grid has the 5 segment slopes at even indices."""
    fine = gear_grid_family(sets=("nom", "M2"), n=9)
    assert len(fine) == 11 * 9
    t = Templates.from_family(fine, OMEGA)
    coarse = family.select(set=("nom", "M2"))
    for name in ("nom", "M2:1", "M2:7"):
        rows = [i for i, n in enumerate(t.names) if n.split(" / ")[0] == name]
        ref = coarse.select(model=name).freqresp(OMEGA)
        np.testing.assert_allclose(t.points[rows[::2]], ref, rtol=1e-10)
        # the in-between slopes give points the segment template lacks
        assert not np.any(np.all(np.isclose(t.points[rows[1]], ref), axis=1))
    with pytest.raises(ValueError, match=">= 2"):
        gear_grid_family(n=1)
