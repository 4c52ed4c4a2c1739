"""``robustdesign robust`` and ``evaluate --model``: JSON keys, exit codes, bad input;
the nonlinear judgment of one model against the evaluator's own run of it.
"""
from __future__ import annotations

import json

import pytest

from robustdesign.cli import main
from robustdesign.evaluation import Evaluator, evaluate_model
from robustdesign.evaluation.worstcase import parse_factors, worst_case_performance
from robustdesign.analysis.uncertainty import UncertaintyBox, UncertaintyError

TUNED = "tests/data/overfit_tuned_C2.json"   # the tuned C2 shipped before issue 12: overfit to the ten listed models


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
    assert set(doc["margin"]) == {"lower", "upper"} and doc["margin"]["upper"] < 1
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
            "--json", "--no-progress"]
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
