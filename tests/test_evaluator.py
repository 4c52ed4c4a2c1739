"""The evaluator: the reference PID's scores, requirements, unstable controllers,
determinism, and the linearized-loop stability check.

References: the published scores in ``tests/data/reference_pid.toml`` and the
PID's Mnom metrics as the definition's ``[cost].reference``; the cost, the
worst-case sets and the requirement verdicts recomputed here from the
per-model metrics; the closed-loop poles rebuilt with python-control from a
plant written from BENCHMARK.md's equations.
"""
from __future__ import annotations

import json
import re
import warnings

import control
import numpy as np
import pytest

from robustdesign.plant import Plant
from robustdesign import Simulator
from robustdesign.sampled import closed_loop_matrix, zoh
from robustdesign.evaluation import Evaluator, linearized_radii


# -- the reference PID -----------------------------------------------------------

def test_reference_pid_scores_the_published_values(pid_evaluation, published):
    # V_nom = 100.0 +- 0.3: the benchmark's figure.  V = 210.9: the figure for this definition
    # (BENCHMARK.md rounds it to "the reference PID's 211").  V1 = 111.6 and V2 = 131.0
    # are the lead's figures, held loosely (see tests/data/reference_pid.toml).
    ev = pid_evaluation
    for key, got in (("V_nom", ev.nom.V), ("V1", ev.sets["M1"].V), ("V2", ev.sets["M2"].V),
                     ("V", ev.V)):
        ref = published[key]
        assert got == pytest.approx(ref["value"], abs=ref["tolerance"]), (key, ref["source"])


def test_reference_pid_reproduces_the_definitions_reference_metrics(bench, pid_evaluation):
    # [cost].reference is the PID's Mnom metrics, printed to 5 significant digits
    got = pid_evaluation.nom.metrics
    assert list(got) == list(bench.metrics.order)
    for key, ref in zip(bench.metrics.order, bench.cost.reference):
        assert got[key] == pytest.approx(ref, rel=1e-4), key


def test_costs_and_worst_cases_recomputed_from_the_models(bench, pid_evaluation):
    ev, cost = pid_evaluation, bench.cost
    refs = dict(zip(bench.metrics.order, cost.reference))
    v = {}
    for s in ("M1", "M2"):
        members = [ev.models[f"{s}:{i}"].metrics for i in range(1, 11)]
        worst = {k: max(m[k] for m in members) for k in bench.metrics.order}
        assert ev.sets[s].metrics == worst
        for k in bench.metrics.order:      # the named worst model holds the worst value
            assert ev.models[ev.sets[s].worst_model[k]].metrics[k] == worst[k]
        v[s] = 100 / 15 * sum(worst[k] / refs[k] for k in refs)
        assert ev.sets[s].V == pytest.approx(v[s], rel=1e-13)
    v_nom = 100 / 15 * sum(ev.nom.metrics[k] / refs[k] for k in refs)
    assert ev.nom.V == pytest.approx(v_nom, rel=1e-13)
    assert ev.V == pytest.approx(0.6 * v_nom + 1.0 * v["M1"] + 0.3 * v["M2"], rel=1e-13)


# BENCHMARK.md's event table in seconds: (start, stop) of e1..e8; Ts on e1, e3, e5, e7
WINDOWS_S = [(1, 6), (6, 11), (11, 16), (16, 19), (19, 24), (24, 29), (29, 34), (34, 37)]


