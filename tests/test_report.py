"""The benchmark report: contents, agreement with `evaluate --json`, rendering.

The browser test renders ``index.html`` in headless Chromium (Debian's
chromium + chromium-driver, installed here with apt-get when missing) and
checks every image, every table and the console.
"""
from __future__ import annotations

import contextlib
import io
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.cli import main as cli_main
from robustdesign.report.cache import BoxCache
from robustdesign.report import (BoxSettings, build_report, collect, discover_designs, report_figures,
                                 write_report)

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


def _pid(kp: float, ki: float, kd: float, tf: float, name: str) -> rd.DiscreteController:
    """A Tustin PID with derivative filter, like the reference one."""
    import control

    s = control.tf("s")
    bench = rd.load_benchmark()
    return rd.DiscreteController.from_control(
        control.c2d(kp + ki / s + kd * s / (1 + tf * s), bench.h, "tustin"), name)


@pytest.fixture(scope="module")
def designs(tmp_path_factory) -> Path:
    """Two designs: a full pair and a C1-only one (it then serves as C2 too),
    and a figure that a design script wrote for "stiff"."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = tmp_path_factory.mktemp("project") / "controllers"
    d.mkdir()
    (d.parent / "figures").mkdir()
    fig = plt.figure(figsize=(2, 2))
    fig.savefig(d.parent / "figures" / "stiff_demo.png")
    plt.close(fig)
    _pid(120, 600, 1.6, 5e-4, "stiff").save(d / "stiff_C1.json")
    _pid(100, 500, 1.5, 5e-4, "ref").save(d / "stiff_C2.json")
    _pid(80, 300, 1.2, 5e-4, "soft").save(d / "soft_C1.json")
    (d / "README.txt").write_text("not a controller")
    return d


@pytest.fixture(scope="module")
def data(designs):
    return collect(designs, cache=BoxCache())          # the run's cache (conftest)


@pytest.fixture(scope="module")
def report_dir(data, tmp_path_factory) -> Path:
    """The report as ``build_report`` writes it (collect, draw, write)."""
    import matplotlib

    matplotlib.use("Agg")
    out = tmp_path_factory.mktemp("report")
    write_report(data, report_figures(data), out)
    return out


def test_build_report_entry_point(tmp_path):
    """``build_report`` on an empty designs folder: the reference PID alone."""
    (tmp_path / "no-designs").mkdir()
    small = BoxSettings(samples=8, runs=1, max_corners=0, certify=False, margins=False,
                        local_starts=1, local_iterations=1)
    index = build_report(tmp_path / "out", tmp_path / "no-designs", robust=small)
    results = json.loads((index.parent / "results.json").read_text())
    assert list(results["designs"]) == ["reference PID"]
    assert "reference PID" in index.read_text()


def test_discovery_pairs_files(designs):
    found = dict(discover_designs(designs))
    assert sorted(found) == ["soft", "stiff"]
    assert sorted(found["stiff"]) == ["C1", "C2"] and sorted(found["soft"]) == ["C1"]


def test_report_files_written(report_dir):
    for stem in ("family_nom", "family_M1", "family_M2", "sequence", "time_responses",
                 "controllers_c2", "cost_terms", "nichols_reference_pid", "nichols_soft",
                 "nichols_stiff"):
        for ext in ("png", "svg"):
            assert (report_dir / f"{stem}.{ext}").stat().st_size > 1000
    html = (report_dir / "index.html").read_text()
    assert html.count("<table") == 8          # costs x2, metrics Mnom, M1 x2, M2, req., margins
    # the design script's figure is copied and shown
    assert (report_dir / "stiff_demo.png").is_file() and 'src="stiff_demo.png"' in html


def test_results_json_agrees_with_cli(report_dir, designs):
    results = json.loads((report_dir / "results.json").read_text())
    assert list(results["designs"]) == ["reference PID", "soft", "stiff"]
    cases = {"reference PID": ["pid"],
             "soft": [str(designs / "soft_C1.json")],
             "stiff": [str(designs / "stiff_C1.json"), "--c2", str(designs / "stiff_C2.json")]}
    for name, args in cases.items():
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            cli_main(["evaluate", *args, "--json"])
        assert results["designs"][name]["evaluation"] == json.loads(buf.getvalue()), name
    assert results["designs"]["reference PID"]["evaluation"]["nom"]["V"] == pytest.approx(
        100.0, abs=0.3)


def test_published_values_beside_ours(report_dir):
    """The paper's Table 3 row of Roberto (V = 141.4) and Table 2 TNOISE of Gutman (2.67)."""
    results = json.loads((report_dir / "results.json").read_text())
    sol = results["published"]["solution"]
    assert sol["Roberto"]["table3"]["V"] == 141.4
    assert sol["Gutman"]["table2"]["TNOISE"] == 2.67
    # eq. (20) with the definition's betas reproduces each published total to within
    # 0.06 (BENCHMARK.md, "Cost"; Roberto: 141.34 vs 141.4)
    bench = rd.load_benchmark()
    for s in sol.values():
        t = s["table3"]
        v = bench.cost.beta_nom * t["Vnom"] + bench.cost.beta_1 * t["V1"] \
            + bench.cost.beta_2 * t["V2"]
        assert abs(v - t["V"]) <= 0.06 + 1e-9


