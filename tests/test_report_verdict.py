"""The report's verdict: the designs ranked by V among those that meet every
requirement and hold on the boxes, the trade-off named with the numbers of the
evaluations and margins, the requirement ratio defined, a radius map per design.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from robustdesign.report import BoxSettings, box_robustness, robustness_section  # noqa: E402
from robustdesign.report.cache import BoxCache  # noqa: E402
from robustdesign.report.collect import collect  # noqa: E402
from robustdesign.report.html import write_report  # noqa: E402
from robustdesign.report.robustness import robustness_figures  # noqa: E402
from robustdesign.report.verdict import RATIO_DEFINITION, verdict_section, verdict_text  # noqa: E402

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"
SMALL = BoxSettings(samples=16, runs=1, max_corners=0, certify=False, margins=False,
                    local_starts=1, local_iterations=1)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("verdict") / "controllers"
    d.mkdir()
    for name in ("tuned", "lmi"):
        for c in ("C1", "C2"):
            shutil.copy(SHIPPED / f"{name}_{c}.json", d / f"{name}_{c}.json")
    data = collect(d, cache=BoxCache())                  # the run's cache (conftest)
    return data, box_robustness(data, SMALL, cache=BoxCache())


def test_the_ranking_is_by_v_among_the_acceptable_designs(report):
    data, box = report
    text = verdict_text(data, box)
    good = sorted((d for d in data.designs if d.evaluation.met
                   and all(r.holds for r in box if r.design == d.name)),
                  key=lambda d: d.evaluation.V)
    assert [d.name for d in good] == ["tuned", "lmi"]          # V 123.4 < 133.3 (README)
    ranking = ", ".join(f"{i}. {d.name} (V {d.evaluation.V:.1f})"
                        for i, d in enumerate(good, start=1))
    assert ranking in text
    pid = next(d for d in data.designs if d.name == "reference PID")
    assert f"reference PID (V {pid.evaluation.V:.1f}; {len(pid.evaluation.failures)} " \
           "requirement(s) not met" in text


def test_the_trade_off_names_cost_against_delay_margin(report):
    data, box = report
    text = verdict_text(data, box)
    dm = {d.name: 1e3 * d.margins.worst()["dm"][0] for d in data.designs}
    assert dm["tuned"] < dm["lmi"]                              # 1.33 ms < 2.08 ms (README)
    assert (f"tuned has the lowest cost but a worst-case delay margin over the family of "
            f"{dm['tuned']:.2f} ms, where lmi keeps {dm['lmi']:.2f} ms") in text
    assert RATIO_DEFINITION in text


def test_the_page_shows_the_verdict_first_and_a_map_per_design(report, tmp_path):
    data, box = report
    sections = [verdict_section(data, box),
                robustness_section(box, SMALL, robustness_figures(box))]
    page = write_report(data, {}, tmp_path, sections, box=box).read_text()
    assert page.index('<h2 id="verdict">Verdict</h2>') < page.index("<h2>Costs</h2>")
    assert page.count('<h2 id="verdict">') == 1
    for stem in ("robustness_map_tuned", "robustness_map_lmi", "robustness_map_reference_pid"):
        assert (tmp_path / f"{stem}.png").is_file(), stem
    assert "The requirement ratio of a C2 over a box is" in page


def test_a_settling_time_at_its_window_reads_never(report, tmp_path):
    """The reference PID never settles Ts1 on Mnom (5.000 s, the window's length)."""
    from robustdesign.report.html import _metrics
    from robustdesign.evaluation.metrics import unit

    data, _ = report
    pid = next(d for d in data.designs if d.name == "reference PID")
    assert pid.evaluation.sets["nom"].metrics["Ts1"] == 5.0
    table = _metrics(data, unit, "nom", "m", "Mnom")
    row = next(r for r in table.rows if r[0].text == "Ts1 [s]")
    cell = row[1 + data.designs.index(pid)]
    assert cell.text == "never" and "not settled in its 5 s window" in cell.note
    tuned = row[1 + [d.name for d in data.designs].index("tuned")]
    assert tuned.text not in ("never", "5.00")


def test_the_trade_off_figure_draws_each_design_at_its_v_and_margins(report):
    """One segment per design at its V, from its proven to its found margin over M2 (the
    box analysis' own numbers), and the box itself marked at scale 1."""
    from robustdesign.report.robustness import trade_off_figure

    data, box = report
    stem, fig, caption = trade_off_figure(data, box)
    assert stem == "trade_off" and "proven stable" in caption
    ax = fig.axes[0]
    segments = [ln for ln in ax.lines if len(ln.get_xdata()) == 2 and
                ln.get_ydata()[0] == ln.get_ydata()[1]]
    m2 = {r.design: r.linear for r in box if r.box == "M2"}
    drawn = [d for d in data.designs if d.name != "reference PID"]   # named in the caption
    assert len(segments) == len(drawn) == len(m2) - 1 and "The reference PID (V" in caption
    for d, ln in zip(drawn, segments):
        lin = m2[d.name]
        right = lin.margin_upper if lin.margin_upper is not None else lin.searched_scale
        left = lin.margin_lower if lin.margin_lower is not None else right
        assert list(ln.get_ydata()) == [d.evaluation.V] * 2
        assert list(ln.get_xdata()) == [left, right]
    assert any(list(ln.get_xdata()) == [1.0, 1.0] for ln in ax.lines)    # the box itself


def test_the_pairs_at_a_glance_are_the_box_results_own_numbers(report, tmp_path):
    data, box = report
    rows = {r[0].text: r for r in verdict_section(data, box).tables[0].rows}
    for d in data.designs:
        ev = d.evaluation
        row = [c.text for c in rows[d.name]]
        assert row[1] == f"{ev.V:.1f}"
        assert row[2] == " / ".join(f"{ev.sets[s].V:.1f}" for s in ("nom", "M1", "M2"))
        for col, s in ((3, "M1"), (4, "M2")):
            r = next(r for r in box if r.design == d.name and r.box == s)
            assert row[col] == (f"{r.worst_ratio:.3f}" if r.worst_ratio < float("inf")
                                else "\u2013")
    page = write_report(data, {}, tmp_path, [verdict_section(data, box)], box=box).read_text()
    assert page.index("The pairs at a glance") < page.index("<h2>Costs</h2>")
