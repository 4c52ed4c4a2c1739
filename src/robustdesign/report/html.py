"""The static HTML report: tables of a :class:`ReportData`, its figures, a template.

The page is the jinja2 template ``templates/report.html.j2`` (autoescaped:
every value here is plain text; only the fixed headings with subscripts are
marked safe).  Its sections are template blocks, and further sections can be
passed as data (:class:`Section`), so that a new analysis adds its tables and
figures without touching the page's HTML.  The texts take their numbers from
the definition (settling limits, the noise limit, the test factors, the
model count, the cost formula); nothing is retyped here.
"""
from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from markupsafe import Markup

from ..environment import describe, summary
from ..evaluation.requirements import never_settled

__all__ = ["Cell", "Table", "Section", "requirement_columns", "requirement_matrix",
           "report_tables", "render_html", "write_report"]

#: Failure keys of the requirement matrix's columns, in order.
REQUIREMENT_KEYS = ("settling:nom_M1", "settling:M2", "tnoise", "stable", "gain_C1",
                    "delay_C1", "gain_C2", "delay_C2")

_V = {"nom": Markup("V<sub>nom</sub>"), "M1": Markup("V<sub>1</sub>"),
      "M2": Markup("V<sub>2</sub>"), "V": "V"}


@dataclass(frozen=True)
class Cell:
    """One table cell: its text, an optional CSS class and a small note below."""

    text: str
    cls: str = ""
    note: str = ""


@dataclass(frozen=True)
class Table:
    """A table of the page: ``id``, caption, headings and rows of :class:`Cell`."""

    id: str
    caption: str
    head: list
    rows: list


@dataclass(frozen=True)
class Section:
    """A section added to the page: a title, a note, tables and figures.

    ``figures`` are dicts as :func:`render_html` builds them (``stem``,
    ``src``, ``png``, ``caption``, ``links``).
    """

    id: str
    title: str
    note: str = ""
    tables: list = field(default_factory=list)
    figures: list = field(default_factory=list)


def _num(x, digits: int = 3) -> str:
    return "\u2013" if x is None else f"{x:.{digits}f}"


def _cost(x) -> str:
    """A cost, or "unstable" where a diverged run leaves none (``Evaluation.V``)."""
    return "unstable" if x is None else f"{x:.1f}"


def _cells(values) -> list[Cell]:
    return [v if isinstance(v, Cell) else Cell(str(v)) for v in values]


def requirement_columns(bench) -> list[tuple[str, str]]:
    """``(failure key, heading)`` of the requirement matrix, the limits from ``bench``.

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> [h for _, h in requirement_columns(load_benchmark())][:4]
    ['Ts < 3 s (Mnom, M1)', 'Ts < 4 s (M2)', 'TNOISE < 5 Nm', 'stable, 21 models']
    """
    req, h = bench.requirements, bench.h
    models = 1 + len(bench.model_names("M1")) + len(bench.model_names("M2"))
    delay_ms = f"{1e3 * req.delay_test_samples * h:g} ms"
    heads = (f"Ts < {req.settle_max_nom_M1:g} s (Mnom, M1)", f"Ts < {req.settle_max_M2:g} s (M2)",
             f"TNOISE < {req.tnoise_max:g} Nm", f"stable, {models} models",
             f"C1 gain x{req.gain_factor:g}", f"C1 delay {delay_ms}",
             f"C2 gain x{req.gain_factor:g}", f"C2 delay {delay_ms}")
    return list(zip(REQUIREMENT_KEYS, heads))


def requirement_matrix(entry) -> list[tuple[bool, str]]:
    """Per column of :data:`REQUIREMENT_KEYS`: (passed, failing models)."""
    cells = []
    for column in REQUIREMENT_KEYS:
        models = []
        for f in entry.evaluation.failures:
            key = f.requirement
            if key == "settling":
                key += ":M2" if f.model.startswith("M2") else ":nom_M1"
            if key == column and f.model not in models:
                models.append(f.model)
        cells.append((not models, ", ".join(models)))
    return cells


def _box_cell(r) -> Cell:
    """'holds' / 'fails' with the worst radius found (see :mod:`.robustness`)."""
    if r is None:
        return Cell("\u2013")
    if r.error is not None:
        return Cell("not analysed", "fail", r.error)
    w = r.linear.worst["radius"]
    note = f"worst radius {w.value:.6f}, requirement ratio {r.worst_ratio:.2f}"
    return Cell("holds" if r.holds else "fails", "pass" if r.holds else "fail", note)


