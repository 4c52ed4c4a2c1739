"""Shared by the tests and the doctests: every test closes the figures it left open.

A worker process runs many tests in turn; figures that one test leaves open
would count against matplotlib's limit of 20 in another (whose
``RuntimeWarning`` the suite treats as an error).
"""
import sys

import pytest


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
