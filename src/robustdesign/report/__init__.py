"""The benchmark report: collect evaluations, draw, write HTML and results.json."""
from .build import build_report, report_figures
from .collect import DesignEntry, ReportData, collect, discover_designs, load_published
from .html import render_html, requirement_matrix, write_report

__all__ = ["build_report", "report_figures", "DesignEntry", "ReportData", "collect",
           "discover_designs", "load_published", "render_html", "requirement_matrix",
           "write_report"]
