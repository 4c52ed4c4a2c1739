"""``robustdesign report``: evaluate every shipped design and write the report."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..benchmark import Benchmark
from ..parallel import beside
from .collect import ReportData, collect
from .html import figure_helper, save_figures, write_report
from .robustness import (BoxSettings, box_robustness, robustness_figures, robustness_section,
                         trade_off_figure)
from .verdict import verdict_section

__all__ = ["report_figures", "build_report"]


def report_figures(data: ReportData) -> dict[str, tuple[object, str]]:
    """The report's figures: file stem -> (figure, caption), in display order."""
    from ..plotting import plot_sequence
    from ..plotting.analysis import plot_family_response
    from ..plotting.comparison import plot_controller_bode, plot_cost_terms, plot_time_responses
    from ..simulate import build_sequence

    bench = data.bench
    reference = dict(zip(bench.metrics.order, bench.cost.reference))
    fam = data.family
    figures = {
        "family_nom": (plot_family_response(fam.nominal().k1_extremes().response()),
                       "Amplitude of motor acceleration over torque for Mnom: k1_high solid, "
                       "k1_low dashed (paper, Fig. 4)"),
        "family_M1": (plot_family_response(fam.select(set="M1").k1_extremes().response(),
                                           segments=("high",)),
                      "The same for every model of M1 at k1_high (paper, Fig. 5)"),
        "family_M2": (plot_family_response(fam.select(set="M2").k1_extremes().response(),
                                           segments=("high",)),
                      "The same for every model of M2 at k1_high (paper, Fig. 6)"),
        "sequence": (plot_sequence(build_sequence(bench)),
                     "Disturbance sequence: torques on the motor (w) and the tool (v) "
                     "(paper, Fig. 7)"),
        "time_responses": (plot_time_responses(data.designs),
                           "Tool position z and motor torque u over the whole disturbance "
                           "sequence, one row per design: on Mnom with C1 (left) and on the "
                           "design's worst model of M1/M2 with C2 (right, the model named); "
                           "each column on one scale (paper, Fig. 8-9)"),
        "controllers_c2": (plot_controller_bode(data.frequency_hz, data.c2_response),
                           "Amplitude and phase of each design's C2 over frequency, up to "
                           "the Nyquist frequency (paper, Fig. 11-12)"),
        "cost_terms": (plot_cost_terms(data.designs, reference),
                       "Each term of V_nom (a metric on Mnom with C1) divided by the "
                       "reference PID's value: below 1 is better than the PID"),
    }
    import matplotlib.pyplot as plt

    for d in data.designs:
        if d.nominal_margins is None:
            continue
        # half the page wide: drawn at that size, so that the fonts stay legible
        half = plt.figure(figsize=(5.4, 4.2), layout="constrained")
        figures[f"nichols_{_slug(d.name)}"] = (
            d.nominal_margins.plot("nichols", fig=half),
            f"Nichols chart of {d.name} C2 on Mnom at k1_low and k1_high, gain-margin "
            "crossings (triangles) and crossovers (circles) marked")
    return figures


def _slug(name: str) -> str:
    """A file-name-safe form of a design name."""
    return "".join(ch if ch.isalnum() else "_" for ch in name).strip("_").lower()


def build_report(out: str | Path = "reports", designs_dir: str | Path = "designs/controllers",
                 bench: Benchmark | None = None,
                 progress: Callable[[str, int, int], None] | None = None,
                 robust: BoxSettings | None = BoxSettings(), cache=None,
                 workers: int = 1) -> Path:
    """Evaluate the designs of ``designs_dir`` and write the report to ``out``.

    ``robust`` sets the budget of the section "Robustness over the boxes"
    (:mod:`.robustness`); None leaves the section out.  ``cache`` (a
    :class:`~robustdesign.report.cache.BoxCache`) keeps that section's
    analyses and the designs' margins between runs; ``workers`` processes
    compute them.  Returns the path of ``index.html``.
    """
    import matplotlib

    matplotlib.use("Agg")
    # a second process writes half of the figures; it starts while the designs evaluate
    helper = figure_helper() if workers > 1 else None
    try:
        return _build(out, designs_dir, bench, progress, robust, cache, workers, helper)
    finally:
        if helper is not None:
            helper.shutdown(wait=True, cancel_futures=True)


def _build(out, designs_dir, bench, progress, robust, cache, workers, helper) -> Path:
    """:func:`build_report`'s work, with the figure ``helper`` (or None)."""
    import matplotlib

    data = collect(designs_dir, bench, progress, cache, workers)
    sections, results = [], []
    # with worker processes the box analyses run there while this process draws and
    # writes the figures of the evaluations (which do not depend on them)
    side = (beside(2, box_robustness, data, robust, progress, cache, workers)
            if robust is not None and workers > 1 else None)
    # every figure stays open until written (and is closed then): no warning for the count
    with matplotlib.rc_context({"figure.max_open_warning": 0}):
        saved = save_figures(report_figures(data), out, helper)
        if robust is not None:
            results = (side.result() if side is not None
                       else box_robustness(data, robust, progress, cache, workers))
            trade = [f for f in (trade_off_figure(data, results),) if f is not None]
            sections.append(robustness_section(results, robust,
                                               trade + robustness_figures(results)))
        sections.insert(0, verdict_section(data, results))
        return write_report(data, {}, out, sections, box=results, saved=saved, helper=helper)