def _metrics_from_the_text(z, u, band):
    """The fifteen metrics written again from BENCHMARK.md ("Metrics"), h = 0.5 ms."""
    k = lambda t: int(round(t / 0.5e-3))                       # noqa: E731
    out = {f"e{i + 1}": 1e3 * np.ptp(z[k(a):k(b)]) for i, (a, b) in enumerate(WINDOWS_S)}
    for j, i in enumerate((0, 2, 4, 6)):
        seg = z[k(WINDOWS_S[i][0]):k(WINDOWS_S[i][1])]
        outside = np.flatnonzero(np.abs(seg - seg[-1000:].mean()) > band)
        last = outside[-1] if outside.size else None
        out[f"Ts{j + 1}"] = (0.0 if last is None else 5.0 if last >= seg.size - 1000
                             else (last + 1) * 0.5e-3)
    t = np.arange(z.size) * 0.5e-3
    s = np.where((t >= 1) & (t < 11), 10.0, 0.0) + np.where((t >= 19) & (t < 29), 5.0, 0.0)
    out["TNOISE"] = np.ptp(u[400:2000])
    out["TMAX"] = np.abs(u).max()
    out["TRMS"] = np.sqrt(np.mean((u + s) ** 2))
    return out


@pytest.mark.parametrize("model", ["nom", "M1:1", "M1:7", "M2:3", "M2:9"])
def test_metrics_of_real_runs_match_the_text_of_benchmark_md(pid_evaluation, model):
    m = pid_evaluation.models[model]
    band = 0.3e-3 if model.startswith("M2") else 0.1e-3           # paper, section 7
    want = _metrics_from_the_text(m.result.z, m.result.u, band)
    assert set(want) == set(m.metrics)
    for key, value in want.items():
        assert m.metrics[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key


def _late_ring(z):
    """Independent limit-cycle test of BENCHMARK.md on z (m)."""
    late, ref = np.ptp(z[92000:94000]), np.ptp(z[84000:86000])
    return late >= 10e-6 and late >= 0.5 * ref


def test_requirement_verdicts_recomputed_from_the_metrics(bench, pid_evaluation):
    ev = pid_evaluation
    expected = set()
    for name, m in ev.models.items():
        pretty = "Mnom" if name == "nom" else name
        ring = _late_ring(m.result.z)
        assert m.stable == (not ring and m.result.diverged_at is None), name
        if ring:
            expected.add(f"unstable: model {pretty} ({'C1' if name == 'nom' else 'C2'})")
            continue
        limit = 4.0 if name.startswith("M2") else 3.0            # paper, section 7
        for ts in ("Ts1", "Ts2", "Ts3", "Ts4"):
            if m.metrics[ts] == 5.0:                  # the window's length: never settled
                expected.add(f"settling: {ts} never settled within its 5 s window (limit "
                             f"{limit:g} s) on model {pretty}")
            elif m.metrics[ts] >= limit:
                expected.add(f"settling: {ts} = {m.metrics[ts]:.3f} s >= {limit:g} s on "
                             f"model {pretty}")
        assert m.metrics["TNOISE"] < 5.0
    found = {re.sub(r" \(band.*|, .*", "", f) for f in ev.failures}
    assert found == expected
    # on Mnom: Ts1, Ts2 and Ts4 never settle (5 s in [cost].reference), Ts3 = 2.549 s does
    assert {f for f in found if f.endswith("model Mnom")} == {
        f"settling: Ts{i} never settled within its 5 s window (limit 3 s) on model Mnom"
        for i in (1, 2, 4)}
    assert all(c.stable for c in ev.checks.values())
    assert not ev.met


def test_pid_on_the_soft_m2_corner_is_a_limit_cycle(bench, pid_evaluation):
    m = pid_evaluation.models["M2:1"]
    assert _late_ring(m.result.z) and not m.stable
    assert m.stability.limit_cycle_pp == pytest.approx(np.ptp(m.result.z[92000:94000]))
    assert "limit cycle of" in m.stability.reason()


# -- unstable controllers -------------------------------------------------------

def _evaluate_strict(evaluator, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # any overflow/invalid warning fails
        return evaluator.evaluate(*args, **kwargs)


def test_flipped_pid_is_unstable_everywhere_and_stops_early(bench, evaluator, flipped_pid):
    ev = _evaluate_strict(evaluator, flipped_pid)
    n = bench.sequence.n_samples
    runs = {**ev.models, **ev.checks}
    assert len(runs) == 25
    for name, m in runs.items():
        k = m.result.diverged_at
        assert k is not None and k < n // 20, name                # stopped early
        assert np.all(np.isfinite(m.result.z[:k])) and np.all(np.isnan(m.result.z[k:]))
        assert not m.stable and m.metrics is None
        assert f"diverged at t = {k * bench.h:.3f} s" in m.stability.reason()
        assert m.stability.radius > 1.0                      # linearized loop unstable too
    assert sum("diverged at t =" in f for f in ev.failures) == 25
    assert ev.V is None and all(s.V is None for s in ev.sets.values())
    table = ev.table()                                    # the table prints, metrics as "-"
    assert "stability: 0/21 models stable" in table and "diverged at t =" in table
    doc = json.loads(ev.to_json())                        # still valid, NaN-free JSON
    assert doc["V"] is None and doc["models"]["M2:3"] == {"metrics": None, "stable": False}


def test_unstable_c2_fails_only_the_models_it_runs_on(evaluator, pid, flipped_pid):
    ev = _evaluate_strict(evaluator, pid, flipped_pid)
    assert ev.models["nom"].stable and ev.nom.V == pytest.approx(100.0, abs=0.3)
    assert ev.checks["gain_C1"].stable and ev.checks["delay_C1"].stable
    assert not ev.checks["gain_C2"].stable and not ev.checks["delay_C2"].stable
    unstable = [f for f in ev.failures if "diverged at t =" in f]
    assert len(unstable) == 22                          # 20 models + 2 checks of C2
    assert not any("Mnom (C1)" in f or "C1 on model" in f for f in unstable)
    assert any("C2 on model Mnom, linearized loop unstable" in f for f in ev.failures)
    assert ev.sets["M1"].V is None and ev.V is None


class FlippedObject:
    """The reference PID with the sign flipped, as a controller object."""

    def __init__(self, bench):
        ref = bench.reference_controller
        self.num, self.den = ref.num_z, ref.den_z

    def reset(self):
        self.e, self.y = [0.0, 0.0, 0.0], [0.0, 0.0]

    def step(self, e):
        self.e = [e] + self.e[:2]
        y = -sum(b * x for b, x in zip(self.num, self.e)) - (
            self.den[1] * self.y[0] + self.den[2] * self.y[1])
        self.y = [y, self.y[0]]
        return y


def test_unstable_object_controller_diverges_without_warnings(bench, evaluator):
    ev = _evaluate_strict(evaluator, FlippedObject(bench), quick=True)
    for m in (ev.models["nom"], *ev.checks.values()):
        assert not m.stable and m.result.diverged_at < bench.sequence.n_samples // 20
        assert "diverged at t =" in m.stability.reason()


# -- determinism ---------------------------------------------------------------

def test_two_evaluations_are_bit_identical(bench, pid, pid_evaluation):
    again = Evaluator(bench, Simulator(bench), keep_signals=False).evaluate(pid)
    assert again.to_json() == pid_evaluation.to_json()
    serial = Evaluator(bench, Simulator(bench, workers=1)).evaluate(pid)
    assert serial.to_json() == pid_evaluation.to_json()
    for name, m in pid_evaluation.models.items():
        assert np.array_equal(serial.models[name].result.z, m.result.z)


def test_to_dict_has_the_documented_shape(bench, pid_evaluation):
    doc = json.loads(pid_evaluation.to_json())
    assert list(doc) == ["definition", "V", "nom", "M1", "M2", "models", "checks",
                         "requirements", "units", "controllers"]
    assert doc["controllers"] == {k: {"order": 2, "unstable_poles": 0, "max_modulus": 1.0}
                                  for k in ("C1", "C2")}
    assert doc["units"]["metrics"] == {**{f"e{i}": "mm" for i in range(1, 9)},
                                       **{f"Ts{i}": "s" for i in range(1, 5)},
                                       "TNOISE": "Nm", "TMAX": "Nm", "TRMS": "Nm"}
    assert doc["definition"] == bench.definition and isinstance(doc["V"], float)
    for s in ("nom", "M1", "M2"):
        assert set(doc[s]) == {"V", "metrics"} and list(doc[s]["metrics"]) == list(
            bench.metrics.order)
    assert list(doc["models"]) == bench.model_names("all")
    assert set(doc["checks"]) == {"gain_C1", "delay_C1", "gain_C2", "delay_C2"}
    assert doc["requirements"]["met"] is False
    assert all(isinstance(f, str) for f in doc["requirements"]["failures"])


# -- linearized stability against python-control --------------------------------

def _plant_from_equations(p, k1):
    """x' = A x + B u from BENCHMARK.md's equations, states [q; q'], y = qm."""
    J = np.diag([p.Jm, p.Ja1, p.Ja2, p.Ja3])
    K = np.array([[k1, -k1, 0, 0], [-k1, k1 + p.k2, -p.k2, 0],
                  [0, -p.k2, p.k2 + p.k3, -p.k3], [0, 0, -p.k3, p.k3]])
    D = np.array([[p.d1, -p.d1, 0, 0], [-p.d1, p.d1 + p.d2, -p.d2, 0],
                  [0, -p.d2, p.d2 + p.d3, -p.d3], [0, 0, -p.d3, p.d3]])
    D = D + np.diag([p.fm, p.fa1, p.fa2, p.fa3])
    A = np.block([[np.zeros((4, 4)), np.eye(4)],
                  [-np.linalg.solve(J, K), -np.linalg.solve(J, D)]])
    B = np.r_[np.zeros(4), 1 / p.Jm, 0, 0, 0].reshape(8, 1)
    C = np.eye(1, 8)
    return control.ss(A, B, C, 0)


def _match(a, b):
    """Largest distance in a greedy nearest matching of two pole sets."""
    b, worst = list(b), 0.0
    for x in a:
        i = int(np.argmin([abs(x - y) for y in b]))
        worst = max(worst, abs(x - b.pop(i)))
    return worst


@pytest.mark.parametrize("gain, delay", [(1.0, 1), (2.5, 1), (1.0, 4)])
@pytest.mark.parametrize("which", ["k1_low", "k1_high"])
def test_closed_loop_poles_match_python_control(bench, pid, gain, delay, which):
    h, plant = bench.h, Plant.from_benchmark(bench)
    k1 = getattr(bench.gear, which)
    Pd = control.c2d(_plant_from_equations(bench.plant, k1), h, method="zoh")
    ref = bench.reference_controller
    K = control.ss(control.tf(ref.num_z, ref.den_z, h)) * gain
    z_d = control.ss(control.tf([1.0], [1.0] + [0.0] * delay, h))
    loop = control.feedback(K * z_d * Pd, 1)          # u = C(z) e, e = -z^-d y
    want = control.poles(loop)
    lin = plant.linear(k1)
    Ad, Bd = zoh(lin.A, lin.B[:, :1], h)
    got = np.linalg.eigvals(closed_loop_matrix(Ad, Bd, lin.C, pid, gain, delay))
    assert got.size == want.size == 8 + delay + 2
    assert _match(got, want) < 1e-7
    radii = dict(linearized_radii(plant, pid, h, gain, delay))
    assert radii[k1] == pytest.approx(np.abs(want).max(), abs=1e-9)
    assert radii[k1] < 1.0                            # the PID passes both checks


def test_flipped_pid_has_an_unstable_pole(bench, flipped_pid):
    radii = linearized_radii(Plant.from_benchmark(bench), flipped_pid, bench.h)
    assert all(r > 1.0 for _, r in radii)


def test_linearized_check_alone_can_make_a_run_unstable(bench, evaluator):
    """A proportional controller u = 100 e: its nonlinear run stays finite and settles
    into no limit cycle, but the loop linearized at an inner gear slope has a pole
    outside the unit circle (checked with python-control), so it is not "stable"."""
    from robustdesign import DiscreteController

    p_ctrl = DiscreteController.from_tf([100.0], [1.0], bench.h, "P 100")
    ev = _evaluate_strict(evaluator, p_ctrl, quick=True)
    st = ev.models["nom"].stability
    assert st.diverged_at is None and st.limit_cycle_pp is None and not st.stable
    radius = {}
    for k1 in bench.gear.slopes:
        Pd = control.c2d(_plant_from_equations(bench.plant, k1), bench.h, method="zoh")
        z_1 = control.ss(control.tf([1.0], [1.0, 0.0], bench.h))
        radius[k1] = np.abs(control.poles(control.feedback(100.0 * z_1 * Pd, 1))).max()
    worst = max(radius, key=radius.get)
    assert radius[worst] > 1.0 and st.radius_k1 == worst
    assert st.radius == pytest.approx(radius[worst], abs=1e-9)
    assert f"linearized loop unstable at k1 = {worst:.4g} Nm/rad" in ev.failures[0]


def test_unstable_evaluation_prints_and_compares_safely(evaluator, pid, flipped_pid,
                                                        pid_evaluation):
    """``V`` is None when a model is unstable: the table says so, and
    evaluations still sort, the unstable one last."""
    ev = evaluator.evaluate(pid, flipped_pid)
    assert ev.V is None and ev.sets["M1"].V is None and ev.score == float("inf")
    text = ev.table()
    v_line = next(line for line in text.splitlines() if line.startswith("V "))
    assert "unstable" in v_line and "(0.6 V_nom + V1 + 0.3 V2)" in v_line
    v_set = next(line for line in text.splitlines() if line.startswith("V_set"))
    assert v_set.split()[1] == f"{ev.nom.V:.4g}" and v_set.count("unstable") == 2
    assert sorted([ev, pid_evaluation]) == [pid_evaluation, ev]
    assert min(ev, pid_evaluation) is pid_evaluation and pid_evaluation < ev
    assert pid_evaluation.score == pid_evaluation.V
    assert ev.to_dict()["V"] is None


# -- the controllers' open-loop poles ---------------------------------------------

@pytest.mark.parametrize("name", ["polished_C1", "polished_C2", "loopshape_C2", "tuned_C1"])
def test_open_loop_poles_outside_the_unit_circle_match_python_control(name):
    """Counted by python-control's poles of the same realization (integrators at 1 excluded)."""
    from pathlib import Path

    import robustdesign as rd
    from robustdesign.evaluation.evaluator import open_loop

    c = rd.load_controller(Path(__file__).resolve().parents[1] / "designs" / "controllers"
                           / f"{name}.json")
    p = np.abs(control.poles(control.ss(c.A, c.B, c.C, c.D, c.dt)))
    doc = open_loop(c)
    assert doc["unstable_poles"] == int(np.sum(p > 1 + 1e-6))
    assert doc["max_modulus"] == pytest.approx(p.max(), abs=1e-6)
    assert doc["order"] == c.order


def test_an_open_loop_unstable_controller_is_named_in_the_table(evaluator, pid):
    """The shipped polished C1 has a pole pair at |z| = 1.010; the PID's poles are 1 and 1/3."""
    from pathlib import Path

    import robustdesign as rd

    c1 = rd.load_controller(Path(__file__).resolve().parents[1] / "designs" / "controllers"
                            / "polished_C1.json")
    ev = evaluator.evaluate(c1, pid, quick=False)
    assert ev.controllers["C1"]["unstable_poles"] == 2
    assert ev.controllers["C2"] == {"order": 2, "unstable_poles": 0, "max_modulus": 1.0}
    text = ev.table()
    assert re.search(r"C1 +order 14, open-loop UNSTABLE: 2 poles outside the unit circle "
                     r"\(\|z\| up to 1\.01", text)
    assert re.search(r"C2 +order 2, open-loop stable", text)
