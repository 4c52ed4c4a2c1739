"""The package's import graph flows one way: no two modules import each other.

Every ``import`` and ``from ... import`` of a module of ``robustdesign`` is
collected from the source, those inside functions included (a lazy import
is still a dependency), and no pair of modules (packages' ``__init__``
re-exports aside) may depend on each other.  Two such circles were found
earlier: ``benchmark/definition.py`` <-> ``plant.py`` and
``evaluation/evaluator.py`` <-> ``evaluation/tables.py``.
"""
from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src" / "robustdesign"


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, modules) -> set[str]:
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for cand in [target] + [f"{target}.{a.name}" for a in node.names]:
                if cand in modules and cand != name:
                    found.add(cand)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name in modules and a.name != name}
    return found


def test_no_two_modules_import_each_other():
    modules = _modules()
    graph = {m: _imports(m, p, modules) for m, p in modules.items()}
    plain = {m for m, p in modules.items() if p.name != "__init__.py"}
    circles = sorted((a, b) for a in plain for b in graph[a] & plain if a < b and a in graph[b])
    assert circles == []


def test_the_scan_sees_lazy_imports():
    # the evaluator imports tables inside a method: the scan must see it
    modules = _modules()
    ev = "robustdesign.evaluation.evaluator"
    assert "robustdesign.evaluation.tables" in _imports(ev, modules[ev], modules)