def _costs(data, box=()) -> Table:
    """Table 3; with box results a column per box: does the C2 hold on it."""
    boxes = list(dict.fromkeys(r.box for r in box))
    by = {(r.design, r.box): r for r in box}
    rows = []
    for d in data.designs:
        ev = d.evaluation
        rows.append(_cells([d.name, f"{d.orders['C1']} / {d.orders['C2']}",
                            _cost(ev.sets["nom"].V), _cost(ev.sets["M1"].V),
                            _cost(ev.sets["M2"].V), _cost(ev.V),
                            "yes" if ev.met else f"no ({len(ev.failures)})"]
                           + [_box_cell(by.get((d.name, b))) for b in boxes]))
    return Table("table3", "Table 3 (this definition): costs per design"
                 + (" and whether each C2 holds on the uncertainty boxes (section "
                    "'Robustness over the boxes')" if boxes else ""),
                 ["design", "order C1 / C2", _V["nom"], _V["M1"], _V["M2"], "V",
                  "requirements met"] + [f"holds on the {b} box" for b in boxes], rows)


def _published_costs(pub) -> Table:
    rows = [_cells([n, str(s.get("order", "?")), _num(s["table3"]["Vnom"], 1),
                    _num(s["table3"]["V1"], 1), _num(s["table3"]["V2"], 1),
                    _num(s["table3"]["V"], 1)]) for n, s in pub["solution"].items()]
    return Table("paper-table3", "Paper, Table 3 (original definition)",
                 ["solution", "order", _V["nom"], _V["M1"], _V["M2"], "V"], rows)


def _metrics(data, units, which: str, table_id: str, caption: str) -> Table:
    """Worst metrics over a set (Mnom: C1's own) per design, with the set's cost."""
    rows = []
    for k in data.bench.metrics.order:
        row = [Cell(f"{k} [{units(k)}]")]
        for d in data.designs:
            s = d.evaluation.sets[which]
            who = "" if which == "nom" or s.worst_model is None else s.worst_model[k]
            value = None if s.metrics is None else s.metrics[k]
            window = getattr(d.evaluation, "windows", {}).get(k)
            if never_settled(value, window):
                row.append(Cell("never", note=f"{who} not settled in its {window:g} s "
                                               "window".strip()))
                continue
            row.append(Cell(_num(value, 2), note=who))
        rows.append(row)
    rows.append([Cell(_V[which])] + [Cell(_num(d.evaluation.sets[which].V, 1))
                                     for d in data.designs])
    return Table(table_id, caption, ["metric"] + [d.name for d in data.designs], rows)


def _published_metrics(pub, order, units) -> Table:
    sols = pub["solution"]
    rows = [_cells([f"{k} [{units(k)}]"] + [_num(s["table2"][k], 2) for s in sols.values()])
            for k in order]
    rows.append([Cell(_V["M1"])] + [Cell(_num(s["table3"]["V1"], 1)) for s in sols.values()])
    return Table("paper-table2", "Paper, Table 2 (original definition)",
                 ["metric"] + list(sols), rows)


def _requirements(data) -> Table:
    rows = []
    for d in data.designs:
        rows.append([Cell(d.name)] + [Cell("pass", "pass") if ok else Cell("fail: " + who, "fail")
                                      for ok, who in requirement_matrix(d)])
    return Table("requirements", "Requirement matrix (the failing models named)",
                 ["design"] + [h for _, h in requirement_columns(data.bench)], rows)


def _margins(data) -> Table:
    from .collect import MARGIN_COLUMNS, worst_margins

    labels = [label for label, _ in MARGIN_COLUMNS.values()]
    rows = []
    for d in data.designs:
        worst = worst_margins(d.margins)
        cells = [Cell(d.name, note=d.margin_error or ""), Cell(str(d.orders["C1"])),
                 Cell(str(d.orders["C2"]))]
        for label in labels:
            w = (worst or {}).get(label)
            cells.append(Cell("\u2013") if w is None else Cell(_num(w["value"], 2),
                                                               note=w["member"]))
        rows.append(cells)
    return Table("margins", "Controller orders and worst-case margins of C2 over the family "
                 "(every model x every gear slope; the member attaining each is named)",
                 ["design", "order C1", "order C2"] + labels, rows)


def _skipped(data) -> Table | None:
    if not data.skipped:
        return None
    rows = [[Cell(s.name), Cell(", ".join(f"{k}: {v}" for k, v in s.files.items())),
             Cell(s.error, "fail")] for s in data.skipped]
    return Table("skipped", "Designs that could not be evaluated (the rest of the report is "
                 "built without them)", ["design", "files", "problem"], rows)


