"""``robustdesign robust`` and ``evaluate --model``: JSON keys, exit codes, bad input;
the nonlinear judgment of one model against the evaluator's own run of it.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from robustdesign.cli import main
from robustdesign.evaluation import Evaluator, evaluate_model
from robustdesign.evaluation.worstcase import parse_factors, worst_case_performance
from robustdesign.analysis.uncertainty import UncertaintyBox, UncertaintyError

TUNED = "tests/data/overfit_tuned_C2.json"   # the tuned C2 shipped before the box requirement: overfit to the ten listed models


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_robust_json_keys_and_exit_1_on_an_unstable_box(capsys):
    rc, out, err = _run(capsys, "robust", TUNED, "--set", "M2", "--samples", "64", "--runs",
                        "1", "--seed", "1", "--json", "--no-progress")
    assert rc == 1
    doc = json.loads(out)
    assert {"set", "stable", "worst", "margin", "requirements"} <= set(doc)
    assert doc["set"] == "M2" and doc["stable"] is False
    assert set(doc["worst"]) == {"radius", "k1", "parameters"}
    assert doc["worst"]["radius"] > 1 and isinstance(doc["worst"]["k1"], float)
    assert set(doc["worst"]["parameters"]) == {"Jm", "Ja1", "Ja2", "Ja3", "k1", "k2", "k3",
                                               "d1", "d2", "d3", "fm", "fa"}
    assert set(doc["margin"]) == {"lower", "upper", "proven", "certificate_check",
                                  "critical_omega", "critical_segment", "critical_radius",
                                  "critical_parameters"}
    assert doc["margin"]["upper"] < 1 and doc["margin"]["proven"] is False
    # the destabilizing point: inside the box scaled by the upper bound, unstable by its poles
    crit = doc["margin"]["critical_parameters"]
    assert set(crit) == set(doc["worst"]["parameters"]) and doc["margin"]["critical_radius"] >= 1 - 1e-9
    box = UncertaintyBox.from_benchmark(set="M2")
    assert np.abs(box.coordinates(crit)).max() == pytest.approx(doc["margin"]["upper"], abs=1e-4)
    assert doc["margin"]["lower"] is None or doc["margin"]["lower"] <= doc["margin"]["upper"]
    req = doc["requirements"]
    assert req["met"] is False and req["failures"][0].startswith("unstable: linearized loop")


def test_robust_is_reproducible_for_a_seed(capsys):
    argv = ["robust", TUNED, "--box", "k1=0.3,d1=0.5", "--samples", "16", "--runs", "1",
            "--seed", "4", "--json", "--no-progress"]
    docs = []
    for _ in range(2):
        rc, out, _ = _run(capsys, *argv)
        d = json.loads(out)
        d["linear"].pop("seconds"), d["nonlinear"].pop("seconds")
        docs.append(d)
    assert docs[0] == docs[1]


def test_no_certify_leaves_out_the_lower_bound_and_nothing_else(capsys):
    argv = ["robust", TUNED, "--box", "k1=0.3,d1=0.5", "--samples", "16", "--runs", "1",
            "--seed", "4", "--json", "--no-progress"]
    docs = []
    for extra in ([], ["--no-certify"]):
        rc, out, _ = _run(capsys, *argv, *extra)
        d = json.loads(out)
        d["linear"].pop("seconds"), d["nonlinear"].pop("seconds")
        docs.append((rc, d))
    (rc_c, cert), (rc_n, plain) = docs
    assert plain["margin"]["lower"] is None     # certified: a bound, or None if none is
    assert cert["linear"]["margin"].pop("lower_computed") is True
    assert plain["linear"]["margin"].pop("lower_computed") is False
    assert plain["margin"]["proven"] is False and plain["linear"]["margin"]["certificate"] is None
    for d in (cert, plain):
        for m in (d["margin"], d["linear"]["margin"]):
            m.pop("lower"), m.pop("proven"), m.pop("certificate", None)
    assert rc_c == rc_n and cert == plain
    rc, out, _ = _run(capsys, *argv[:-2], "--no-progress", "--no-certify")
    assert "lower not computed, upper" in out


def test_robust_exit_0_when_nothing_is_violated(capsys):
    # a small box around the nominal: the tuned C2 holds there (radius < 1, settling ok)
    rc, out, _ = _run(capsys, "robust", TUNED, "--set", "M1", "--box", "k1=0.02,Jm=0.01",
                      "--samples", "8", "--runs", "2", "--no-progress")
    assert rc == 0, out
    assert "no violation found" in out and "stability margin k" in out


@pytest.mark.parametrize("argv, words", [
    (["--set", "M3"], "unknown set 'M3'"),
    (["--box", "foo=0.1"], "unknown uncertain parameter 'foo'"),
    (["--box", "k1=1.2:0.8"], "empty or inverted"),
    (["--box", "k1=1:1"], "empty or inverted"),
    (["--box", "k1=nan"], "must be finite"),
    (["--box", "d1=0:1.5"], "non-positive"),
    (["--box", "d1=1.5"], "non-positive"),
    (["--box", "k1"], "must read name=r"),
    (["--samples", "-1"], "must be >= 0"),
])
def test_robust_bad_input_is_one_line_exit_2(capsys, argv, words):
    try:
        rc, out, err = _run(capsys, "robust", TUNED, *argv, "--samples" if "--samples" not in argv
                            else "--runs", "4", "--runs", "0", "--no-progress")
    except SystemExit as exc:            # argparse's own errors
        rc, err = exc.code, capsys.readouterr().err
    assert rc == 2 and words in err
    assert "Traceback" not in err


def test_evaluate_model_equals_the_evaluator_on_a_listed_model(bench, evaluator):
    """A model of your own factors, judged like the listed one with the same factors."""
    from robustdesign import load_controller

    ctrl = load_controller(TUNED)
    v = evaluate_model(ctrl, bench.factors("M2:3"), set="M2", bench=bench)
    ref = Evaluator(bench, keep_signals=False).evaluate(ctrl).models["M2:3"]
    assert v.metrics == pytest.approx(ref.metrics, rel=1e-12, abs=1e-12)
    assert v.stability.stable == ref.stable and v.met
    with pytest.raises(UncertaintyError, match="outside the M1 and M2 boxes"):
        evaluate_model(ctrl, {"k1": 1.5}, bench=bench)


def test_evaluate_with_model_on_the_cli(capsys):
    rc, out, err = _run(capsys, "evaluate", TUNED, "--model", "Jm=1.05,k1=0.9", "--json")
    doc = json.loads(out)
    assert rc == 0 and doc["set"] == "M1" and doc["requirements"]["met"] is True
    assert doc["parameters"]["Jm"] == 1.05 and doc["parameters"]["k1"] == pytest.approx(0.9)
    # the tuned C2 at its unstable M2 point: the requirements fail, status 1
    rc, out, err = _run(capsys, "evaluate", TUNED, "--set", "M2", "--model",
                        "Jm=1.1,Ja1=1.3,Ja2=0.7,Ja3=1.3,k1=1.3,k2=1.3,k3=0.92,d1=0.5,d2=0.5,"
                        "d3=0.5,fm=1.5,fa=0.5")
    assert rc == 1 and "unstable" in out
    for bad, words in [("Jm=0", "must be positive"), ("Jx=1", "unknown factor 'Jx'"),
                       ("Jm=a", "must be a number"), ("Jm=1,Jm=2", "given twice")]:
        rc, out, err = _run(capsys, "evaluate", TUNED, "--model", bad)
        assert rc == 2 and words in err and "\n" not in err.strip()


def test_unknown_model_set_is_rejected_clearly(capsys, definition_copy):
    csv = definition_copy.parent / "model_sets.csv"
    rows = csv.read_text().splitlines()
    csv.write_text("\n".join(rows + ["MX" + r[2:] for r in rows if r.startswith("M1,1,")]) + "\n")
    rc, out, err = _run(capsys, "evaluate", "pid", "--definition", str(definition_copy))
    assert rc == 2 and "model set 'MX'" in err and "--model" in err


def test_worst_case_performance_finds_the_divergent_model(bench):
    """The linear worst point of tuned C2 in M2 is also a nonlinear failure."""
    from robustdesign import load_controller

    ctrl = load_controller(TUNED)
    box = UncertaintyBox.from_benchmark(bench, "M2")
    point = box.coordinates(parse_factors(
        "Jm=1.1,Ja1=1.3,Ja2=0.7,Ja3=1.3,k1=1.3,k2=1.3,k3=0.92,d1=0.5,d2=0.5,d3=0.5,fm=1.5,fa=0.5"))
    seen = []
    wp = worst_case_performance(ctrl, box, samples=2, points=[point], starts=1, iterations=1,
                                progress=lambda d, t: seen.append((d, t)))
    assert not wp.met and wp.runs == 1 + 1 + 2 + 2 * 12     # nominal, the point, samples, compass
    assert not wp.failures[0].stability.stable and seen and seen[-1][0] == wp.runs
    assert "FAIL" in wp.table()


def test_robust_corners_simulates_every_corner_of_the_box(capsys, bench):
    """``--corners``: each corner of a two-parameter box run by ``evaluate_model`` on its
    own; the search's worst Ts4 and TNOISE are at least every corner's, and it made
    exactly the four runs more than the same search without them."""
    ctrl = "designs/controllers/tuned_C2.json"
    argv = ["robust", ctrl, "--set", "M1", "--box", "Ja3=0.1,d3=0.2", "--samples", "8",
            "--json", "--no-progress", "--no-certify"]
    rc, out, _ = _run(capsys, *argv, "--runs", "0")
    assert rc == 0 and json.loads(out)["nonlinear"] is None     # --runs 0: no nonlinear search
    rc, out, _ = _run(capsys, *argv, "--runs", "1")
    without = json.loads(out)["nonlinear"]["runs"]
    rc, out, _ = _run(capsys, *argv, "--runs", "1", "--corners")
    nl = json.loads(out)["nonlinear"]
    assert nl["runs"] == without + 4
    from robustdesign.controller import load_controller
    c = load_controller(ctrl)
    corners = [evaluate_model(c, {"Ja3": a, "d3": d}, set="M1", bench=bench)
               for a in (0.9, 1.1) for d in (0.8, 1.2)]
    assert all(v.met for v in corners) and rc == 0
    for q in ("Ts4", "TNOISE"):
        assert nl["worst"][q]["value"] >= max(v.metrics[q] for v in corners)


# -- verdicts that mean what they say ------------------------------------------------

def _hot_c2(tmp_path, k=1.7):
    """The tuned C2 with its gain x k: holds on a small box, fails the x2.5 and delay tests."""
    from robustdesign import DiscreteController, load_controller

    c = load_controller("designs/controllers/tuned_C2.json")
    hot = DiscreteController(c.A, c.B, k * c.C, k * c.D, c.dt, f"tuned C2 x{k}")
    path = tmp_path / "hot_C2.json"
    hot.save(path)
    return hot, str(path)


def _poles_python_control(ctrl, member, gain, delay):
    """Closed-loop poles of ``u = -gain C(z) y`` with ``delay`` samples, by python-control."""
    import control
    import numpy as np

    G = member.discrete[0, 0]                       # u -> y, the benchmark's one-sample delay
    extra = control.tf([1], [1] + [0] * (delay - member.delay), member.h)
    C = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    return np.asarray(control.poles(control.feedback(gain * C * G * extra, 1)))


def test_robust_runs_the_evaluators_stability_tests(capsys, tmp_path, bench, evaluator):
    """A C2 that holds on the box but is unstable with the loop gain x2.5 and with 4
    samples of delay on Mnom: ``evaluate`` rejects it, so ``robust`` exits 1 too, and
    its pole moduli are python-control's closed-loop poles."""
    import numpy as np
    from robustdesign.analysis.family import PlantFamily

    hot, path = _hot_c2(tmp_path)
    ev = evaluator.evaluate(hot, quick=True)
    assert {f.requirement for f in ev.failures} >= {"gain_C1", "delay_C1"}
    rc, out, err = _run(capsys, "robust", path, "--set", "M1", "--box", "k1=0.02",
                        "--samples", "8", "--runs", "1", "--json", "--no-progress",
                        "--no-certify")
    assert rc == 1, err
    doc = json.loads(out)
    assert doc["stable"] is True                     # the box itself is not the problem
    fails = doc["requirements"]["failures"]
    assert any("loop gain x2.5" in f for f in fails) and any("delay 4 samples" in f for f in fails)
    nom = PlantFamily.from_benchmark(bench, sets=("nom",))
    for test, gain, delay in (("gain", 2.5, 1), ("delay", 1.0, 4)):
        ref = max(np.abs(_poles_python_control(hot, m, gain, delay)).max() for m in nom)
        assert ref > 1 and doc["requirements"]["stability_tests"][test]["radius"] == \
            pytest.approx(ref, rel=1e-7)
    rc, out, _ = _run(capsys, "robust", path, "--set", "M1", "--box", "k1=0.02",
                      "--samples", "8", "--runs", "1", "--no-progress", "--no-certify")
    checked = next(line for line in out.splitlines() if line.startswith("checked: "))
    for words in ("linearized loop stable", "nonlinear runs", "Ts1..Ts4 < 3 s",
                  "TNOISE < 5 Nm", "loop gain x2.5", "delay 4 samples"):
        assert words in checked
    assert "violation(s)" in out and "no violation found" not in out
    verdict = next(line for line in out.splitlines()
                   if line.startswith("requirements over the box: "))
    assert "(rules checked: linear stability over the box, settling, TNOISE and limit " \
           "cycles on " in verdict
    assert verdict.endswith("nonlinear runs, Mnom loop gain x2.5, Mnom delay 4 samples)")


