"""The shipped designs' specs: one data file per method, beside the controllers it produces.

``designs/specs/<method>.py`` in the repository defines ``SPECS = {"C1": spec,
"C2": spec}``, the same form ``robustdesign design --spec FILE`` reads, with
the numbers each shipped controller of ``designs/controllers/`` was made
from and a line naming the record under ``designs/`` of how they were found.
A registered method's ``defaults()`` are these specs
(:func:`shipped_specs`).  The folder is found beside the package's source
tree (an editable install of the repository) or named by the environment
variable ``ROBUSTDESIGN_SPECS``.
"""
from __future__ import annotations

import functools
import os
import runpy
from pathlib import Path

__all__ = ["SPECS_ENV", "specs_dir", "spec_file", "shipped_specs", "shipped_value"]

#: The environment variable that names the folder of the shipped spec files.
SPECS_ENV = "ROBUSTDESIGN_SPECS"


def specs_dir() -> Path:
    """The folder of the shipped spec files (``$ROBUSTDESIGN_SPECS`` or the repository's).

    Examples
    --------
    >>> specs_dir().name
    'specs'
    """
    if os.environ.get(SPECS_ENV):
        return Path(os.environ[SPECS_ENV])
    return Path(__file__).resolve().parents[3] / "designs" / "specs"


def controllers_dir() -> Path:
    """The folder of the shipped controllers (``designs/controllers`` beside the specs).

    Examples
    --------
    >>> controllers_dir().name
    'controllers'
    """
    return specs_dir().parent / "controllers"


def spec_file(method: str) -> Path:
    """The spec file of ``method`` (it need not exist)."""
    return specs_dir() / f"{method}.py"


@functools.cache
def _namespace(path: Path) -> dict:
    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: no such spec file; the shipped specs live in the repository's "
            f"designs/specs/ (set {SPECS_ENV} to that folder), or give specs of your own "
            "(robustdesign design --spec FILE)")
    return runpy.run_path(str(path))


def shipped_specs(method: str) -> dict:
    """``{"C1": spec, "C2": spec}`` of the shipped pair of ``method`` (a new dict each call).

    Examples
    --------
    >>> specs = shipped_specs("loopshape")
    >>> sorted(specs), specs["C2"].box.name
    (['C1', 'C2'], 'M2')
    """
    path = spec_file(method)
    specs = _namespace(path).get("SPECS")
    if not (isinstance(specs, dict) and set(specs) == {"C1", "C2"}):
        raise ValueError(f"{path.name}: the file must define SPECS = {{'C1': spec, 'C2': spec}}")
    return dict(specs)


def shipped_value(method: str, name: str):
    """Another name a spec file defines (e.g. hinf's ``PARAMS``, the numbers of its weights).

    Examples
    --------
    >>> sorted(shipped_value("hinf", "PARAMS"))
    ['C1', 'C2']
    """
    ns = _namespace(spec_file(method))
    if name not in ns:
        raise KeyError(f"{spec_file(method).name} defines no {name!r}")
    return ns[name]
