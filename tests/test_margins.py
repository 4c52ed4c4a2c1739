"""Margins of L = C G z^-1, confirmed by closed-loop poles and independent references.

Delay margins are fractional (e.g. 6.87 samples).  They are checked by closed-
loop poles with the extra delay realized as a Thiran all-pass of D = tau/h
samples (``convert.fractional_delay``): its phase equals ``-w D h`` to better
than 1e-9 rad at the crossovers concerned (asserted below), so the loop with
the filter *is* the loop with the delay there, and the Nyquist argument says
stability changes exactly when a crossover's phase reaches -180 deg.
Rounding to whole samples is not a valid check: the test
``test_whole_sample_rounding_would_mislead`` shows a loop that goes unstable
at 6.87 samples and is stable again at 7.
"""
from __future__ import annotations

import math
import warnings

import control
import numpy as np
import pytest

from robustdesign.analysis import PlantFamily
from robustdesign.analysis.convert import c2d, fractional_delay, freqresp, loop, series
from robustdesign.analysis.margins import frequency_grid, loop_margins, margins

TOL = 0.01                      # the requirement: margins confirmed at +-1 %


@pytest.fixture(scope="module")
def nominal(bench):
    return PlantFamily.from_benchmark(bench, sets=("nom",))


@pytest.fixture(scope="module")
def pi2d(bench, pid):
    """Conditionally stable: the PID times (1 + 5/s) (Tustin), lower GM -3.8 dB."""
    s = control.tf("s")
    return series(pid, c2d(1 + 5 / s, bench.h), name="PI2D")


@pytest.fixture(scope="module")
def loops(pid, pi2d, nominal):
    """The three reference loops: PID at k1_low and k1_high, PI2D at k1_low."""
    return {"pid-low": (pid, nominal[0]), "pid-high": (pid, nominal[-1]),
            "pi2d-low": (pi2d, nominal[0])}


@pytest.fixture(scope="module")
def results(loops):
    return {k: loop_margins(c, m) for k, (c, m) in loops.items()}


def _unstable(member, ctrl, gain=1.0, extra_delay=0.0):
    """Number of closed-loop poles on or outside the unit circle."""
    if extra_delay:
        ctrl = series(fractional_delay(extra_delay, member.h), ctrl)
    return int(np.sum(np.abs(member.closed_loop_poles(ctrl, gain)) >= 1.0))


@pytest.mark.parametrize("key", ["pid-low", "pid-high", "pi2d-low"])
def test_gain_margins_are_where_closed_loop_poles_cross(loops, results, key):
    ctrl, member = loops[key]
    r = results[key]
    assert r.stable and _unstable(member, ctrl) == 0
    assert 0 < r.gm_lower < 1 < r.gm_upper < math.inf   # all three conditionally stable
    for k in (r.gm_lower * (1 + TOL), r.gm_upper * (1 - TOL)):
        assert _unstable(member, ctrl, k) == 0
    for k in (r.gm_lower * (1 - TOL), r.gm_upper * (1 + TOL)):
        assert _unstable(member, ctrl, k) > 0


@pytest.mark.parametrize("key", ["pid-low", "pid-high", "pi2d-low"])
def test_every_stability_change_over_gain_is_a_reported_crossing(loops, results, key):
    """Scan k over 0.05..50 by closed-loop poles: the count of unstable poles
    changes only across a reported crossing, and it changes across each one."""
    ctrl, member = loops[key]
    ks = np.logspace(np.log10(0.05), np.log10(50), 300)
    counts = [_unstable(member, ctrl, k) for k in ks]
    crossings = [c.value for c in results[key].gain_crossings]
    for i in np.nonzero(np.diff(counts))[0]:
        assert any(ks[i] <= c <= ks[i + 1] for c in crossings), (ks[i], ks[i + 1])
    for c in crossings:
        if 0.05 < c < 50:
            assert _unstable(member, ctrl, c * (1 - TOL)) != _unstable(member, ctrl, c * (1 + TOL))


@pytest.mark.parametrize("key", ["pid-low", "pid-high", "pi2d-low"])
def test_delay_margin_by_closed_loop_poles_with_fractional_delay(loops, results, key):
    ctrl, member = loops[key]
    r = results[key]
    assert r.dm == pytest.approx(r.dm_samples * member.h)
    for D in (r.dm_samples * (1 - TOL), r.dm_samples * (1 + TOL)):
        g = fractional_delay(D, member.h).freqresp([r.dm_omega])[0]
        assert abs(np.angle(g * np.exp(1j * r.dm_omega * D * member.h))) < 1e-9
    assert _unstable(member, ctrl, extra_delay=r.dm_samples * (1 - TOL)) == 0
    assert _unstable(member, ctrl, extra_delay=r.dm_samples * (1 + TOL)) > 0
    # and the delay margin is the crossover's phase margin over its frequency
    xo = min(r.crossovers, key=lambda c: math.radians(c.value % 360) / c.omega)
    assert xo.omega == r.dm_omega
    L = freqresp(loop(ctrl, member), [xo.omega])[0]
    assert abs(abs(L) - 1) < 1e-9
    assert np.isclose((np.angle(L) + np.pi) % (2 * np.pi), r.dm * xo.omega)