def test_robust_verdict_says_what_it_left_out(capsys):
    rc, out, _ = _run(capsys, "robust", "designs/controllers/tuned_C2.json", "--set", "M1",
                      "--box", "k1=0.02", "--samples", "8", "--runs", "0", "--no-progress")
    assert rc == 0 and "NOT checked: settling, torque noise, limit cycles" in out
    assert "settling, TNOISE and limit cycles NOT checked (--runs 0)" in out


def _nominal_margins_python_control(ctrl, bench):
    """Smallest PM (deg) and upper GM (dB) of the loop on Mnom over the gear slopes.

    ``L = C G`` evaluated by python-control on 40000 points of the unit circle; the
    crossings by linear interpolation (the phase margin: the angle between ``L`` and -1
    at ``|L| = 1``; the gain margin: ``-1 / Re L`` where ``L`` crosses the negative real
    axis, above 1).
    """
    import control
    import numpy as np
    from robustdesign.analysis.family import PlantFamily

    C = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    w = np.logspace(0, np.log10(np.pi / bench.h), 40000)[:-1]
    pm, gm = np.inf, np.inf
    for m in PlantFamily.from_benchmark(bench, sets=("nom",)):
        L = np.asarray((C * m.discrete[0, 0])(np.exp(1j * w * bench.h))).ravel()
        lm = np.log(np.abs(L))
        for i in np.flatnonzero(lm[:-1] * lm[1:] < 0):
            t = lm[i] / (lm[i] - lm[i + 1])
            x = L[i] + t * (L[i + 1] - L[i])
            pm = min(pm, abs(np.degrees(np.angle(-x))))
        for i in np.flatnonzero((L.imag[:-1] * L.imag[1:] < 0)):
            t = L.imag[i] / (L.imag[i] - L.imag[i + 1])
            re = L.real[i] + t * (L.real[i + 1] - L.real[i])
            if re < 0 and -1 / re > 1:
                gm = min(gm, 20 * np.log10(-1 / re))
    return float(pm), float(gm)


