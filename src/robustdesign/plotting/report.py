"""Deprecated alias of :mod:`robustdesign.plotting.comparison` (the report's comparison figures)."""


def __getattr__(name):
    import warnings

    from . import comparison

    if name in comparison.__all__:
        warnings.warn(f"robustdesign.plotting.report.{name} is deprecated: use "
                      f"robustdesign.plotting.comparison.{name}", DeprecationWarning, stacklevel=2)
        return getattr(comparison, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