def test_whole_sample_rounding_would_mislead(pid, nominal, results):
    """nom / k1=100: DM = 6.87 samples, unstable just above, yet 7 whole samples
    are stable (a second crossover at 363 rad/s restores the encirclement count)."""
    r = results["pid-high"]
    member = nominal[-1]
    assert 6.8 < r.dm_samples < 7
    assert _unstable(member, pid, extra_delay=r.dm_samples * 1.005) > 0
    assert np.abs(member.closed_loop_poles(pid, delay=member.delay + 7)).max() < 1
    assert np.abs(member.closed_loop_poles(pid, delay=member.delay + 8)).max() > 1


def test_benchmark_delay_test_agrees_with_the_delay_margin(pid, nominal, results):
    """The benchmark's 2 ms test (4 samples in all) is stable: DM > 3 extra samples."""
    for key, member in (("pid-low", nominal[0]), ("pid-high", nominal[-1])):
        assert results[key].dm_samples > 3
        assert np.abs(member.closed_loop_poles(pid, delay=4)).max() < 1


def test_python_control_default_margins_differ_and_ours_are_the_crossings(pid, nominal,
                                                                         results):
    """python-control's ``stability_margins`` on the PID loop at k1_high reports a gain margin (0.886 at 26.6 rad/s here) that is no
    stability boundary: the closed loop is stable at that gain +- 1 %.  Ours (0.214 and
    4.77) are boundaries, and our phase margin is the phase at a unity-gain crossover.

    Only the qualitative difference is asserted (its gain is not a boundary, ours
    are): how far off its figures are moves with its numerics and with the BLAS."""
    member = nominal[-1]
    L = loop(pid, member)
    with warnings.catch_warnings():      # "Falling back to frequency response" (or not)
        warnings.simplefilter("ignore", UserWarning)
        gm, *_ = control.stability_margins(L)
    assert _unstable(member, pid, gm * (1 - TOL)) == _unstable(member, pid, gm * (1 + TOL)) == 0
    ours = results["pid-high"]
    for k in (ours.gm_lower, ours.gm_upper):
        assert _unstable(member, pid, k * (1 - TOL)) != _unstable(member, pid, k * (1 + TOL))
    assert not (abs(gm / ours.gm_lower - 1) < TOL or abs(gm / ours.gm_upper - 1) < TOL)
    xo = min(ours.crossovers, key=lambda c: abs(c.value))
    Lx = freqresp(L, [xo.omega])[0]
    assert abs(abs(Lx) - 1) < 1e-9 and np.isclose(180 + np.angle(Lx, deg=True), ours.pm)


@pytest.mark.parametrize("key", ["pid-low", "pid-high", "pi2d-low"])
def test_disk_margin_matches_python_control_on_a_dense_grid(loops, results, key):
    ctrl, member = loops[key]
    r = results[key]
    w = np.unique(np.concatenate([frequency_grid(member.h, n=20000), [r.disk_omega]]))
    alpha, dgm, dpm = control.disk_margins(loop(ctrl, member), w)
    assert r.disk_alpha == pytest.approx(alpha, rel=1e-6)
    assert r.disk_phase == pytest.approx(dpm, rel=1e-5)
    lo, hi = r.disk_gain_range
    assert 20 * np.log10(hi) == pytest.approx(dgm, rel=1e-5)
    # the disk's gain and phase ranges lie inside the classical margins
    assert r.gm_lower < lo < 1 < hi < r.gm_upper and r.disk_phase <= r.pm


@pytest.mark.parametrize("key", ["pid-low", "pid-high", "pi2d-low"])
def test_ms_mt_against_python_control_closed_loop(loops, results, key):
    """Peaks of S and T of python-control's own feedback interconnection."""
    ctrl, member = loops[key]
    r = results[key]
    L = loop(ctrl, member)
    S = control.feedback(control.ss([], [], [], [[1.0]], member.h), L)
    T = control.feedback(L, 1)
    w = frequency_grid(member.h, n=20000)
    s_peak = np.abs(freqresp(S, w)).max()
    t_peak = np.abs(freqresp(T, w)).max()
    # ours is attained (|S(ms_omega)| = Ms), a local maximum, and not below any
    # point of the 20000-point grid, which it exceeds by under 1e-3
    assert s_peak <= r.ms * (1 + 1e-9) and r.ms <= s_peak * (1 + 1e-3)
    assert t_peak <= r.mt * (1 + 1e-9) and r.mt <= t_peak * (1 + 1e-3)
    for sys, peak, wp in ((S, r.ms, r.ms_omega), (T, r.mt, r.mt_omega)):
        near = np.abs(freqresp(sys, wp * np.array([1 - 1e-5, 1.0, 1 + 1e-5])))
        assert near[1] == pytest.approx(peak, rel=1e-9) and near.max() <= peak * (1 + 1e-9)