def report_tables(data, box=()) -> dict[str, Table]:
    """Every table of the page by its template name (``box``: BoxResult list, optional)."""
    from ..evaluation.evaluator import unit

    order = data.bench.metrics.order
    return {
        "table3": _costs(data, box), "paper_table3": _published_costs(data.published),
        "metrics_nom": _metrics(data, unit, "nom", "metrics-nom",
                                "Metrics on Mnom, C1 (the terms of V_nom)"),
        "table2": _metrics(data, unit, "M1", "table2",
                           "Table 2 (this definition): worst metrics over M1, C2 (the model "
                           "attaining each named)"),
        "paper_table2": _published_metrics(data.published, order, unit),
        "metrics_M2": _metrics(data, unit, "M2", "metrics-M2",
                               "Worst metrics over M2, C2 (the model attaining each named)"),
        "requirements": _requirements(data), "margins": _margins(data),
    }


def _figure(stem: str, caption: str, src: str, png: str, svg: str | None) -> dict:
    """A figure of the page; the per-design Nichols charts go two to a row."""
    links = [("PNG", png)] + ([("SVG", svg)] if svg else [])
    return {"stem": stem, "src": src, "png": png, "caption": caption, "links": links,
            "half": stem.startswith("nichols_") or stem.endswith("_templates")}


def _design_figure_caption(design: str, stem: str) -> str:
    """A caption saying what a design script's figure shows."""
    kind = stem[len(design) + 1:]
    target, _, what = kind.partition("_")
    texts = {"templates": f"Templates of the {design.upper()} design of {target}: the plant "
                          "family's open-loop response at six design frequencies in the "
                          "Nichols plane (star: the nominal plant)",
             "nichols": f"The nominal loop of the {design.upper()} design of {target} on "
                        "Nichols charts, one per design frequency, against its bound "
                        "(shaded: forbidden region; dot: the loop at that frequency)"}
    return texts.get(what, f"{design} {kind.replace('_', ' ')}") + \
        f" (written by designs/{design}.py)"


def _environment():
    import jinja2

    return jinja2.Environment(loader=jinja2.PackageLoader("robustdesign.report", "templates"),
                              autoescape=True, trim_blocks=True, lstrip_blocks=True,
                              undefined=jinja2.StrictUndefined)


def render_html(data, figures: dict[str, str], sections: list[Section] = (),
                template: str = "report.html.j2", box=()) -> str:
    """The report page; ``figures`` maps file stem -> caption, in display order.

    ``sections`` are added after the margins (block ``extra_sections``);
    ``template`` may name a template extending ``report.html.j2``; ``box``
    (:class:`~robustdesign.evaluation.boxcheck.BoxResult` list) adds the
    "holds on the box" columns to Table 3.
    """
    from ..controller import REFERENCE_NAME
    from ..evaluation.metrics import cost_formula

    bench = data.bench
    n = len(data.designs)
    pid = next((d for d in data.designs if d.name == REFERENCE_NAME), None)
    intro = {"definition": bench.definition, "count": f"{n} design{'s' if n != 1 else ''}",
             "robust_models": len(bench.model_names("M1")) + len(bench.model_names("M2")),
             "gain": f"{bench.requirements.gain_factor:g}",
             "delay_ms": f"{1e3 * bench.requirements.delay_test_samples * bench.h:g}",
             "formula": cost_formula(bench),
             "pid_vnom": _num(pid.evaluation.nom.V if pid else None, 1),
             "designs_dir": str(data.designs_dir) or "-"}
    figs = [_figure(stem, cap, f"{stem}.svg", f"{stem}.png", f"{stem}.svg")
            for stem, cap in figures.items()]
    design_figs = []
    for name, paths in data.design_figures.items():
        for p in paths:
            svg = p.with_suffix(".svg")
            design_figs.append(_figure(p.stem, _design_figure_caption(name, p.stem),
                                       svg.name if svg.is_file() else p.name, p.name,
                                       svg.name if svg.is_file() else None))
    return _environment().get_template(template).render(
        intro=intro, tables=report_tables(data, box), skipped=_skipped(data),
        paper=data.published["source"]["paper"], sections=list(sections), figures=figs,
        design_figures=design_figs, computed_with=summary().splitlines())