def test_robust_margin_requirements_set_the_exit_status(capsys, bench):
    """``--min-pm`` / ``--min-gm`` / ``--min-dm`` / ``--min-disk``: a requirement above
    the nominal loop's own margin (python-control) cannot hold over a box containing the
    nominal, so the status is 1; small requirements hold, status 0."""
    from robustdesign import load_controller

    path = "designs/controllers/tuned_C2.json"
    pm, gm = _nominal_margins_python_control(load_controller(path), bench)
    base = ["robust", path, "--set", "M1", "--box", "k1=0.02", "--samples", "8", "--runs",
            "0", "--json", "--no-progress", "--no-certify"]
    rc, out, _ = _run(capsys, *base, "--min-pm", "5", "--min-gm", "1", "--min-dm", "0.1",
                      "--min-disk", "0.05")
    doc = json.loads(out)
    assert rc == 0 and all(m["met"] for m in doc["requirements"]["margins"].values())
    assert doc["requirements"]["margins"]["min_pm"]["worst"] <= pm + 1e-6
    for opt, value, words in (("--min-pm", pm + 0.5, "phase margin >= "),
                              ("--min-gm", gm + 0.5, "gain margins >= ")):
        rc, out, _ = _run(capsys, *base, opt, f"{value:.4f}")
        doc = json.loads(out)
        assert rc == 1 and any(f.startswith("margin: " + words)
                               for f in doc["requirements"]["failures"])
    for bad in ("-1", "0", "nan", "x"):
        with pytest.raises(SystemExit) as exc:
            main(["robust", path, "--min-pm", bad])
        assert exc.value.code == 2 and "--min-pm" in capsys.readouterr().err


