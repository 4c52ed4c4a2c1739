"""``robustdesign evaluate``: the JSON document's shape, exit codes, and bad input.

The JSON shape is the specified one:
``{"definition", "V", "nom", "M1", "M2", "models", "checks", "requirements"}``,
with only "nom" and the C1 checks under ``--quick``.  Bad input exits with
status 2 and one line ``robustdesign: error: ...`` on stderr, no traceback.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from robustdesign.cli import main

METRIC_NAMES = ["e1", "e2", "e3", "e4", "e5", "e6", "e7", "e8",
                "Ts1", "Ts2", "Ts3", "Ts4", "TNOISE", "TMAX", "TRMS"]


def _run(capsys, *argv):
    rc = main(["evaluate", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def _check_set(doc):
    assert set(doc) == {"V", "metrics"} and isinstance(doc["V"], float)
    assert list(doc["metrics"]) == METRIC_NAMES
    assert all(isinstance(v, float) for v in doc["metrics"].values())


def _check_model(doc):
    assert set(doc) == {"metrics", "stable"} and isinstance(doc["stable"], bool)
    assert doc["metrics"] is None or list(doc["metrics"]) == METRIC_NAMES


def test_json_output_has_exactly_the_issue_shape(capsys, bench, pid_evaluation):
    rc, out, err = _run(capsys, "pid", "--json", "--no-progress")
    assert rc == 1 and err == ""                      # the PID misses requirements: status 1
    doc = json.loads(out)
    assert list(doc) == ["definition", "V", "nom", "M1", "M2", "models", "checks",
                         "requirements", "units", "controllers"]  # the last two added later
    assert doc["units"]["metrics"]["e1"] == "mm" and doc["units"]["metrics"]["Ts1"] == "s"
    assert doc["definition"] == "reconstructed-v1" and isinstance(doc["V"], float)
    for s in ("nom", "M1", "M2"):
        _check_set(doc[s])
    assert list(doc["models"]) == ["nom"] + [f"M{s}:{i}" for s in (1, 2) for i in range(1, 11)]
    for m in doc["models"].values():
        _check_model(m)
    assert list(doc["checks"]) == ["gain_C1", "delay_C1", "gain_C2", "delay_C2"]
    assert all(c == {"stable": True} for c in doc["checks"].values())
    req = doc["requirements"]
    assert set(req) == {"met", "failures"} and req["met"] is False
    assert req["failures"] and all(isinstance(f, str) for f in req["failures"])
    # the same document as the library's, to the bit
    assert out.strip() == pid_evaluation.to_json()


def test_quick_json_has_only_nom_and_the_c1_checks(capsys):
    rc, out, _ = _run(capsys, "pid", "--quick", "--json")
    doc = json.loads(out)
    assert list(doc) == ["definition", "V", "nom", "models", "checks", "requirements", "units",
                         "controllers"]
    assert list(doc["controllers"]) == ["C1"]
    assert doc["V"] is None
    _check_set(doc["nom"])
    assert doc["nom"]["V"] == pytest.approx(100.0, abs=0.3)
    assert list(doc["models"]) == ["nom"] and list(doc["checks"]) == ["gain_C1", "delay_C1"]
    assert rc == 1


def test_table_output_and_progress(capsys, tmp_path, pid, flipped_pid):
    c2 = tmp_path / "flipped.json"
    flipped_pid.save(c2)
    rc, out, err = _run(capsys, "pid", "--c2", str(c2), "--progress")
    assert rc == 1
    assert "evaluating [" in err and "25/25 runs" in err         # the progress indicator
    assert "C1 = reference PID, C2 = flipped PID" in out
    assert re.search(r"stability: 1/21 models stable", out)
    assert "unstable: model M2:10 (C2), diverged at t =" in out
    assert "requirements:" in out and "not met" in out


def test_controller_files_json_and_mat(capsys, tmp_path, pid, pid_evaluation):
    for suffix in (".json", ".mat"):
        path = tmp_path / f"pid{suffix}"
        pid.save(path)
        rc, out, _ = _run(capsys, str(path), "--quick", "--json")
        assert json.loads(out)["nom"] == pid_evaluation.to_dict()["nom"]


SS = {"dt": 0.0005, "A": [[0.5, 0.1], [0.0, 0.2]], "B": [[1.0], [0.0]], "C": [[1.0, 1.0]],
      "D": [[0.0]]}
BAD = [  # (file text, words in the one-line message)
    ('{"dt": 0.0005, "num": [1.0,', "malformed JSON"),
    ('{"dt": 0.0005, "num": [NaN], "den": [1.0, -0.5]}', "NaN or infinite"),
    ('{"dt": 0.001, "num": [1.0], "den": [1.0, -0.5]}', "wrong sample time dt = 0.001 s"),
    (json.dumps(dict(SS, A=[[0.5, 0.1, 0.0], [0.0, 0.2, 0.0]])), "A must be square"),
    (json.dumps(dict(SS, B=[[1.0], [0.0], [1.0]])), "shapes do not match"),
    (json.dumps(dict(SS, B=[[1.0, 0.0], [0.0, 1.0]], D=[[0.0, 0.0]])),
     "SISO controller is needed"),
    ('{"dt": 0.0005, "num": [1.0, 2.0, 3.0], "den": [1.0, -0.5]}', "improper"),
    ('{"dt": 0.0005, "num": [1.0], "den": [0.0, 1.0]}', "leading denominator coefficient"),
]


@pytest.mark.parametrize("text, words", BAD, ids=[w for _, w in BAD])
@pytest.mark.parametrize("role", ["c1", "c2"])
def test_bad_controller_exits_2_with_one_line(capsys, tmp_path, text, words, role):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    argv = [str(bad), "--quick"] if role == "c1" else ["pid", "--c2", str(bad)]
    rc, out, err = _run(capsys, *argv)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("robustdesign: error: ")
    assert words in lines[0]
    # the file is named; the dt check runs after loading and names the controller (its
    # stem when the file gives no "name")
    assert ("bad.json" if "dt =" not in words else "controller 'bad'") in lines[0]


def test_missing_controller_and_broken_definition_exit_2(capsys, tmp_path, definition_copy):
    rc, _, err = _run(capsys, str(tmp_path / "none.json"))
    assert rc == 2 and "no such controller file" in err and err.count("\n") == 1
    text = definition_copy.read_text()
    definition_copy.write_text(re.sub(r"^u_max = .*\n", "", text, flags=re.M))
    rc, _, err = _run(capsys, "pid", "--quick", "--definition", str(definition_copy))
    assert rc == 2 and err.count("\n") == 1
    assert "benchmark.toml: field 'control.u_max' is missing" in err
    definition_copy.write_text(text.replace("u_max = 20.0", 'u_max = "20"'))
    rc, _, err = _run(capsys, "pid", "--quick", "--definition", str(definition_copy))
    assert rc == 2 and "'control.u_max' must be a number, got str" in err
    (definition_copy.parent / "model_sets.csv").unlink()
    definition_copy.write_text(text)
    rc, _, err = _run(capsys, "pid", "--quick", "--definition", str(definition_copy))
    assert rc == 2 and "model_sets.csv" in err and err.count("\n") == 1


def test_fresh_process_no_traceback_and_same_json(tmp_path, pid_evaluation):
    """Through a real process: bad input gives one line and status 2; the JSON is
    bit-identical to this process's evaluation."""
    bad = tmp_path / "nan.json"
    bad.write_text('{"dt": 0.0005, "A": [[NaN]], "B": [[1]], "C": [[1]], "D": [[0]]}')
    cmd = [sys.executable, "-m", "robustdesign.cli", "evaluate"]
    proc = subprocess.run(cmd + [str(bad)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "A has NaN or infinite entries" in proc.stderr
    proc = subprocess.run(cmd + ["pid", "--json"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stdout.strip() == pid_evaluation.to_json()
