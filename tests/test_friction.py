"""Friction found by a new user: each bad input is one line
``robustdesign: error: <file or option>: <problem>``, exit 2, found before any work.

"Before any work" is shown by making the work itself fail: the analysis, the design
or the report build is replaced by a function that raises, so a test passes only when
the option is refused first.
"""
from __future__ import annotations

import json

import pytest

from robustdesign.cli import main

C2 = "designs/controllers/tuned_C2.json"


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:          # argparse's own refusals
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def _one_line(err: str, where: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"robustdesign: error: {where}: "), lines[0]
    return lines[0]


@pytest.fixture
def no_work(monkeypatch):
    """Every expensive step raises: an option must be refused before it."""
    from robustdesign.analysis import robust
    from robustdesign.design import registry
    import robustdesign.report as report

    def boom(*a, **k):
        raise AssertionError("the work started before the options were checked")
    monkeypatch.setattr(robust, "robust_stability", boom)
    monkeypatch.setattr(registry, "design_pair", boom)
    monkeypatch.setattr(report, "build_report", boom)


@pytest.mark.parametrize("argv, where, words", [
    (["robust", C2, "--seed", "-1"], "--seed", "must be >= 0, got -1"),
    (["robust", C2, "--workers", "0"], "--workers", "must be >= 1, got 0"),
    (["robust", C2, "--box", ""], "--box", "names no parameter"),
    (["robust", C2, "--set", "M3"], "--set", "unknown set 'M3'; the definition's boxes are "
                                              "M1, M2"),
    (["robust", C2, "--min-dm", "-2"], "--min-dm", "must be a positive finite number"),
    (["robust", "designs"], "designs", "is a folder, not a controller file"),
    (["evaluate", "designs"], "designs", "is a folder, not a controller file"),
    (["evaluate", "pid", "--model", "k1=1.1", "--set", "M9"], "--set",
     "unknown set 'M9'; the sets are nom, M1, M2"),
    (["robust"], "controller", "missing (required)"),
    (["design", "sliding"], "--out", "missing (required)"),
    (["report", "--box-samples", "-3"], "--box-samples", "must be >= 0"),
])
def test_bad_option_is_one_line_exit_2_before_any_work(capsys, no_work, argv, where, words):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2 and out == ""
    assert words in _one_line(err, where)


def test_set_names_are_accepted_in_any_case(capsys):
    argv = ["robust", C2, "--box", "k1=0.01", "--samples", "0", "--runs", "0", "--json",
            "--no-progress"]
    docs = []
    for name in ("m1", "M1"):
        rc, out, err = _run(capsys, *argv, "--set", name)
        assert rc == 0, err
        docs.append(json.loads(out))
    assert docs[0]["set"] == docs[1]["set"] == "M1"


def test_design_refuses_an_existing_file_and_existing_designs(capsys, tmp_path, no_work):
    afile = tmp_path / "afile"
    afile.write_text("x")
    rc, _, err = _run(capsys, "design", "sliding", "--out", str(afile))
    assert rc == 2 and "is a file, not a folder" in _one_line(err, f"--out {afile}")
    (tmp_path / "sliding_C2.json").write_text("{}")
    rc, _, err = _run(capsys, "design", "sliding", "--out", str(tmp_path))
    line = _one_line(err, f"--out {tmp_path}")
    assert rc == 2 and "sliding_C2.json exist(s); give --force" in line
    assert (tmp_path / "sliding_C2.json").read_text() == "{}"          # untouched
    # with --force the folder is accepted and the design starts (here: the stand-in raises)
    rc, _, err = _run(capsys, "design", "sliding", "--out", str(tmp_path), "--force")
    assert rc == 2 and "the work started" in err


def test_a_broken_spec_file_is_named(capsys, tmp_path, no_work):
    spec = tmp_path / "my_spec.py"
    spec.write_text("raise RuntimeError('boom')\n")
    rc, _, err = _run(capsys, "design", "sliding", "--out", str(tmp_path / "out"), "--spec",
                      str(spec))
    assert rc == 2 and "the spec file failed (RuntimeError: boom)" in _one_line(err, str(spec))


def test_report_without_designs_is_refused(capsys, tmp_path, no_work):
    empty = tmp_path / "designs"
    empty.mkdir()
    (empty / "notes.txt").write_text("no designs here")
    rc, out, err = _run(capsys, "report", "--out", str(tmp_path / "r"), "--designs", str(empty))
    assert rc == 2 and out == ""
    assert "no <name>_C1.json / <name>_C2.json" in _one_line(err, f"--designs {empty}")


def test_missing_model_sets_file_says_where_it_looked(capsys, definition_copy, monkeypatch):
    (definition_copy.parent / "model_sets.csv").unlink()
    monkeypatch.chdir(definition_copy.parent)
    rc, _, err = _run(capsys, "evaluate", "pid", "--quick", "--definition", "benchmark.toml")
    line = _one_line(err, "benchmark.toml")
    assert rc == 2 and f"looked for {definition_copy.parent / 'model_sets.csv'}" in line


def test_an_unexpected_failure_names_the_input(capsys, monkeypatch):
    from robustdesign.analysis import robust

    def boom(*a, **k):
        raise RuntimeError("boom")
    monkeypatch.setattr(robust, "robust_stability", boom)
    rc, _, err = _run(capsys, "robust", C2, "--box", "k1=0.01", "--no-progress")
    assert rc == 2 and _one_line(err, C2).endswith("RuntimeError: boom")


def test_never_settled_reads_so(capsys):
    """The reference PID on Mnom: Ts1, Ts2, Ts4 stay outside the band to the window's end
    (5 s, the hand value of BENCHMARK.md's event windows), Ts3 settles at 2.549 s."""
    rc, out, _ = _run(capsys, "evaluate", "pid", "--quick", "--no-progress")
    rows = {line.split()[0]: line.split()[2] for line in out.splitlines()
            if line.startswith("Ts")}
    assert rows == {"Ts1": "never", "Ts2": "never", "Ts3": "2.549", "Ts4": "never"}
    assert "settling: Ts1 never settled within its 5 s window (limit 3 s)" in out
    assert "5.000 s" not in out
