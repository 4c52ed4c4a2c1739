"""Hostile input: each case one line naming the file and the problem, exit 2.

A crash must never read as a verdict: exit 1 means "requirements not met", so
every failure of the tool (bad files, controllers that cannot be evaluated)
exits 2 with one line ``robustdesign: error: <file>: <problem>`` on stderr and
nothing on stdout.  The library raises :class:`ControllerError` for the same
inputs, so the Python API and the command line apply one set of rules.
"""
from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.io

from robustdesign import ControllerError, DiscreteController, load_controller
from robustdesign.cli import main
from robustdesign.evaluation import Evaluator

SS = {"dt": 0.0005, "A": [[0.5]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}
MAT = {"A": np.array([[0.5]]), "B": np.ones((1, 1)), "C": np.ones((1, 1)),
       "D": np.zeros((1, 1)), "Ts": 0.0005}


def _json(path, text):
    path.write_text(text)
    return path


def _mat(path, **changes):
    scipy.io.savemat(path, {**MAT, **changes})
    return path


# (file name, writer, words of the message)
HOSTILE = [
    ("int400.json", lambda p: _json(p, '{"dt": 0.0005, "num": [' + "9" * 400
                                    + '], "den": [1.0, -0.5]}'),
     "num has an integer of 400 digits, too large for a float"),
    ("deep.json", lambda p: _json(p, '{"dt": 0.0005, "num": ' + "[" * 100_000
                                  + "]" * 100_000 + ', "den": [1.0]}'),
     "nested too deeply"),
    ("ts2.mat", lambda p: _mat(p, Ts=np.array([0.0005, 0.0005])),
     "Ts must be one number, got an array of shape (1, 2)"),
    ("complex.mat", lambda p: _mat(p, A=np.array([[0.5 + 0.1j]])),
     "A has complex entries"),
    ("ts_text.mat", lambda p: _mat(p, Ts="0.0005"), "Ts must be a number"),
    ("name_number.mat", lambda p: _mat(p, name=5.0), "'name' must be text"),
    ("text_A.json", lambda p: _json(p, json.dumps(dict(SS, A="0.5"))),
     "A has a text entry ('0.5')"),
    ("text_entry.json", lambda p: _json(p, json.dumps(dict(SS, A=[["0.5"]]))),
     "A has a text entry"),
    ("bool_A.json", lambda p: _json(p, json.dumps(dict(SS, A=[[True]]))),
     "A has a boolean entry"),
    ("bool_num.json", lambda p: _json(p, '{"dt": 0.0005, "num": [true], "den": [1.0]}'),
     "num has a boolean entry"),
    ("text_dt.json", lambda p: _json(p, json.dumps(dict(SS, dt="0.0005"))),
     "'dt' must be a number"),
    ("huge.json", lambda p: _json(p, json.dumps(dict(SS, D=[[1e308]]))),
     "D has a coefficient of magnitude 1e+308, above the limit 1e+150"),
    ("huge_tf.json", lambda p: _json(p, '{"dt": 0.0005, "num": [1e308, 1e308], '
                                     '"den": [1.0, -0.5]}'),
     "num has a coefficient of magnitude 1e+308"),
    ("overflow_tf.json", lambda p: _json(p, '{"dt": 0.0005, "num": [1e150], '
                                         '"den": [1e-160, -0.5]}'),
     "overflow when divided by the leading denominator coefficient"),
    ("single.mat", lambda p: _mat(p, Ts=np.float32(5e-4)),
     "wrong sample time dt = 0.000500000023748726 s; the benchmark samples at "
     "h = 0.0005 s (they must agree to a relative 1e-12; single precision?"),
]


@pytest.mark.parametrize("name, write, words", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_file_one_line_exit_2(capsys, tmp_path, name, write, words):
    path = write(tmp_path / name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")               # no RuntimeWarning on the way
        rc = main(["evaluate", str(path), "--quick", "--no-progress"])
    out = capsys.readouterr()
    assert rc == 2 and out.out == ""
    lines = out.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"robustdesign: error: {path}")
    assert words in lines[0]


@pytest.mark.parametrize("name, write, words",
                         [h for h in HOSTILE if not h[0].startswith("single")],
                         ids=[h[0] for h in HOSTILE if not h[0].startswith("single")])
def test_hostile_file_is_a_controller_error_in_python(tmp_path, name, write, words):
    path = write(tmp_path / name)
    with pytest.raises(ControllerError) as info:
        load_controller(path)
    assert words in str(info.value) and name in str(info.value)


def test_one_set_of_rules_for_python_json_and_mat(tmp_path):
    # the same bad matrix is refused from Python, from JSON and from .mat alike
    for A, words in (([["0.5"]], "text entry"), (np.array([[0.5 + 1j]]), "complex"),
                     ([[True]], "boolean"), (np.array([[True]]), "boolean")):
        with pytest.raises(ControllerError, match=words):
            DiscreteController(A, [[1.0]], [[1.0]], [[0.0]], 0.0005)
    with pytest.raises(ControllerError, match="name must be text"):
        DiscreteController([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.0005, name=5)


@pytest.mark.parametrize("suffix", [".json", ".mat"])
def test_every_file_the_tool_writes_loads_back(tmp_path, suffix):
    gain = DiscreteController.from_tf([120.0], [1.0], 0.0005, "P only")
    assert gain.order == 0
    path = tmp_path / f"gain{suffix}"
    gain.save(path)
    if suffix == ".json":
        assert json.loads(path.read_text())["A"] == []      # as it was found
    back = load_controller(path)
    assert back.order == 0 and back.D[0, 0] == 120.0 and back.name == "P only"
    assert back.freqresp([1.0, 100.0]) == pytest.approx([120.0, 120.0])


def test_wrong_dt_in_c2_is_named_as_c2(capsys, tmp_path, pid):
    slow = DiscreteController(pid.A, pid.B, pid.C, pid.D, 0.001, "slow")
    slow.save(tmp_path / "slow_C2.json")
    rc = main(["evaluate", "pid", "--c2", str(tmp_path / "slow_C2.json"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "slow_C2.json" in err
    assert "wrong sample time dt = 0.001 s" in err


def test_same_file_as_c1_and_c2_counts_each_failure_once(capsys, tmp_path, flipped_pid):
    path = tmp_path / "flipped.json"
    flipped_pid.save(path)
    counts = []
    for argv in ([str(path)], [str(path), "--c2", str(path)]):
        assert main(["evaluate", *argv, "--json", "--no-progress"]) == 1
        counts.append(len(json.loads(capsys.readouterr().out)["requirements"]["failures"]))
    # 21 unstable models and 4 unstable checks: 25, not 26 with the file given twice
    assert counts == [25, 25]


def test_controller_name_with_newline_and_ansi_is_sanitized(capsys, tmp_path, pid):
    evil = pid.with_name("evil\nname\x1b[31m red")
    evil.save(tmp_path / "evil.json")
    assert main(["evaluate", str(tmp_path / "evil.json"), "--quick", "--no-progress"]) == 1
    out = capsys.readouterr().out
    assert "\x1b" not in out
    head = out.splitlines()[0]
    assert head.endswith("C1 = evil\\nname\\x1b[31m red, C2 = evil\\nname\\x1b[31m red  "
                         "[quick: Mnom only]")


def test_order_2500_controller_is_refused_at_once(capsys, tmp_path):
    n = 2500
    big = DiscreteController(np.diag(np.full(n, 0.5)), np.ones((n, 1)), np.ones((1, n)),
                             [[0.0]], 0.0005, "big")
    scipy.io.savemat(tmp_path / "big.mat", {k: getattr(big, k) for k in "ABCD"}
                     | {"Ts": big.dt, "name": big.name}, do_compression=True)
    assert main(["evaluate", str(tmp_path / "big.mat"), "--quick", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "big.mat: controller 'big' has order 2500; the evaluator takes orders up to 100" in err


class _Returns:
    """A controller object whose step() returns a fixed value."""

    def __init__(self, value):
        self.value = value

    def reset(self):
        pass

    def step(self, e):
        return self.value


@pytest.mark.parametrize("value, words", [("1.0", "step(e) must return one number"),
                                          (True, "step(e) must return one number"),
                                          (np.array([1.0, 2.0]), "must return one number"),
                                          (float("nan"), "step(e) returned NaN at t = 0.0000 s")])
def test_controller_object_returning_garbage_is_a_controller_error(bench, value, words):
    with pytest.raises(ControllerError, match=words.replace("(", r"\(").replace(")", r"\)")):
        Evaluator(bench, keep_signals=False).evaluate(_Returns(value), quick=True)


def test_controller_object_returning_numpy_scalars_is_accepted(bench):
    ev = Evaluator(bench, keep_signals=False).evaluate(_Returns(np.float32(0.0)), quick=True)
    assert ev.models["nom"].stable is not None                 # it ran


def test_unexpected_failure_exits_2_not_1(capsys, monkeypatch):
    # any exception inside the tool is a failure (2), never "requirements not met" (1)
    from robustdesign.evaluation import evaluator

    def boom(self, *a, **k):
        raise ZeroDivisionError("division by zero")
    monkeypatch.setattr(evaluator.Evaluator, "evaluate", boom)
    rc = main(["evaluate", "pid", "--quick", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err == ("robustdesign: error: pid: evaluation failed "
                               "(ZeroDivisionError: division by zero)\n")


def test_broken_pipe_keeps_the_verdict(tmp_path):
    # the PID misses requirements: exit 1 even when the reader goes away early
    exe = f"{sys.executable} -m robustdesign.cli"
    for reader in ("head -n1", "true"):
        proc = subprocess.run(["bash", "-c", f"set -o pipefail; {exe} evaluate pid --quick "
                               f"--no-progress | {reader} >/dev/null"],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 1, (reader, proc.stderr)
        assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr


def test_crash_in_a_fresh_process_has_no_traceback(tmp_path):
    bad = tmp_path / "deep.json"
    bad.write_text('{"dt": 0.0005, "num": ' + "[" * 100_000 + "]" * 100_000 + "}")
    proc = subprocess.run([sys.executable, "-m", "robustdesign.cli", "evaluate", str(bad)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
