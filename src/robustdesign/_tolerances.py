"""Numerical tolerances shared by several modules, each named once.

``DT_RTOL`` (1e-12)
    Two sample times are the same when they agree to this, relative.
``NYQUIST_RTOL`` (1e-12)
    A frequency up to this, relative, above ``pi/h`` is still the Nyquist frequency.
``REAL_AXIS_TOL`` (1e-12)
    An eigenvalue whose imaginary part is below this lies on the real axis.
``TIE_BREAK`` (1e-12)
    Of two poles of equal modulus, the one with ``Im >= 0`` is the critical one.
``FACTOR_TOL`` (1e-12)
    Two uncertainty factors this close are equal.
``SCALE_INSET`` (1e-6)
    How far, relative, a search steps inside a destabilizing box scale.
``TINY`` (1e-300)
    A floor that keeps a divisor or a scale that may be exactly 0 from being 0.

The tolerances of one module stay in that module: the assumptions of the
rigorous certificates (``analysis.zero_exclusion``: ``LAPACK_TOL``,
``INTEGRATOR_TOL``, ``ROUNDING``, ``ROUND_UP``; ``analysis.certify.SAFETY``),
a weight's integrator and half-plane tests (``design.weights``), and so on.
This module imports nothing, so any module can use it.

Examples
--------
>>> from robustdesign._tolerances import DT_RTOL
>>> h = 5e-4
>>> abs(float(2 * h / 2) - h) <= DT_RTOL * h, abs(5.000001e-4 - h) <= DT_RTOL * h
(True, False)
"""
from __future__ import annotations

__all__ = ["DT_RTOL", "NYQUIST_RTOL", "REAL_AXIS_TOL", "TIE_BREAK", "FACTOR_TOL",
           "SCALE_INSET", "TINY"]

#: Relative gap below which two sample times are the same (a controller's ``dt`` and the
#: benchmark's ``h``; a structure's, a box's or a family's ``h``): rounding only, so a
#: sample time stored in single precision is refused.
DT_RTOL = 1e-12

#: A frequency up to this (relative) above ``pi/h`` is the Nyquist frequency: it absorbs
#: the rounding of ``pi/h`` computed in two places.
NYQUIST_RTOL = 1e-12

#: An eigenvalue of a sampled matrix with ``|Im| <`` this (absolute) is on the real axis:
#: on its negative half (or at 0) no real matrix logarithm, no ZOH inverse, exists.
REAL_AXIS_TOL = 1e-12

#: Added to the moduli of the poles with ``Im >= 0`` before the largest is picked: of a
#: conjugate pair (equal moduli) the upper one is the critical pole.
TIE_BREAK = 1e-12

#: Two uncertainty factors (dimensionless, near 1) this close are equal: a factor on a
#: model set's bound lies in the set; a factor this close to 1 is shown as nominal.
FACTOR_TOL = 1e-12

#: Relative step inside a destabilizing box scale: the search for a smaller one looks
#: strictly inside the best found so far.
SCALE_INSET = 1e-6

#: Floor of a magnitude that may be exactly 0 before it divides or scales (a division
#: guard): far below any quantity of the problem, far above the smallest normal double.
TINY = 1e-300
