"""Names of a package imported on first use (PEP 562), so that a start pays only for what runs."""
from __future__ import annotations

import importlib
import sys

__all__ = ["lazy_names"]


def lazy_names(package: str, where: dict[str, str]):
    """``(__getattr__, __dir__)`` for ``package``: each name of ``where`` is imported from
    the submodule it maps to on first use, then kept as the package's attribute.

    Examples
    --------
    >>> getattr_, dir_ = lazy_names("robustdesign", {"load_benchmark": "benchmark"})
    >>> getattr_("load_benchmark").__name__, "load_benchmark" in dir_()
    ('load_benchmark', True)
    """
    def __getattr__(name: str):
        if name in where:
            value = getattr(importlib.import_module(f".{where[name]}", package), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__
