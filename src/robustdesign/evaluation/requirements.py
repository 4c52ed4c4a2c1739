"""The benchmark's requirement rules and design targets, read from the definition, once.

The paper's section 7 (BENCHMARK.md "Requirements" and "Cost"; the numbers
live in ``benchmark.toml``'s ``[requirements]`` and ``[cost]``):

* settling time of every disturbance event at most ``settle_max_nom_M1`` in
  the band ``band_nom_M1`` on Mnom and M1, ``settle_max_M2`` in ``band_M2``
  on M2;
* torque noise ``TNOISE`` below ``tnoise_max`` on every model;
* Mnom stable with the loop gain times ``gain_factor`` and with the delay
  ``delay_test_samples`` samples (both controllers);
* the design targets: C1 minimizes ``V_nom``, C2 minimizes
  ``beta_1 V_1 + beta_2 V_2``.

The evaluator, the tuner's objective and the design scripts all read them
from here.
"""
from __future__ import annotations

from typing import Mapping

from ..benchmark import Benchmark

__all__ = ["settle_limit", "settle_band", "settle_names", "settle_windows", "settle_text",
           "never_settled", "WINDOW_TOL",
           "stability_tests", "violation",
           "target_cost", "target_sets"]


def _is_m2(model: str) -> bool:
    return model.startswith("M2")


def settle_limit(bench: Benchmark, model: str) -> float:
    """Largest settling time (s) allowed on ``model`` ("nom", "M1:3", "M2:1", ...).

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> b = load_benchmark()
    >>> settle_limit(b, "nom"), settle_limit(b, "M2:4")
    (3.0, 4.0)
    """
    req = bench.requirements
    return req.settle_max_M2 if _is_m2(model) else req.settle_max_nom_M1


def settle_band(bench: Benchmark, model: str) -> float:
    """The settling band (m) on ``model``.

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> settle_band(load_benchmark(), "M1:2")
    0.0001
    """
    req = bench.requirements
    return req.band_M2 if _is_m2(model) else req.band_nom_M1


def settle_names(bench: Benchmark) -> list[str]:
    """The settling-time metrics of the sequence's events ("Ts1", ...).

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> settle_names(load_benchmark())
    ['Ts1', 'Ts2', 'Ts3', 'Ts4']
    """
    return [e.settle for e in bench.sequence.events if e.settle]


def settle_windows(bench: Benchmark) -> dict[str, float]:
    """Each settling metric's window length (s): the value of a run that never settled.

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> settle_windows(load_benchmark())["Ts1"]
    5.0
    """
    return {e.settle: (e.stop - e.start) * bench.h for e in bench.sequence.events if e.settle}


#: A settling time this close to its window's length (s) is the window itself: the run
#: never entered the band (``metrics.settling_time`` returns the window then; the
#: tolerance absorbs the float sum of sample times that makes it).
WINDOW_TOL = 1e-9


def never_settled(value, window) -> bool:
    """``value`` is a settling time equal to its ``window`` (within :data:`WINDOW_TOL`):
    the run never settled.  ``window`` None (no window known): False.

    Examples
    --------
    >>> never_settled(5.0, 5.0), never_settled(4.9, 5.0), never_settled(5.0, None)
    (True, False, False)
    """
    return window is not None and value is not None and value >= window - WINDOW_TOL


def settle_text(name: str, value: float, window: float | None, limit: float) -> str:
    """A settling time against its limit: ``"Ts2 = 3.210 s >= 3 s"``, or "never settled".

    :func:`~robustdesign.evaluation.metrics.settling_time` gives the window's
    length to a run that is still outside the band at the window's end.

    Examples
    --------
    >>> settle_text("Ts2", 3.2099, 5.0, 3.0)
    'Ts2 = 3.210 s >= 3 s'
    >>> settle_text("Ts1", 5.0, 5.0, 3.0)
    'Ts1 never settled within its 5 s window (limit 3 s)'
    """
    if never_settled(value, window):
        return f"{name} never settled within its {window:g} s window (limit {limit:g} s)"
    return f"{name} = {value:.3f} s >= {limit:g} s"


def stability_tests(bench: Benchmark) -> dict[str, tuple[float, int | None]]:
    """The stability tests on Mnom as ``name -> (loop gain, delay samples or None)``.

    ``None`` is the benchmark's own measurement delay.

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> stability_tests(load_benchmark())
    {'gain': (2.5, None), 'delay': (1.0, 4)}
    """
    req = bench.requirements
    return {"gain": (req.gain_factor, None), "delay": (1.0, req.delay_test_samples)}


def violation(bench: Benchmark, metrics: Mapping[str, Mapping[str, float]],
              margin: float = 0.0, start: float = 0.0) -> float:
    """Sum of the relative violations of the settling and TNOISE limits.

    ``sum max(0, Ts / limit - 1 + margin) + max(0, TNOISE / tnoise_max - 1 +
    margin)`` over the models in ``metrics`` (name -> metrics); 0 when every
    limit holds with the relative ``margin``.  The sum is accumulated onto
    ``start`` (other violations counted before, in that order).

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> m = {"Ts1": 3.3, "Ts2": 1.0, "Ts3": 1.0, "Ts4": 1.0, "TNOISE": 4.0}
    >>> round(violation(load_benchmark(), {"nom": m}), 6)
    0.1
    """
    names, tmax = settle_names(bench), bench.requirements.tnoise_max
    out = float(start)
    for model, m in metrics.items():
        limit = settle_limit(bench, model)
        out += sum(max(0.0, m[t] / limit - 1.0 + margin) for t in names)
        out += max(0.0, m["TNOISE"] / tmax - 1.0 + margin)
    return out


def target_sets(target: str) -> tuple[str, ...]:
    """The model sets a controller's cost is taken over: ("nom",) or ("M1", "M2").

    Examples
    --------
    >>> target_sets("C2")
    ('M1', 'M2')
    """
    if target not in ("C1", "C2"):
        raise ValueError(f"target must be 'C1' or 'C2', got {target!r}")
    return ("nom",) if target == "C1" else ("M1", "M2")


def target_cost(bench: Benchmark, target: str, V: Mapping[str, float]) -> float:
    """The design target's cost: ``V_nom`` (C1) or ``beta_1 V_1 + beta_2 V_2`` (C2).

    ``V`` maps set names to their costs.

    Examples
    --------
    >>> from robustdesign.benchmark import load_benchmark
    >>> target_cost(load_benchmark(), "C2", {"M1": 10.0, "M2": 20.0})
    16.0
    """
    if target_sets(target) == ("nom",):
        return V["nom"]
    return bench.cost.beta_1 * V["M1"] + bench.cost.beta_2 * V["M2"]
