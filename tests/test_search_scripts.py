"""The weight searches' command line (``designs/_search.py``): ``--fix`` and the starts."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "_search", Path(__file__).resolve().parents[1] / "designs" / "_search.py")
_search = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_search)           # not on sys.path: designs/ holds hinf.py, mu.py ...
arguments = _search.arguments

STARTS = {"C2": {"a": 1.0, "b": 2.0}, "C2-box": {"a": 3.0, "b": 4.0}}


def test_fix_names_the_coordinates_kept_and_start_picks_a_point():
    a, start = arguments("doc", STARTS, ["C2", "--start", "C2-box", "--fix", "b"],
                         fixable=("a", "b"))
    assert a.fix == ("b",) and start == STARTS["C2-box"]
    start["a"] = 0.0                                    # a copy, not the table's point
    assert STARTS["C2-box"]["a"] == 3.0
    a, start = arguments("doc", STARTS, ["C2"], fixable=("a", "b"))
    assert a.fix == () and start == STARTS["C2"]


def test_an_unknown_coordinate_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        arguments("doc", STARTS, ["C2", "--fix", "a,zz"], fixable=("a", "b"))
    assert e.value.code == 2 and "no coordinate zz" in capsys.readouterr().err
    with pytest.raises(SystemExit):                     # no --fix where nothing is fixable
        arguments("doc", STARTS, ["C2", "--fix", "a"])