def test_rows_without_a_limit_have_no_verdict_and_the_limit_cycle_shows_its_rule():
    """The nonlinear table: no "ok" on a row without a limit; a decaying ring above the
    limit-cycle amplitude reads "decays" (the rule is decay), a sustained one FAIL; a
    settling time at the window's length reads "never"."""
    from robustdesign.evaluation.checks import Stability
    from robustdesign.evaluation.worstcase import ModelVerdict, WorstPerformance

    def verdict(lc_pp, sustained):
        st = Stability(None, lc_pp if sustained else None, 0.9, 16.7)
        return ModelVerdict("m", {"Jm": 1.0}, "M1", {}, st, lc_pp, [])

    for sustained, word in ((False, "decays"), (True, "FAIL")):
        v = verdict(27.21e-6, sustained)
        wp = WorstPerformance("c", "M1", "M1", {"e1": (0.5, v), "Ts1": (5.0, v),
                                                "limit_cycle": (27.21e-6, v)},
                              [], v, 1, 0.1, {"Ts1": 3.0, "limit_cycle": 1e-5},
                              {"Ts1": 5.0}, 0.5)
        rows = {line.split()[0]: line.split() for line in wp.table().splitlines()[2:5]}
        assert rows["e1"] == ["e1", "[mm]", "0.5", "nominal"]          # no limit, no verdict
        assert rows["Ts1"][2:5] == ["never", "3", "FAIL"]
        assert rows["limit_cycle"][2:5] == ["27.21", "10*", word]
        assert "not decaying" in wp.table()


