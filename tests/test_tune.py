"""Direct tuning: structures, the objective against the Evaluator, the optimizer's claims."""
import math

from dataclasses import replace

import numpy as np
import pytest

from robustdesign.plant import Plant
from robustdesign import DiscreteController
from robustdesign.design import (PID, Biquad, LeadLag, Structure, TuneResult,
                                 augmented_structure, order_n_structure, pid_structure, tune)
from robustdesign.design.tune import F_LINEAR, TuningObjective
from robustdesign.evaluation import Evaluator, linearized_radii

H = 5e-4
#: A PID that meets every Mnom requirement (found by a short tuning run); only
#: a starting point here, every figure about it is computed by the Evaluator.
FEASIBLE_PID = dict(Kp=99.109, Ki=121.01, Kd=2.1698, Tf=0.0012286)


# -- structures -------------------------------------------------------------------
def test_pid_part_is_the_reference_pid(bench, pid):
    """Tustin of Kp + Ki/s + Kd s/(1 + Tf s) from the definition's gains gives the
    definition's own num_z / den_z."""
    ref = bench.reference_controller
    s = pid_structure(ref.Kp, ref.Ki, ref.Kd, ref.Tf, h=bench.h)
    num, den = s.parts[0].tf(np.array(s.parts[0].values), bench.h)
    np.testing.assert_allclose(num, ref.num_z, rtol=1e-12)
    np.testing.assert_allclose(den, ref.den_z, rtol=1e-12, atol=1e-15)
    w = np.logspace(0, 3.5, 7)
    np.testing.assert_allclose(s.controller(s.x0).freqresp(w), pid.freqresp(w), rtol=1e-9)


@pytest.mark.parametrize("f,zeta", [(12.0, 0.05), (40.0, 0.7), (5.0, 1.0), (8.0, 2.5)])
def test_biquad_poles_are_matched_and_dc_gain_one(f, zeta):
    """z-poles are exp(s h) of the continuous poles of s^2 + 2 zeta w s + w^2."""
    b = Biquad(30.0, 0.2, f, zeta)
    c = b.controller(np.array(b.values), H)
    w = 2 * np.pi * f
    s_poles = np.roots([1.0, 2 * zeta * w, w * w])
    # compare characteristic polynomials: a double root (zeta = 1) is ill-conditioned
    np.testing.assert_allclose(np.poly(c.A), np.real(np.poly(np.exp(s_poles * H))),
                               rtol=0, atol=1e-12)
    assert c.dc_gain() == pytest.approx(1.0, rel=1e-12)
    assert np.abs(c.poles()).max() < 1


def test_leadlag_phase_lead_between_corners():
    """(1 + s/wz)/(1 + s/wp) with fz < fp: gain ratio fp/fz at high frequency."""
    ll = LeadLag(10.0, 100.0)
    c = ll.controller(np.array(ll.values), H)
    g = c.freqresp(2 * np.pi * np.array([0.01, 31.6, 900.0]))
    assert abs(g[0]) == pytest.approx(1.0, rel=1e-4)
    assert np.angle(g[1]) > np.radians(45)          # continuous: 54.9 deg at sqrt(fz fp)
    assert abs(g[2]) > 5.0                          # continuous limit 10, matched ZOH less


def test_series_realization_is_the_product():
    s = Structure((PID(100.0, 500.0, 1.5, 5e-4), Biquad(12.0, 0.05, 14.0, 0.4),
                   LeadLag(20.0, 60.0)), H)
    x = s.x0
    c = s.controller(x)
    assert c.order == s.order == 5 and s.n_params == 10
    w = np.logspace(0, 3.3, 9)
    product = np.ones_like(w, dtype=complex)
    for part, v in zip(s.parts, s.values(x)):
        product *= part.controller(v, H).freqresp(w)
    np.testing.assert_allclose(c.freqresp(w), product, rtol=1e-9)


def test_augmented_structure_starts_at_the_given_controller(pid):
    s = augmented_structure(pid, freqs=[9.0, 15.0])
    w = np.logspace(0, 3, 5)
    np.testing.assert_allclose(s.controller(s.x0).freqresp(w), pid.freqresp(w), rtol=1e-9)
    lo, hi = s.bounds
    assert np.all(lo <= s.x0) and np.all(s.x0 <= hi)


