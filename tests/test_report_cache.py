"""The report's cache of box analyses is never wrong.

Every test compares what the cache gives back against an analysis computed
without it (``check_box`` on the same controller, box and settings): an
unchanged input is read back equal to a fresh computation; a changed
controller (one coefficient, by one ulp), a changed definition file, a changed
setting and a damaged file each lead to a recomputation that equals the fresh
one, never to the stored result.  The cache lives in a temporary folder.
"""
from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from conftest import shipped_data_dir
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.evaluation.boxcheck import check_box
from robustdesign.report import BoxSettings, box_robustness, collect, robustness_section
from robustdesign.report import cache as box_cache

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"
SMALL = BoxSettings(samples=8, runs=1, max_corners=0, certify=False, margins=False,
                    local_starts=1, local_iterations=1)
#: Every part of the analysis: corners, margins and the certificate.
FULL = BoxSettings(samples=8, runs=1, max_corners=4, certify=True, margins=True,
                   local_starts=1, local_iterations=1)


@pytest.fixture(autouse=True)
def cache_dir(tmp_path, monkeypatch):
    """The user's cache folder, pointed to a temporary one."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("ROBUSTDESIGN_REPORT_CACHE", str(folder))
    return folder


def _two_parameter_boxes(path: Path) -> Path:
    """Rewrite the definition at ``path`` with two-parameter M1 and M2 boxes (k1, d1)."""
    text = path.read_text()
    for name, r_k1, r_d1 in (("M1", 0.10, 0.20), ("M2", 0.30, 0.50)):
        text = re.sub(rf"^{name} = {{.*}}$", f"{name} = {{ k1 = {r_k1}, d1 = {r_d1} }}", text,
                      count=1, flags=re.M)
    path.write_text(text)
    return path


def _sliding_designs(folder: Path) -> Path:
    folder.mkdir()
    for c in ("C1", "C2"):
        shutil.copy(SHIPPED / f"sliding_{c}.json", folder / f"sliding_{c}.json")
    return folder


@pytest.fixture
def definition(definition_copy):
    """The shipped definition with two-parameter M1 and M2 boxes (k1, d1): a fast analysis."""
    return _two_parameter_boxes(definition_copy)


@pytest.fixture
def bench(definition):
    b = rd.load_benchmark(definition)
    assert [UncertaintyBox.from_benchmark(b, s).names for s in ("M1", "M2")] == \
        [("k1", "d1")] * 2
    return b


@pytest.fixture
def designs(tmp_path):
    return _sliding_designs(tmp_path / "controllers")


@pytest.fixture(scope="module")
def unchanged(tmp_path_factory):
    """``collect`` of the PID and the sliding pair on the two-parameter definition, made
    once for the tests that change neither (each still has its own empty cache)."""
    folder = tmp_path_factory.mktemp("unchanged")
    for name in ("benchmark.toml", "model_sets.csv"):
        shutil.copy(shipped_data_dir() / name, folder / name)
    bench = rd.load_benchmark(_two_parameter_boxes(folder / "benchmark.toml"))
    return collect(_sliding_designs(folder / "controllers"), bench)


def _fresh(data, design: str, box_name: str, settings=SMALL):
    """The analysis computed without any cache: the independent reference."""
    d = next(x for x in data.designs if x.name == design)
    box = UncertaintyBox.from_benchmark(data.bench, box_name)
    return check_box(d.c2, box, box_name, settings, name=d.name)


def _same(a, b) -> bool:
    """The same analysis: every worst value and point, the margin bounds, the nonlinear worst."""
    if a.error or b.error:
        return a.error == b.error
    la, lb = a.linear, b.linear
    if la.worst.keys() != lb.worst.keys() or (la.margin_lower, la.margin_upper) != \
            (lb.margin_lower, lb.margin_upper) or la.certificate != lb.certificate:
        return False
    for q in la.worst:
        if la.worst[q].value != lb.worst[q].value or \
                not np.array_equal(la.worst[q].point, lb.worst[q].point):
            return False
    na, nb = a.nonlinear, b.nonlinear
    return na.runs == nb.runs and all(na.worst[q][0] == nb.worst[q][0] for q in na.worst)


def _rows(results, settings):
    return [[c.text for c in row]
            for row in robustness_section(results, settings).tables[0].rows]


def test_unchanged_inputs_read_back_equal_to_a_fresh_analysis(unchanged, cache_dir):
    data = unchanged
    first = box_robustness(data, FULL, cache=box_cache.BoxCache())
    assert not any(r.cached for r in first)
    assert len(list(cache_dir.glob("*.pickle"))) == len(first) == 4
    again = box_robustness(data, FULL, cache=box_cache.BoxCache())
    assert all(r.cached for r in again)
    for r, f in zip(again, first):               # read back: what the miss computed...
        assert (r.design, r.box) == (f.design, f.box) and _same(r, f)
    # ...which is check_box's analysis, computed here without any cache (sliding over M2:
    # the certificate, the margins and the loop; the PID rows take the same path)
    assert _same(again[-1], _fresh(data, "sliding", "M2", FULL))
    assert (again[-1].design, again[-1].box) == ("sliding", "M2")
    assert _rows(again, FULL) == _rows(first, FULL)
    assert again[1].linear.radius_map(n=5).radius.shape == (5, 5)   # the loop comes back too
    note = robustness_section(again, FULL).note
    assert "Read back from the cache" in note and "sliding over M2" in note
    assert "Read back" not in robustness_section(first, FULL).note


def test_one_coefficient_of_a_controller_changed_recomputes(unchanged, designs, bench):
    box_robustness(unchanged, SMALL, cache=box_cache.BoxCache())   # the same pair and box
    path = designs / "sliding_C2.json"
    doc = json.loads(path.read_text())
    field = "A" if "A" in doc else "num"
    row = doc[field][0] if field == "A" else doc[field]
    row[0] = float(np.nextafter(row[0], np.inf))        # one ulp
    path.write_text(json.dumps(doc))
    changed = collect(designs, bench)
    res = box_robustness(changed, SMALL, cache=box_cache.BoxCache())
    sliding = [r for r in res if r.design == "sliding"]
    assert sliding and not any(r.cached for r in sliding)
    assert all(r.cached for r in res if r.design != "sliding")   # the PID is unchanged
    for r in sliding:
        assert _same(r, _fresh(changed, r.design, r.box))


def test_a_changed_definition_file_recomputes(unchanged, designs, definition):
    box_robustness(unchanged, SMALL, cache=box_cache.BoxCache())   # the same definition text
    text = definition.read_text()
    m = re.search(r"^(\s*tnoise_max\s*=\s*)([0-9.eE+-]+)", text, flags=re.M)
    assert m, "the definition names tnoise_max"
    definition.write_text(text[:m.start(2)] + repr(float(m[2]) * 0.5) + text[m.end(2):])
    bench = rd.load_benchmark(definition)
    assert bench.requirements.tnoise_max == pytest.approx(0.5 * float(m[2]))
    changed = collect(designs, bench)
    res = box_robustness(changed, SMALL, cache=box_cache.BoxCache())
    assert not any(r.cached for r in res)
    for r in res:
        assert _same(r, _fresh(changed, r.design, r.box))


def test_a_changed_setting_recomputes(unchanged):
    data = unchanged
    box_robustness(data, SMALL, cache=box_cache.BoxCache())
    other = BoxSettings(samples=9, runs=1, max_corners=0, certify=False, margins=False,
                        local_starts=1, local_iterations=1)
    res = box_robustness(data, other, cache=box_cache.BoxCache())
    assert not any(r.cached for r in res)
    for r in res:
        assert _same(r, _fresh(data, r.design, r.box, other))
        assert r.linear.samples[0].shape[0] == 1 + 9          # nominal + 9 samples


@pytest.mark.parametrize("damage", ["flip", "truncate", "empty", "valid digest, bad pickle"])
def test_a_damaged_cache_file_is_named_and_recomputed(unchanged, cache_dir, damage):
    data = unchanged
    box_robustness(data, SMALL, cache=box_cache.BoxCache())
    files = sorted(cache_dir.glob("*.pickle"))
    victim = files[0]
    blob = victim.read_bytes()
    if damage == "flip":
        i = len(blob) // 2
        blob = blob[:i] + bytes([blob[i] ^ 0x01]) + blob[i + 1:]
    elif damage == "truncate":
        blob = blob[:len(blob) // 3]
    elif damage == "empty":
        blob = b""
    else:
        import hashlib

        payload = b"not a pickle"
        blob = box_cache.FORMAT + hashlib.sha256(payload).hexdigest().encode() + payload
    victim.write_bytes(blob)
    lines = []
    res = box_robustness(data, SMALL, cache=box_cache.BoxCache(notice=lines.append))
    assert len(lines) == 1 and str(victim) in lines[0] and "recomputed" in lines[0]
    assert sum(not r.cached for r in res) == 1
    for r in res:
        assert _same(r, _fresh(data, r.design, r.box))
    again = box_robustness(data, SMALL, cache=box_cache.BoxCache(notice=lines.append))
    assert all(r.cached for r in again) and len(lines) == 1   # rewritten, reads back


def test_the_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBUSTDESIGN_REPORT_CACHE", "")
    assert box_cache.folder() is None
    assert box_cache.BoxCache().get("0" * 64) is None          # disabled: nothing read
    monkeypatch.delenv("ROBUSTDESIGN_REPORT_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert box_cache.folder() == tmp_path / "xdg" / "robustdesign" / "report"
    root = Path(__file__).resolve().parents[1]
    assert root not in box_cache.folder().parents


def test_margins_of_the_designs_read_back_or_recomputed(unchanged, designs, bench):
    fresh = unchanged                 # no cache: the reference (the same pair and definition)
    lines = []
    first = collect(designs, bench, cache=box_cache.BoxCache(), workers=2,
                    progress=lambda text, *_: lines.append(text))
    assert sum("margins (computed)" in t for t in lines) == 2
    lines.clear()
    again = collect(designs, bench, cache=box_cache.BoxCache(),
                    progress=lambda text, *_: lines.append(text))
    assert sum("margins (read back from the cache)" in t for t in lines) == 2
    for a, b in ((fresh, first), (fresh, again)):
        for x, y in zip(a.designs, b.designs):
            assert x.margins.worst() == y.margins.worst()
            assert x.nominal_margins.worst() == y.nominal_margins.worst()
    path = designs / "sliding_C2.json"
    doc = json.loads(path.read_text())
    row = doc["A"][0] if "A" in doc else doc["num"]
    row[0] = float(np.nextafter(row[0], np.inf))
    path.write_text(json.dumps(doc))
    lines.clear()
    changed = collect(designs, bench, cache=box_cache.BoxCache(),
                      progress=lambda text, *_: lines.append(text))
    assert "sliding margins (computed)" in lines and \
        "reference PID margins (read back from the cache)" in lines
    # the recomputed margins are those of the changed controller, computed here directly
    from robustdesign.analysis import PlantFamily

    ref = rd.margins(rd.load_controller(path), PlantFamily.from_benchmark(bench))
    assert changed.designs[1].name == "sliding"
    assert changed.designs[1].margins.worst() == ref.worst()



def test_a_result_that_cannot_be_stored_is_named_not_an_error(cache_dir):
    lines = []
    cache = box_cache.BoxCache(notice=lines.append)
    cache.put("1" * 64, lambda: None)                      # pickle cannot store a lambda
    assert len(lines) == 1 and "cannot be stored" in lines[0]
    assert cache.get("1" * 64) is None and not list(cache_dir.glob("*.pickle"))