def test_crossovers_are_exact_and_phase_margin_is_smallest(results, loops):
    for key, r in results.items():
        ctrl, member = loops[key]
        Lx = freqresp(loop(ctrl, member), [c.omega for c in r.crossovers])
        assert np.allclose(np.abs(Lx), 1, atol=1e-9)
        assert r.pm == min(abs(c.value) for c in r.crossovers)
        Lg = freqresp(loop(ctrl, member), [c.omega for c in r.gain_crossings])
        assert np.allclose(Lg, [-1 / c.value for c in r.gain_crossings], rtol=1e-8)


def test_reference_pid_figures(results):
    """The measured margins of the reference PID (also in the helper's report)."""
    lo, hi = results["pid-low"], results["pid-high"]
    assert (round(lo.gm_lower, 3), round(lo.gm_upper, 3)) == (0.272, 4.814)
    assert (round(hi.gm_lower, 3), round(hi.gm_upper, 3)) == (0.214, 4.767)
    assert lo.verified and hi.verified


def test_family_report_worst_case_and_table(pid, bench):
    fam = PlantFamily.from_benchmark(bench, sets=("nom", "M2")).k1_extremes()
    rep = margins(pid, fam)
    assert len(rep.members) == len(fam) and rep.all_stable
    worst = rep.worst()
    value, who = worst["pm"]
    assert value == min(m.pm for m in rep.members) and rep[who].pm == value
    value, who = worst["ms"]
    assert value == max(m.ms for m in rep.members)
    assert worst["gm_lower"][0] == max(m.gm_lower for m in rep.members)
    text = str(rep)
    lines = text.splitlines()
    assert len(lines) == len(fam) + 3 + 2 + len(worst) + 1
    assert all(m.verified for m in rep.members)


def test_worst_line_uses_the_units_of_the_table(pid, bench):
    """The worst case in dB, deg and ms like the rows above it, named."""
    fam = PlantFamily.from_benchmark(bench, sets=("nom", "M2")).k1_extremes()
    rep = margins(pid, fam, check=False)
    worst = rep.worst()
    rows = {line.split("   ")[0].strip(): line.split() for line in
            str(rep).split("the member attaining each):\n")[1].splitlines()[:-1]}
    gm_up, who = worst["gm_upper"]
    assert rows["GMup dB"][2] == f"{20 * math.log10(gm_up):.2f}" and rows["GMup dB"][3] == who.split()[0]
    assert rows["GMlo dB"][2] == f"{20 * math.log10(worst['gm_lower'][0]):.2f}"
    assert rows["DM ms"][2] == f"{1e3 * worst['dm'][0]:.3f}"
    assert rows["PM deg"][2] == f"{worst['pm'][0]:.2f}"
    # the same value appears in the member's own row of the table
    row = next(line for line in str(rep).splitlines() if line.startswith(worst["dm"][1] + " "))
    assert f"{1e3 * worst['dm'][0]:.3f}" in row
    assert "radius: the largest modulus of the closed-loop poles" in str(rep)
    one = margins(pid, fam[0], check=False)
    assert "(L = C G z^-d, 1 loop)" in str(one)


def test_members_by_set_model_and_segment_and_near_misses(pid, bench):
    fam = PlantFamily.from_benchmark(bench, sets=("nom", "M2"))
    m = fam.member("M2:1", segment=0)
    assert m is fam["M2:1", 0] and m.model == "M2:1" and m.segment == 0 and m.is_k1_low
    assert fam[("M2:1", -1)].is_k1_high
    assert [x.name for x in fam.select(set="M2", segment=-1)][:1] == [fam["M2:1", -1].name]
    rep = margins(pid, fam.k1_extremes(), check=False)
    assert rep["M2:1", 0].name == m.name and rep["M2:1", -1].segment == 4
    with pytest.raises(KeyError) as info:
        fam["nom / k1=16.70"]                         # a near miss a user typed
    msg = str(info.value)
    assert "did you mean 'nom / k1=16.7'?" in msg and "'M2:1 / k1=11.69'" in msg
    with pytest.raises(KeyError, match="did you mean 'nom / k1=16.7'"):
        rep["nom / k1=16.70"]
    with pytest.raises(KeyError, match="no member at model 'M2:11', segment 0; did you mean "
                                       "model 'M2:1'"):
        fam.member("M2:11", 0)


def test_unstable_loop_is_reported_without_margins(flipped_pid, nominal):
    r = loop_margins(flipped_pid, nominal[0])
    assert not r.stable and r.radius > 1
    assert math.isnan(r.gm_upper) and r.pm == 0 and r.disk_alpha == 0
    assert "NO" in r.row()


def test_bad_input(pid, nominal):
    with pytest.raises(TypeError, match="FamilyMember"):
        loop_margins(pid, "nom")
    with pytest.raises(ValueError, match="Nyquist"):
        loop_margins(pid, nominal[0], omega=np.logspace(0, 5, 10))
    with pytest.raises(ValueError, match="empty"):
        margins(pid, nominal.filter(lambda m: False))