def test_figures_have_content(data):
    """Axes labelled with units; the time responses as small multiples (one row per
    design, no legend over the traces, each panel naming its design and model)."""
    import matplotlib

    matplotlib.use("Agg")
    from robustdesign.plotting.comparison import m4_points, plot_controller_bode, plot_time_responses

    names = [d.name for d in data.designs]
    fig = plot_time_responses(data.designs)
    axes = np.array(fig.axes).reshape(len(names), 4)
    for row, d in zip(axes, data.designs):
        for col, ax in enumerate(row):
            assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel()
            assert ax.get_legend() is None and len(ax.get_lines()) == 1
            model = "nom" if col < 2 else d.worst_model
            assert ax.texts[0].get_text().startswith(f"{d.name}: ")
            res = d.evaluation.models[model].result
            want = 1e3 * res.z if col % 2 == 0 else res.u
            # the signal's M4 points (the samples that draw its pixels; test_figures)
            t, y = m4_points(np.arange(want.size) * res.h, want)
            line = ax.get_lines()[0]
            np.testing.assert_array_equal(line.get_ydata(), y)
            np.testing.assert_array_equal(line.get_xdata(), t)
            assert line.get_ydata().max() == want.max() and line.get_ydata().min() == want.min()
    # each column shares one scale, so the rows compare at a glance
    assert len({ax.get_ylim() for ax in axes[:, 0]}) == 1
    fig = plot_controller_bode(data.frequency_hz, data.c2_response)
    mag, phase = fig.axes
    assert mag.get_ylabel() == "magnitude [dB]" and phase.get_xlabel() == "frequency [Hz]"
    assert [t.get_text() for t in mag.get_legend().get_texts()] == names
    # the drawn magnitude is the controller's: check one point against freqresp
    line = mag.get_lines()[0]
    f, db = line.get_xdata(), line.get_ydata()
    c = data.designs[0].c2
    assert db[100] == pytest.approx(20 * np.log10(abs(c.freqresp(2 * np.pi * f[100]))))


def _ensure_chromium() -> None:
    if Path(CHROMIUM).exists() and Path(DRIVER).exists():
        return
    if shutil.which("apt-get") is None:
        pytest.skip("chromium is missing and apt-get is not available to install it")
    print("installing Debian's chromium and chromium-driver for the browser test")
    try:
        subprocess.run(["apt-get", "update", "-qq"], check=True, capture_output=True,
                       timeout=300)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium", "chromium-driver"],
                       check=True, capture_output=True, timeout=900)
    except (subprocess.SubprocessError, OSError) as exc:
        pytest.skip(f"chromium could not be installed: {exc}")


def test_report_renders_in_headless_chromium(report_dir):
    _ensure_chromium()
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--allow-file-access-from-files"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    try:
        driver.get((report_dir / "index.html").as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.src, i.complete, i.naturalWidth])")
        assert len(images) == 11
        for src, complete, width in images:
            assert complete and width > 0, f"image did not load: {src}"
        rows = driver.execute_script(
            "return Object.fromEntries(Array.from(document.querySelectorAll('table[id]'))"
            ".map(t => [t.id, t.tBodies[0].rows.length]))")
        assert rows == {"table3": 3, "paper-table3": 4, "table2": 16, "paper-table2": 16,
                        "metrics-nom": 16, "metrics-M2": 16, "requirements": 3, "margins": 3}
        # every figure fits the page's width (no horizontal scrolling)
        page, widths = driver.execute_script(
            "return [document.body.clientWidth, Array.from(document.images).map("
            "i => i.getBoundingClientRect().width)]")
        assert all(w <= page for w in widths)
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert not errors, errors
    finally:
        driver.quit()


# -- texts from the definition, escaping, bad designs, sections ----------------------------

def test_requirement_headings_and_texts_come_from_the_definition(data):
    import dataclasses

    from robustdesign.report import render_html, requirement_columns

    bench = data.bench
    req = bench.requirements
    changed = dataclasses.replace(bench, requirements=dataclasses.replace(
        req, settle_max_nom_M1=2.5, tnoise_max=4.0, gain_factor=3.0))
    heads = [h for _, h in requirement_columns(changed)]
    assert heads[0] == "Ts < 2.5 s (Mnom, M1)" and heads[2] == "TNOISE < 4 Nm"
    assert heads[4] == "C1 gain x3" and heads[5] == "C1 delay 2 ms"
    page = render_html(dataclasses.replace(data, bench=changed), {})
    assert "Ts &lt; 2.5 s (Mnom, M1)" in page and "gain (x3)" in page
    assert "V = 0.6 V_nom + V1 + 0.3 V2" in page          # the formula, from the weights
    cost = dataclasses.replace(bench.cost, beta_2=0.5)
    assert "0.6 V_nom + V1 + 0.5 V2" in render_html(dataclasses.replace(data, bench=dataclasses.replace(bench, cost=cost)), {})