def test_a_stored_certificate_is_checked_and_a_tampered_one_proves_nothing(capsys, tmp_path):
    from robustdesign import load_benchmark, reference_pid
    from robustdesign.analysis.box_certificate import find_certificate

    bench = load_benchmark()
    box = UncertaintyBox.from_ranges({"k1": 0.3, "d1": 0.5}, bench, "custom")
    cert, info = find_certificate(reference_pid(bench), box, 1.0)
    assert cert is not None, info
    good = tmp_path / "pid_custom.json"
    cert.save(good)
    argv = ["robust", "pid", "--box", "k1=0.3,d1=0.5", "--samples", "8", "--runs", "0",
            "--json", "--no-progress", "--certificate"]
    rc, out, _ = _run(capsys, *argv, str(good))
    doc = json.loads(out)
    assert rc == 0 and doc["margin"]["proven"] is True and doc["margin"]["lower"] == 1.0
    assert doc["margin"]["certificate_check"]["ok"] is True
    data = json.loads(good.read_text())
    data["segments"][0]["angle"] = [a + 3.141592653589793 for a in data["segments"][0]["angle"]]
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(data))
    rc, out, _ = _run(capsys, *argv, str(bad))
    doc = json.loads(out)
    assert doc["margin"]["proven"] is False and doc["margin"]["lower"] is None
    assert "does not exclude zero" in doc["margin"]["certificate_check"]["reason"]
    table = [a for a in argv if a != "--json"]
    rc, out, err = _run(capsys, *table, str(bad))
    assert "certificate REJECTED" in out and "proven stable" not in out
    (tmp_path / "junk.json").write_text("{}")
    rc, _, err = _run(capsys, *argv, str(tmp_path / "junk.json"))
    assert rc == 2 and "--certificate:" in err and "malformed" in err