@pytest.mark.parametrize("order", [2, 5, 8])
def test_order_n_structure_has_the_order_and_starts_at_the_pid(order, pid, bench):
    ref = bench.reference_controller
    s = order_n_structure(order, PID(ref.Kp, ref.Ki, ref.Kd, ref.Tf), bench.h)
    c = s.controller(s.x0)
    assert c.order == s.order == order
    w = np.logspace(0, 3, 5)
    np.testing.assert_allclose(c.freqresp(w), pid.freqresp(w), rtol=1e-9)
    with pytest.raises(ValueError, match="order"):
        order_n_structure(1, PID(ref.Kp, ref.Ki, ref.Kd, ref.Tf), bench.h)


def test_structure_rejects_bad_coordinates():
    s = pid_structure()
    with pytest.raises(ValueError, match="expected 4 coordinates"):
        s.controller(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        s.controller(np.array([0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="positive"):
        PID(-1.0, 1.0, 1.0, 1e-3)


# -- the objective agrees with the Evaluator ----------------------------------------------
def test_objective_costs_are_the_evaluator_costs(bench, pid, pid_evaluation):
    ref = bench.reference_controller
    s = pid_structure(ref.Kp, ref.Ki, ref.Kd, ref.Tf, h=bench.h)
    c1 = TuningObjective(s, "C1", bench)(s.x0)
    assert c1.cost == pytest.approx(pid_evaluation.sets["nom"].V, rel=1e-9)
    assert not c1.feasible and c1.violation > 0          # the PID does not settle in time
    c2 = TuningObjective(s, "C2", bench)(s.x0)
    want = (bench.cost.beta_1 * pid_evaluation.sets["M1"].V
            + bench.cost.beta_2 * pid_evaluation.sets["M2"].V)
    assert c2.cost == pytest.approx(want, rel=1e-9)
    assert c2.sets["M2"] == pytest.approx(pid_evaluation.sets["M2"].V, rel=1e-9)


def test_batch_scores_are_the_single_scores_bit_for_bit(bench, flipped_pid):
    """Candidates scored in one batch (simulated together in compiled calls) get the
    scores they get alone, whatever the batch: feasible, infeasible, screened out."""
    s = pid_structure(**FEASIBLE_PID, h=bench.h)
    obj = TuningObjective(s, "C1", bench)
    xs = [s.x0, s.x0 + np.array([0.05, 0.1, -0.05, 0.1]), s.x0 + np.array([0, 0, 2.0, 0]),
          s.x0 - 0.01, s.x0 + np.array([0.01, 0.01, 0, 0])]
    alone = [obj(x) for x in xs]
    assert [a.stage for a in alone].count("linear") == 1
    assert [a.stage for a in alone].count("simulated") == 4
    assert any(a.feasible for a in alone) and not all(a.feasible for a in alone)
    assert obj.batch(xs) == alone
    assert obj.batch(xs[::-1]) == alone[::-1]


def test_exact_and_rk4_objectives_agree(bench):
    s = pid_structure(**FEASIBLE_PID, h=bench.h)
    exact, rk4 = (TuningObjective(s, "C1", bench, integrator=i)(s.x0) for i in ("exact", "rk4"))
    assert exact.cost == pytest.approx(rk4.cost, rel=1e-3) and exact.cost != rk4.cost
    assert exact.feasible == rk4.feasible


def test_linear_screen_is_the_worst_linearized_radius(bench):
    """The screen's radius equals the largest of checks.linearized_radii over every run
    (and over C2 on Mnom, which the Evaluator checks)."""
    s = pid_structure(**FEASIBLE_PID, h=bench.h)
    obj = TuningObjective(s, "C2", bench)
    c = obj.controller(s.x0)
    req = bench.requirements
    want = max(r for name in bench.model_names("M1") + bench.model_names("M2")
               for _, r in linearized_radii(Plant.from_benchmark(bench, name), c, bench.h))
    want = max([want] + [r for _, r in linearized_radii(Plant.from_benchmark(bench), c, bench.h)]
               + [r for _, r in linearized_radii(Plant.from_benchmark(bench), c, bench.h,
                                                 gain=req.gain_factor)]
               + [r for _, r in linearized_radii(Plant.from_benchmark(bench), c, bench.h,
                                                 delay=req.delay_test_samples)])
    assert obj.radius(c) == pytest.approx(want, rel=1e-12)


def test_unstable_candidate_is_rejected_without_simulation(bench, flipped_pid):
    s = augmented_structure(flipped_pid, gain=False)
    score = TuningObjective(s, "C1", bench)(s.x0)
    assert score.stage == "linear" and score.runs == 0
    assert score.f > F_LINEAR and score.radius > 1 and not score.feasible


# -- the optimizer ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_run():
    return tune(pid_structure(**FEASIBLE_PID), "C1", budget=17, popsize=8, sigma0=0.1,
                seed=7, backend="serial", callback=None)


def test_small_run_is_deterministic(small_run):
    again = tune(pid_structure(**FEASIBLE_PID), "C1", budget=17, popsize=8, sigma0=0.1,
                 seed=7, backend="serial", callback=None)
    np.testing.assert_array_equal(again.x, small_run.x)
    assert [g.best_f for g in again.history] == [g.best_f for g in small_run.history]
    other = tune(pid_structure(**FEASIBLE_PID), "C1", budget=8, popsize=8, sigma0=0.1,
                 seed=8, backend="serial", callback=None)
    assert other.history[0].generation_best != small_run.history[0].generation_best


def test_local_pool_gives_the_serial_run(small_run):
    pooled = tune(pid_structure(**FEASIBLE_PID), "C1", budget=17, popsize=8, sigma0=0.1,
                  seed=7, backend="local", workers=2, callback=None)
    np.testing.assert_array_equal(pooled.x, small_run.x)
    assert pooled.score == small_run.score and pooled.workers == 2


def test_claims_hold_on_an_independent_evaluation(bench, small_run):
    """The returned C1 meets what the result claims, judged by a fresh Evaluator,
    and it is no worse than the feasible start."""
    assert isinstance(small_run, TuneResult) and small_run.met
    ev = Evaluator(bench, keep_signals=False).evaluate(small_run.controller, quick=True)
    assert ev.failures == []
    assert ev.nom.V == pytest.approx(small_run.cost, rel=1e-12)
    s = pid_structure(**FEASIBLE_PID)
    start = Evaluator(bench).evaluate(s.controller(s.x0), quick=True)
    assert start.met and ev.nom.V <= start.nom.V
    assert [g.evaluations for g in small_run.history] == [9, 17]
    assert "met (Evaluator)" in small_run.table()


def test_c2_claim_is_the_pair_verdict(bench):
    """A tiny C2 run from the reference PID (which rings on M2:1): whatever it claims,
    a fresh Evaluator on the pair (partner, C2) says the same."""
    ref = bench.reference_controller
    s = pid_structure(ref.Kp, ref.Ki, ref.Kd, ref.Tf, h=bench.h)
    p = pid_structure(**FEASIBLE_PID)
    partner = p.controller(p.x0)
    res = tune(s, "C2", budget=5, popsize=4, seed=1, backend="serial", partner=partner,
               callback=None)
    ev = Evaluator(bench, keep_signals=False).evaluate(partner, res.controller)
    assert res.met == ev.met and res.evaluation.failures == ev.failures
    if not res.met:
        assert ev.failures
    assert res.evaluations == 5 and math.isfinite(res.score.f)


def test_progress_callback_and_plot(bench):
    seen = []
    res = tune(pid_structure(**FEASIBLE_PID), "C1", budget=12, popsize=6, seed=3,
               backend="serial", callback=seen.append)
    assert [g.generation for g in seen] == [1, 2] and seen[-1].evaluations == 12
    assert seen[-1].best_cost is not None and seen[-1].rate > 0
    best = [g.best_f for g in seen]
    assert best == sorted(best, reverse=True)                  # best-so-far never rises
    fig = res.plot()
    assert len(fig.axes) == 2


def test_bad_arguments(bench):
    with pytest.raises(ValueError, match="target"):
        TuningObjective(pid_structure(), "C3", bench)
    with pytest.raises(ValueError, match="samples at"):
        TuningObjective(pid_structure(h=1e-3), "C1", bench)


def test_tuner_reports_by_logging_and_one_summary_line(caplog):
    """No line per generation: INFO records on robustdesign.tune, one summary."""
    import io
    import logging

    from robustdesign.design.structures import pid_structure
    from robustdesign.design.tune import Progress, tune

    out = io.StringIO()
    with caplog.at_level(logging.INFO, logger="robustdesign.tune"):
        res = tune(pid_structure(), "C1", budget=18, popsize=6, backend="serial",
                   callback=Progress(out, bar=False))
    lines = out.getvalue().splitlines()
    assert len(res.history) == 3 and len(lines) == 1
    assert lines[0].startswith("tune C1: 3 generations, 18 evaluations")
    records = [r.getMessage() for r in caplog.records if r.name == "robustdesign.tune"]
    assert [r.split()[1] for r in records[:3]] == ["1", "2", "3"] and records[3] == lines[0]
    bar = io.StringIO()
    bar.isatty = lambda: True                         # a terminal: one line redrawn in place
    tune(pid_structure(), "C1", budget=12, popsize=6, backend="serial", callback=Progress(bar))
    assert bar.getvalue().count("\n") == 1 and bar.getvalue().count("\r") >= 2


def test_margin_asks_for_room_below_each_limit(bench):
    """A candidate whose settling times and TNOISE are at most r of their limits is
    feasible with a margin below 1 - r and infeasible with one above it."""
    from robustdesign.evaluation import Evaluator

    s = pid_structure(**FEASIBLE_PID, h=bench.h)
    m = Evaluator(bench, keep_signals=False).evaluate(s.controller(s.x0)).sets["nom"].metrics
    req = bench.requirements
    r = max(max(m[k] for k in ("Ts1", "Ts2", "Ts3", "Ts4")) / req.settle_max_nom_M1,
            m["TNOISE"] / req.tnoise_max)
    assert 0.2 < r < 0.98, r
    loose = TuningObjective(s, "C1", bench, margin=0.5 * (1 - r))(s.x0)
    tight = TuningObjective(s, "C1", bench, margin=1 - 0.5 * r)(s.x0)
    assert loose.feasible and not tight.feasible and tight.violation > 0
    assert tight.cost == loose.cost


def test_tuned_design_passes_its_margin_to_the_tuner(monkeypatch, bench):
    from robustdesign.design.tune import TunedDesign, registered

    seen = {}

    def spy(structure, target, **options):
        seen.update(options, target=target)
        raise RuntimeError("stop")
    monkeypatch.setattr(registered, "tune", spy)
    spec = TunedDesign("C1", budget=8, sigma=0.01, start="mu", margin=0.05, backend="serial",
                       workers=1)
    with pytest.raises(RuntimeError, match="stop"):
        registered.design_tuned(None, spec, bench=bench)
    assert seen["margin"] == 0.05 and seen["target"] == "C1"
    with pytest.raises(ValueError, match="margin must be in"):
        TunedDesign("C1", budget=8, sigma=0.1, margin=1.2)


def test_polished_needs_a_design_to_start_from(bench):
    from robustdesign.design import registry
    from robustdesign.design.tune import TunedDesign

    with pytest.raises(ValueError, match="polished: the spec must be a TunedDesign with start="):
        registry.get("polished").design(None, TunedDesign("C1", budget=8, sigma=0.1),
                                        bench=bench)


def test_a_chained_stage_is_the_second_stage_run_from_the_first_result(bench, benchmark_family):
    """``then`` tunes from the first stage's result, with the biquads appended: the
    same controller, bit for bit, as the second stage started by hand from that
    result, and both stages' evaluations counted."""
    from robustdesign.design.tune import TunedDesign
    from robustdesign.design.tune.registered import design_tuned

    quick = dict(popsize=6, backend="serial", workers=1, integrator="exact", margin=0.02)
    then = TunedDesign("C1", budget=12, sigma=0.02, extra_freqs=(25.0,), seed=3, **quick)
    stage1 = dict(budget=12, sigma=0.05, start="mu", seed=1, **quick)
    chained = design_tuned(benchmark_family, TunedDesign("C1", then=then, **stage1), bench=bench)
    first = design_tuned(benchmark_family, TunedDesign("C1", **stage1), bench=bench)
    by_hand = design_tuned(benchmark_family, replace(then, start=first.controller), bench=bench)
    assert chained.controller.order == first.controller.order + 2
    for m in ("A", "B", "C", "D"):
        assert np.array_equal(getattr(chained.controller, m), getattr(by_hand.controller, m))
    assert chained.evaluations == first.evaluations + by_hand.evaluations
    assert chained.cost == pytest.approx(
        Evaluator(bench).evaluate(chained.controller, quick=True).sets["nom"].V, rel=1e-12)


def test_a_chained_stage_must_start_from_the_stage_before(bench):
    from robustdesign.design.tune import TunedDesign

    with pytest.raises(ValueError, match="same target"):
        TunedDesign("C1", budget=8, sigma=0.1, then=TunedDesign("C2", budget=8, sigma=0.1))
    with pytest.raises(ValueError, match="no start of its own"):
        TunedDesign("C1", budget=8, sigma=0.1,
                    then=TunedDesign("C1", budget=8, sigma=0.1, start="mu"))