def _save_figure(fig, out: Path, stem: str) -> None:
    """``stem.png`` and ``stem.svg`` in ``out``, reproducible (fixed SVG ids, no date).

    The layout engine runs for the PNG; the SVG keeps the axes where it put them
    (the same figure size and fonts), so the layout is computed once.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    with matplotlib.rc_context({"svg.hashsalt": "robustdesign"}):
        fig.savefig(out / f"{stem}.png", dpi=110)
        fig.set_layout_engine("none")
        fig.savefig(out / f"{stem}.svg", metadata={"Date": None})
    plt.close(fig)


def _with_saved_figures(sections: list[Section], out: Path, helper=None) -> list[Section]:
    """The sections with their ``(stem, figure, caption)`` entries written and linked."""
    pending = {f[0]: (f[1], f[2]) for s in sections for f in s.figures if isinstance(f, tuple)}
    save_figures(pending, out, helper)
    done = []
    for s in sections:
        figs = [_figure(f[0], f[2], f"{f[0]}.svg", f"{f[0]}.png", f"{f[0]}.svg")
                if isinstance(f, tuple) else f for f in s.figures]
        done.append(Section(s.id, s.title, s.note, s.tables, figs))
    return done


def _box_results(box) -> dict:
    """``{design: {box: {holds, worst_radius, worst_ratio, margin_lower, margin_upper}}}``."""
    out: dict = {}
    for r in box:
        entry = {"holds": r.holds, "error": r.error}
        if r.error is None:
            lin = r.linear
            entry.update(worst_radius=r.worst_radius,
                         worst_ratio=r.worst_ratio if np.isfinite(r.worst_ratio) else None,
                         margin_lower=lin.margin_lower, margin_upper=lin.margin_upper,
                         worst_parameters={k: round(v, 6) for k, v in
                                           lin.worst["radius"].factors.items()})
        out.setdefault(r.design, {})[r.box] = entry
    return out


def save_figures(figures: dict[str, tuple], out: str | Path, helper=None) -> dict[str, str]:
    """Write each ``stem -> (figure, caption)`` as PNG and SVG in ``out``; ``{stem: caption}``.

    With ``helper`` (an executor of another process, :func:`figure_helper`),
    about half of the drawing work (by the number of axes) is pickled and
    written there while this process writes the rest: the same files.  If the
    helper fails, this process writes its share too.
    """
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    items = [(stem, fig) for stem, (fig, _) in figures.items()]
    here, there = _shares(items) if helper is not None else (items, [])
    job = (helper.submit(_save_pickled, [(stem, blob) for stem, _, blob in there], str(out))
           if there else None)
    for stem, fig in here:
        _save_figure(fig, out, stem)
    if job is not None:
        try:
            job.result()
        except Exception:                # the helper failed (or died): write them here
            for stem, fig, _ in there:
                _save_figure(fig, out, stem)
        for _, fig, _ in there:
            plt.close(fig)
    return {stem: caption for stem, (_, caption) in figures.items()}


def figure_helper():
    """A process that writes figures beside this one (:func:`save_figures`); shut it down after."""
    from ..parallel import side_process

    return side_process(_warm_helper)


def _warm_helper() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401


def _shares(items) -> tuple[list, list]:
    """The figures split evenly by their number of axes, heaviest first: ``(stem, fig)``
    to write here, ``(stem, fig, pickled fig)`` for the helper (one that does not pickle
    stays here)."""
    import pickle

    here, there, load = [], [], [0, 0]
    for stem, fig in sorted(items, key=lambda it: -len(it[1].axes)):
        side = int(load[1] < load[0])
        if side:
            try:
                there.append((stem, fig, pickle.dumps(fig)))
            except Exception:            # a figure holding an unpicklable artist
                side = 0
        if not side:
            here.append((stem, fig))
        load[side] += len(fig.axes) + 1
    return here, there


def _save_pickled(share: list, out: str) -> None:
    """:func:`_save_figure` of each ``(stem, pickled figure)`` (in the helper process)."""
    import pickle

    _warm_helper()
    for stem, blob in share:
        _save_figure(pickle.loads(blob), Path(out), stem)


def write_report(data, figures: dict[str, object], out: str | Path,
                 sections: list[Section] = (), box=(), saved: dict[str, str] | None = None,
                 helper=None) -> Path:
    """Write ``index.html``, ``results.json`` and every figure as PNG and SVG.

    ``figures`` maps file stem -> (matplotlib figure, caption).  A section's
    ``figures`` may hold ``(stem, matplotlib figure, caption)`` entries: they
    are written beside the others and shown in their section.  ``box`` (the
    box checks of the C2s) adds Table 3's "holds on the box" columns and the
    ``"box"`` entry of ``results.json``.  ``saved`` names the figures
    :func:`save_figures` already wrote in ``out`` (stem -> caption), shown
    before the others; ``helper`` writes some of the figures (:func:`save_figures`).
    """
    out = Path(out)
    captions = dict(saved or {})
    captions.update(save_figures(figures, out, helper))
    sections = _with_saved_figures(sections, out, helper)
    for paths in data.design_figures.values():
        for p in paths:
            shutil.copyfile(p, out / p.name)
            if p.with_suffix(".svg").is_file():
                shutil.copyfile(p.with_suffix(".svg"), out / p.with_suffix(".svg").name)
    results = data.results()
    if box:
        results["box"] = _box_results(box)
    results["environment"] = describe()
    (out / "results.json").write_text(json.dumps(results, indent=1, allow_nan=False) + "\n")
    index = out / "index.html"
    index.write_text(render_html(data, captions, sections, box=box))
    return index
