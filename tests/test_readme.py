"""The README's examples run as written, each as a plain script.

Every ```python block of README.md is written to a file and run by a fresh
interpreter in an empty folder, the way a new user pastes it into a script:
no ``if __name__ == "__main__":`` guard, figures with the Agg backend.  The
long examples run with smaller budgets, the only change made to any block
(the test checks the replaced text was there): the tuner with
``budget=3000`` -> 12, the robust tuner with every budget cut and on one
worker (it then ends in the ``DesignError`` the block catches, or in a
result; the pool of two workers started from a plain script is the other
blocks'), the box analysis of the robust block with 64 samples, not 256.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)
ROBUSTDESIGN = str(Path(sys.executable).parent / "robustdesign")


def _run(args, cwd, timeout=900):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


#: The robust tuner's budgets in the README -> the test's.
ROBUST_TUNE_CUTS = {"samples=1024, runs=16": "samples=16, runs=1, max_corners=0, "
                                             "local_starts=1, local_iterations=1",
                    "rounds=6": "rounds=1",
                    "budget=2000": "budget=8", "round_budget=800": "round_budget=8",
                    "polish=(2500, 0.07)": "polish=None",
                    'backend="local", workers=2)': 'backend="local", workers=1)'}
#: The robust analysis block's samples -> the test's.
ROBUST_CUTS = {"robust_stability(c2, box, samples=256, seed=0)":
               "robust_stability(c2, box, samples=64, seed=0)"}


def test_the_readme_has_its_examples():
    assert len(BLOCKS) == 7
    assert any("UncertaintyBox.from_model(" in b for b in BLOCKS)
    assert sum("tune(" in b and "budget=3000" in b for b in BLOCKS) == 1
    assert sum("tune_robust(" in b for b in BLOCKS) == 1
    assert any("registry.design_pair(" in b for b in BLOCKS)
    assert any("robust_stability(" in b for b in BLOCKS)


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_readme_python_block_runs_as_a_script(tmp_path, i):
    code = BLOCKS[i]
    if "budget=3000" in code:
        assert code.count("budget=3000") == 1
        code = code.replace("budget=3000", "budget=12")
    cuts = ROBUST_TUNE_CUTS if "tune_robust(" in code else \
        ROBUST_CUTS if "robust_stability(c2, box, samples=256" in code else {}
    for old, new in cuts.items():
        assert code.count(old) == 1, old
        code = code.replace(old, new)
    script = tmp_path / f"example_{i}.py"
    script.write_text(code)
    proc = _run([sys.executable, str(script)], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and "bootstrapping" not in proc.stderr
    if "tune(" in code:
        assert (tmp_path / "tuned_C1.json").is_file()
        assert "direct tuning of C1" in proc.stdout
        assert re.search(r"^tune C1: \d+ generations?, 12 evaluations", proc.stderr, re.M)
    if "design_pair(" in code:
        assert "True" in proc.stdout                 # the design's verify() holds
    if "evaluate(" in code:
        assert "requirements:" in proc.stdout and (tmp_path / "C1.mat").is_file()
    if "tune_robust(" in code:
        assert ("robust tuning failed: robust tuning:" in proc.stdout
                or "robust tuning," in proc.stdout)
    if "robust_stability(" in code and "from_benchmark(" in code:
        assert "robust stability of 'reference PID' over box 'M2'" in proc.stdout
        assert "nonlinear worst case" in proc.stdout and (tmp_path / "radius_map.png").is_file()
    if "from_model(" in code:        # the worked example: the numbers it states
        assert re.search(r"^P +yes +-inf +11\.00 +39\.28 ", proc.stdout, re.M)
        assert "robust stability of 'lead' over box 'servo'" in proc.stdout
        m = re.search(r"^tuned C1 on the user's cost .*: ([0-9.]+) -> ([0-9.]+);.* verified: True$",
                      proc.stdout, re.M)
        assert m and float(m[1]) == pytest.approx(0.054, abs=5e-4) and \
            float(m[2]) == pytest.approx(0.013, abs=5e-4)
        assert re.search(r"closed-loop spectral radius +0\.998\d+ .* k=60 c=0\.005",
                         proc.stdout)
        assert re.search(r"upper 1\.3\d", proc.stdout)
        assert re.search(r"proven stable over the servo box \(margin >= 1\.3\d+\)", proc.stdout)
        assert proc.stdout.count("verified: True") == 6   # hinf, loopshape, qft, tuned, mu, held
        assert re.search(r"^order 6: worst radius 0\.9997\d+ over box servo .* verified: True$",
                         proc.stdout, re.M)
        assert re.search(r"^proven stable over the servo box \(margin >= 1\.3\d+\)$",
                         proc.stdout, re.M)
        assert re.search(r"^mu = 0\.71\d+ \(upper bound", proc.stdout, re.M)   # mu 0.716
    for figure in re.findall(r'savefig\("([^"]+)"\)', code):
        assert (tmp_path / figure).is_file(), figure


def test_readme_tune_block_runs_without_a_script_file(tmp_path):
    """As in a notebook or ``python -c``: ``__main__`` has no file to re-import."""
    code = next(b for b in BLOCKS if "tune(" in b).replace("budget=3000", "budget=12")
    proc = _run([sys.executable, "-c", code], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "tuned_C1.json").is_file()


def test_shipped_design_figures_are_legible_at_page_width():
    """The QFT script's figures: PNG at least 1000 px wide (the page is 1200 px; the
    templates, shown half the page wide, 590 px), an SVG beside each, legends in Hz."""
    from PIL import Image

    figures = sorted((ROOT / "designs" / "figures").glob("*.png"))
    assert figures
    for png in figures:
        width = 590 if png.stem.endswith("_templates") else 1000
        assert Image.open(png).size[0] >= width, png.name
        svg = png.with_suffix(".svg")
        assert svg.is_file(), svg.name
        assert "rad/s" not in svg.read_text()


def test_readme_mat_commands_are_real(tmp_path):
    """The README says how to make C1.mat; `evaluate C1.mat --quick` then runs."""
    lines = [ln.split("#")[0].strip() for ln in README.splitlines() if "C1.mat" in ln
             and ln.strip().startswith(".venv/bin/")]
    assert len(lines) == 2 and "save('C1.mat')" in lines[0]
    make = lines[0].replace(".venv/bin/python", sys.executable)
    proc = _run(["bash", "-c", make], tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = _run([ROBUSTDESIGN, *lines[1].split()[1:], "--no-progress"], tmp_path)
    assert proc.returncode == 1, proc.stderr                    # the PID misses requirements
    assert "C1 = reference PID" in proc.stdout and "[quick: Mnom only]" in proc.stdout


def test_version_and_help(capsys):
    from robustdesign import __version__
    from robustdesign.cli import main

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out == f"robustdesign {__version__}\n"
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "later floors" not in text and "evaluate" in text and "report" in text


def test_evaluation_subpackage_and_function_do_not_clash():
    import robustdesign
    import robustdesign.evaluation.metrics as metrics
    from robustdesign.evaluation import Evaluation

    assert callable(robustdesign.evaluate) and robustdesign.evaluate.__module__ == \
        "robustdesign.evaluation.evaluator"
    assert callable(metrics.set_cost) and metrics.__name__ == "robustdesign.evaluation.metrics"
    assert isinstance(robustdesign.evaluate(robustdesign.reference_pid(), quick=True), Evaluation)
    assert "robustdesign.evaluation" in README and "robustdesign.evaluate`" in README


def test_the_benchmark_paper_is_cited_by_its_title():
    """Moberg and Öhr, IFAC 2005 (not the later multivariable benchmark of Moberg, Öhr
    and Gunnarsson); nothing cites the seed file, which is not in the repository."""
    title = "Robust control of a flexible manipulator arm: a benchmark problem"
    published = (ROOT / "src/robustdesign/report/data/published.toml").read_text()
    for text in (README, published):
        assert title in " ".join(text.replace("#", " ").split())
        assert "multivariable nonlinear" not in text and "seed/" not in text
        assert "Gunnarsson" not in text


def _design_rows() -> dict[str, list[str]]:
    """The README's design table: ``{design: [cells]}``."""
    head = "| design | order C1 / C2 | V_nom | V1 | V2 | V | requirements |"
    lines = README.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith(head))
    rows = {}
    for ln in lines[i + 2:]:
        if not ln.startswith("|"):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def test_the_readme_design_table_is_the_shipped_report():
    """Every figure of the README's design table is the one in ``reports/results.json``
    (the report ``make report`` wrote and the repository ships), as it rounds them."""
    import json

    results = json.loads((ROOT / "reports" / "results.json").read_text())
    rows = _design_rows()
    assert set(rows) == set(results["designs"])
    for name, d in results["designs"].items():
        ev, box = d["evaluation"], results["box"][name]
        failed = len(ev["requirements"]["failures"])
        pm, dm = d["margins"]["PM [deg]"]["value"], d["margins"]["DM [ms]"]["value"]

        def holds(s):
            return (f"{'holds' if box[s]['holds'] else 'fails'} "
                    f"({box[s]['worst_radius']:.6f})")

        expected = [f"{d['orders']['C1']} / {d['orders']['C2']}", f"{ev['nom']['V']:.1f}",
                    f"{ev['M1']['V']:.1f}", f"{ev['M2']['V']:.1f}", f"{ev['V']:.1f}",
                    "all met" if ev["requirements"]["met"] else f"{failed} not met",
                    holds("M1"), holds("M2"), f"{pm:.1f} deg / {dm:.2f} ms"]
        assert rows[name] == expected, name