def test_names_are_escaped_by_the_template(data):
    import dataclasses

    from robustdesign.report import Section, Table, Cell, render_html

    evil = dataclasses.replace(data.designs[1], name="<script>alert(1)</script>")
    page = render_html(dataclasses.replace(data, designs=[data.designs[0], evil]), {},
                       sections=[Section("robust", "Robustness over the boxes", note="a & b",
                                         tables=[Table("boxes", "boxes", ["box"],
                                                       [[Cell("<b>1</b>")]])])])
    assert "<script>alert" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    # an added section: its title, note and table, escaped like the rest
    assert '<h2 id="robust">Robustness over the boxes</h2>' in page
    assert "a &amp; b" in page and "&lt;b&gt;1&lt;/b&gt;" in page and 'id="boxes"' in page


@pytest.fixture(scope="module")
def bad_designs(tmp_path_factory) -> Path:
    """A good design, one whose C2 is the zero controller, one with a wrong dt in C2."""
    d = tmp_path_factory.mktemp("bad") / "controllers"
    d.mkdir()
    pid = rd.reference_pid()
    pid.save(d / "good_C1.json")
    pid.save(d / "zero_C1.json")
    rd.DiscreteController.from_tf([0.0], [1.0], pid.dt, "zero").save(d / "zero_C2.json")
    pid.save(d / "slow_C1.json")
    rd.DiscreteController(pid.A, pid.B, pid.C, pid.D, 0.001, "slow").save(d / "slow_C2.json")
    return d


def test_one_bad_design_does_not_stop_the_report(bad_designs, tmp_path, capsys):
    out = tmp_path / "report"
    rc = cli_main(["report", "--designs", str(bad_designs), "--out", str(out),
                   "--box-samples", "0"])
    err = capsys.readouterr().err
    assert rc == 2                                  # bad input: said, and the report built
    errors = [ln for ln in err.splitlines() if ln.startswith("robustdesign: error:")]
    assert len(errors) == 1 and "slow_C2.json" in errors[0] and "slow_C1" not in errors[0]
    assert "wrong sample time dt = 0.001 s" in errors[0]
    assert f"designs: {bad_designs.resolve()}" in err      # where designs are looked for
    results = json.loads((out / "results.json").read_text())
    assert list(results["designs"]) == ["reference PID", "good", "zero"]
    assert "slow_C2.json" in results["skipped"]["slow"]["error"]
    zero = results["designs"]["zero"]
    assert zero["margins"] is None and "pole or zero" in zero["margin_error"]
    assert zero["evaluation"]["requirements"]["met"] is False
    page = (out / "index.html").read_text()
    assert "Designs not evaluated" in page and "slow_C2.json" in page
    assert "margins not computed" in page and str(bad_designs) in page
    assert "<td>unstable</td>" in page                    # zero's V1, V2, V: no cost


def test_report_without_the_designs_folder_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)                    # outside the repository root
    rc = cli_main(["report", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and not (tmp_path / "r").exists()
    assert "designs/controllers: no such designs folder" in err
    assert str(tmp_path / "designs" / "controllers") in err


def test_template_ships_as_package_data_and_jinja2_is_a_dependency():
    from importlib import resources

    try:
        import tomllib
    except ModuleNotFoundError:  # pragma: no cover
        import tomli as tomllib

    assert (resources.files("robustdesign.report") / "templates" / "report.html.j2").is_file()
    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert any(d.startswith("jinja2") for d in project["project"]["dependencies"])
    data = project["tool"]["setuptools"]["package-data"]["robustdesign.report"]
    assert "templates/*.j2" in data
    html = (Path(__file__).parents[1] / "src/robustdesign/report/html.py").read_text()
    assert "html.escape" not in html and "autoescape=True" in html


def test_report_records_what_it_was_computed_with(report_dir):
    """results.json and the page name the libraries, the BLAS kernel and the CPU flags,
    as numpy and threadpoolctl report them in this process."""
    from threadpoolctl import threadpool_info

    env = json.loads((report_dir / "results.json").read_text())["environment"]
    assert env["packages"]["numpy"] == np.__version__
    import scipy

    assert env["packages"]["scipy"] == scipy.__version__
    kernels = {i.get("architecture") for i in threadpool_info() if i.get("architecture")}
    assert kernels and kernels <= {b.get("architecture") for b in env["blas"]}
    flags = open("/proc/cpuinfo").read().split() if Path("/proc/cpuinfo").exists() else []
    assert ("avx2" in env["cpu"]["flags"]) == ("avx2" in flags)
    page = (report_dir / "index.html").read_text()
    assert "Computed with" in page and f"numpy {np.__version__}" in page
    assert all(f"kernel {k}" in page for k in kernels)
