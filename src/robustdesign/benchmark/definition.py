"""The benchmark definition: typed objects loaded from ``benchmark.toml``.

Every number of the benchmark lives in the shipped data files
(``data/benchmark.toml`` and ``data/model_sets.csv``, copies of
``shared/benchmark``); this module reads and validates them and nothing else.
A missing or wrongly typed field raises :class:`DefinitionError` naming the
field and the file.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

#: The gear curve's tabulated torques must continue its slopes to this (relative to
#: ``max(1, |torque|)``).
CONTINUITY_RTOL = 1e-9
#: ``plant.Td`` must equal ``control.delay_samples * control.h`` to this (s).
DELAY_TOL = 1e-12

#: The shipped copy of the definition (``benchmark.toml``, ``model_sets.csv``, ``BENCHMARK.md``).
DATA = Path(__file__).resolve().parent / "data"

__all__ = [
    "DefinitionError",
    "PlantParameters",
    "GearCurve",
    "ControlSpec",
    "NoiseSpec",
    "Event",
    "SequenceSpec",
    "MetricsSpec",
    "CostSpec",
    "Requirements",
    "ReferenceControllerSpec",
    "ModelFactors",
    "UncertaintySpec",
    "Benchmark",
    "load_benchmark",
]

#: Parameters of the plant section, in the order of the paper's Table 1.
PLANT_FIELDS = ("Jm", "Ja1", "Ja2", "Ja3", "k2", "k3", "d1", "d2", "d3",
                "fm", "fa1", "fa2", "fa3", "n", "l1", "l2", "l3", "Td")
#: Factor columns of ``model_sets.csv``.
FACTOR_FIELDS = ("Jm", "Ja1", "Ja2", "Ja3", "k1", "k2", "k3",
                 "d1", "d2", "d3", "fm", "fa")
EVENT_KINDS = ("step", "release", "pulse", "chirp")


class DefinitionError(ValueError):
    """A benchmark definition file is missing a field or has a wrong one."""


class _Reader:
    """Typed access to one TOML table, with errors that name field and file."""

    def __init__(self, table: Any, where: str, file: str):
        if not isinstance(table, dict):
            raise DefinitionError(f"{file}: [{where}] must be a table")
        self.table, self.where, self.file = table, where, file

    def _fail(self, key: str, what: str) -> DefinitionError:
        return DefinitionError(f"{self.file}: field '{self.where}.{key}' {what}")

    def raw(self, key: str) -> Any:
        if key not in self.table:
            raise self._fail(key, "is missing")
        return self.table[key]

    def number(self, key: str, positive: bool = False) -> float:
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self._fail(key, f"must be a number, got {type(value).__name__}")
        if not math.isfinite(value):
            raise self._fail(key, "must be finite")
        if positive and value <= 0:
            raise self._fail(key, f"must be positive, got {value}")
        return float(value)

    def integer(self, key: str, minimum: int = 0) -> int:
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self._fail(key, f"must be an integer, got {type(value).__name__}")
        if value < minimum:
            raise self._fail(key, f"must be >= {minimum}, got {value}")
        return value

    def string(self, key: str) -> str:
        value = self.raw(key)
        if not isinstance(value, str):
            raise self._fail(key, f"must be a string, got {type(value).__name__}")
        return value

    def numbers(self, key: str, length: int | None = None) -> tuple[float, ...]:
        value = self.raw(key)
        if not isinstance(value, list) or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise self._fail(key, "must be a list of numbers")
        if length is not None and len(value) != length:
            raise self._fail(key, f"must have {length} entries, got {len(value)}")
        if not all(math.isfinite(v) for v in value):
            raise self._fail(key, "must hold finite numbers")
        return tuple(float(v) for v in value)

    def sub(self, key: str) -> "_Reader":
        return _Reader(self.raw(key), f"{self.where}.{key}", self.file)


@dataclass(frozen=True)
class PlantParameters:
    """Physical parameters of the four-mass model (paper, Table 1), SI units."""

    Jm: float
    Ja1: float
    Ja2: float
    Ja3: float
    k2: float
    k3: float
    d1: float
    d2: float
    d3: float
    fm: float
    fa1: float
    fa2: float
    fa3: float
    n: float
    l1: float
    l2: float
    l3: float
    Td: float


@dataclass(frozen=True)
class GearCurve:
    """Piecewise-linear, odd gear torque ``g(delta)`` (reconstructed shape).

    Segment ``i`` covers ``breakpoints[i] <= |delta| < breakpoints[i+1]`` with
    slope ``slopes[i]`` and starts at torque ``torque_at_breakpoints[i]``.
    """

    k1_low: float
    k1_high: float
    k1_pos: float
    slopes: tuple[float, ...]
    breakpoints: tuple[float, ...]
    torque_at_breakpoints: tuple[float, ...]

    def torque(self, delta):
        """Gear torque ``g(delta)`` in Nm for a deflection in rad (array-aware).

        Examples
        --------
        >>> gear = load_benchmark().gear
        >>> round(float(gear.torque(0.064)), 4), round(float(gear.torque(-0.01)), 4)
        (3.068, -0.167)
        """
        import numpy as np

        d = np.asarray(delta, dtype=float)
        a = np.abs(d)
        i = np.searchsorted(self.breakpoints, a, side="right") - 1
        tq = (np.asarray(self.torque_at_breakpoints)[i]
              + np.asarray(self.slopes)[i] * (a - np.asarray(self.breakpoints)[i]))
        return np.sign(d) * tq

    def scaled(self, factor: float) -> "GearCurve":
        """The curve with every torque and slope scaled (the ``k1`` factor)."""
        return GearCurve(self.k1_low * factor, self.k1_high * factor, self.k1_pos,
                         tuple(s * factor for s in self.slopes), self.breakpoints,
                         tuple(t * factor for t in self.torque_at_breakpoints))


@dataclass(frozen=True)
class ControlSpec:
    """The sampled control loop (paper, section 8)."""

    h: float
    delay_samples: int
    u_max: float


@dataclass(frozen=True)
class NoiseSpec:
    """Measurement noise: ``default_rng(seed).standard_normal(N) * sigma``."""

    kind: str
    sigma: float
    seed: int


@dataclass(frozen=True)
class Event:
    """One disturbance event; it owns the window ``[start, stop)`` in samples."""

    metric: str
    channel: str
    kind: str
    start: int
    stop: int
    amplitude: float
    settle: str | None = None
    active: int | None = None


@dataclass(frozen=True)
class SequenceSpec:
    """The disturbance sequence (reconstructed)."""

    n_samples: int
    rest: tuple[int, int]
    chirp_f0: float
    chirp_f1: float
    pulse_samples: int
    events: tuple[Event, ...]


@dataclass(frozen=True)
class MetricsSpec:
    """Names and constants of the fifteen metrics."""

    order: tuple[str, ...]
    settle_final_samples: int
    limit_cycle_window: tuple[int, int]
    limit_cycle_ref_window: tuple[int, int]
    limit_cycle_max: float
    limit_cycle_decay: float


@dataclass(frozen=True)
class CostSpec:
    """Cost weights: ``V_set = gamma sum e_i / r_i`` (eq. 17-19), ``V`` (eq. 20)."""

    gamma: float
    reference: tuple[float, ...]
    beta_nom: float
    beta_1: float
    beta_2: float


@dataclass(frozen=True)
class Requirements:
    """Hard requirements of section 7 of the paper."""

    settle_max_nom_M1: float
    band_nom_M1: float
    settle_max_M2: float
    band_M2: float
    tnoise_max: float
    gain_factor: float
    delay_test_samples: int


@dataclass(frozen=True)
class ReferenceControllerSpec:
    """The reference PID (reconstructed stand-in), continuous and Tustin form."""

    Kp: float
    Ki: float
    Kd: float
    Tf: float
    num_z: tuple[float, ...]
    den_z: tuple[float, ...]


@dataclass(frozen=True)
class ModelFactors:
    """Multiplicative factors of one perturbed model (a row of model_sets.csv)."""

    set: str
    model: int
    factors: dict[str, float] = field(hash=False)

    @property
    def name(self) -> str:
        """``"M1:3"`` style name."""
        return f"{self.set}:{self.model}"


@dataclass(frozen=True)
class UncertaintySpec:
    """The uncertainty box of one model set (``[uncertainty]``, BENCHMARK.md).

    ``half_ranges[f] = r`` puts the factor ``f`` (a column of
    ``model_sets.csv``) in ``[1 - r, 1 + r]``; factors not named stay at 1.

    Examples
    --------
    >>> spec = load_benchmark().uncertainty["M2"]
    >>> spec.set, spec.half_ranges["k1"], spec.bounds("Jm")
    ('M2', 0.3, (0.9, 1.1))
    """

    set: str
    half_ranges: dict[str, float] = field(hash=False)

    def bounds(self, factor: str) -> tuple[float, float]:
        """``(1 - r, 1 + r)`` of one factor (``(1, 1)`` when it is not uncertain)."""
        r = self.half_ranges.get(factor, 0.0)
        return 1.0 - r, 1.0 + r


@dataclass(frozen=True)
class Benchmark:
    """The whole benchmark definition; build plants with :meth:`model`."""

    name: str
    definition: str
    plant: PlantParameters
    gear: GearCurve
    control: ControlSpec
    noise: NoiseSpec
    sequence: SequenceSpec
    metrics: MetricsSpec
    cost: CostSpec
    requirements: Requirements
    reference_controller: ReferenceControllerSpec
    model_sets: dict[str, tuple[ModelFactors, ...]] = field(hash=False)
    #: set name -> its uncertainty box (empty when the definition has no [uncertainty])
    uncertainty: dict[str, UncertaintySpec] = field(default_factory=dict, hash=False)

    def model_names(self, which: str = "all") -> list[str]:
        """Names of the models: ``"nom"``, ``"M1"``, ``"M2"`` or ``"all"``.

        Examples
        --------
        >>> load_benchmark().model_names("M1")[:3]
        ['M1:1', 'M1:2', 'M1:3']
        >>> len(load_benchmark().model_names())
        21
        """
        if which == "nom":
            return ["nom"]
        if which in self.model_sets:
            return [m.name for m in self.model_sets[which]]
        if which == "all":
            return ["nom"] + [m.name for s in self.model_sets.values() for m in s]
        raise KeyError(f"unknown model set {which!r}; use 'nom', "
                       f"{', '.join(repr(s) for s in self.model_sets)} or 'all'")

    def factors(self, name: str) -> dict[str, float]:
        """Factors of model ``name`` (all ones for ``"nom"``)."""
        if name == "nom":
            return {f: 1.0 for f in FACTOR_FIELDS}
        set_name, _, idx = name.partition(":")
        for m in self.model_sets.get(set_name, ()):
            if str(m.model) == idx:
                return dict(m.factors)
        raise KeyError(f"unknown model {name!r}; models are 'nom', 'M1:1'..'M1:10', "
                       "'M2:1'..'M2:10'")

    @property
    def h(self) -> float:
        """Sample time in s."""
        return self.control.h


def _plant(r: _Reader) -> PlantParameters:
    return PlantParameters(**{k: r.number(k, positive=True) for k in PLANT_FIELDS})


def _gear(r: _Reader) -> GearCurve:
    segments = r.integer("segments", minimum=1)
    gear = GearCurve(
        r.number("k1_low", True), r.number("k1_high", True), r.number("k1_pos", True),
        r.numbers("slopes", segments), r.numbers("breakpoints", segments),
        r.numbers("torque_at_breakpoints", segments))
    bp, tq, sl = gear.breakpoints, gear.torque_at_breakpoints, gear.slopes
    if bp[0] != 0.0 or tq[0] != 0.0 or any(b >= c for b, c in zip(bp, bp[1:])):
        raise DefinitionError(f"{r.file}: field '{r.where}.breakpoints' must start at 0 "
                              "and increase (torque 0 at 0)")
    for i in range(segments - 1):
        expected = tq[i] + sl[i] * (bp[i + 1] - bp[i])
        if abs(expected - tq[i + 1]) > CONTINUITY_RTOL * max(1.0, abs(expected)):
            raise DefinitionError(
                f"{r.file}: field '{r.where}.torque_at_breakpoints' is not continuous at "
                f"segment {i + 1}: {tq[i + 1]} given, {expected} from the slopes")
    if (sl[0], sl[-1], bp[-1]) != (gear.k1_low, gear.k1_high, gear.k1_pos):
        raise DefinitionError(f"{r.file}: '{r.where}' slopes/breakpoints disagree with "
                              "k1_low, k1_high, k1_pos")
    return gear


def _events(r: _Reader, n_samples: int) -> tuple[Event, ...]:
    raw = r.raw("event")
    if not isinstance(raw, list) or not raw:
        raise DefinitionError(f"{r.file}: field 'sequence.event' must be a list of tables")
    events = []
    for i, item in enumerate(raw):
        e = _Reader(item, f"sequence.event[{i}]", r.file)
        kind = e.string("kind")
        if kind not in EVENT_KINDS:
            raise e._fail("kind", f"must be one of {EVENT_KINDS}, got {kind!r}")
        channel = e.string("channel")
        if channel not in ("w", "v"):
            raise e._fail("channel", f"must be 'w' or 'v', got {channel!r}")
        start, stop = e.integer("start"), e.integer("stop")
        if not start < stop <= n_samples:
            raise e._fail("stop", f"window [{start}, {stop}) must lie in [0, {n_samples})")
        settle = e.string("settle") if "settle" in item else None
        active = e.integer("active", 1) if kind == "chirp" else None
        events.append(Event(e.string("metric"), channel, kind, start, stop,
                            e.number("amplitude"), settle, active))
    return tuple(events)


def _window(r: _Reader, key: str) -> tuple[int, int]:
    value = r.raw(key)
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
            or not 0 <= value[0] < value[1]):
        raise r._fail(key, "must be a sample range [start, stop) of two integers")
    return (value[0], value[1])


def _sets_path(toml: Path, name: str) -> Path:
    """The ``[model_sets] file`` of ``toml``, read from the toml's folder; it must exist."""
    path = toml.parent / name
    if not path.is_file():
        raise DefinitionError(f"{toml}: its [model_sets] file {name!r} is not there (looked "
                              f"for {path.resolve()}); copy it beside the toml or change "
                              "file = ...")
    return path


def _model_sets(path: Path) -> dict[str, tuple[ModelFactors, ...]]:
    sets: dict[str, list[ModelFactors]] = {}
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in ("set", "model", *FACTOR_FIELDS)
                   if c not in (reader.fieldnames or [])]
        if missing:
            raise DefinitionError(f"{path.name}: missing column(s) {', '.join(missing)}")
        for line, row in enumerate(reader, start=2):
            try:
                factors = {f: float(row[f]) for f in FACTOR_FIELDS}
                model = int(row["model"])
            except (TypeError, ValueError) as exc:
                raise DefinitionError(f"{path.name}: line {line}: {exc}") from None
            bad = [f for f, v in factors.items() if not (math.isfinite(v) and v > 0)]
            if bad:
                raise DefinitionError(f"{path.name}: line {line}: factor(s) "
                                      f"{', '.join(bad)} must be positive and finite")
            sets.setdefault(row["set"], []).append(ModelFactors(row["set"], model, factors))
    return {k: tuple(v) for k, v in sets.items()}


def _uncertainty(data: Any, file: str) -> dict[str, UncertaintySpec]:
    """``[uncertainty]``: set name -> {factor: relative half-range in [0, 1)}."""
    if "uncertainty" not in data:
        return {}
    r = _Reader(data["uncertainty"], "uncertainty", file)
    out = {}
    for set_name in r.table:
        box = r.sub(set_name)
        unknown = [k for k in box.table if k not in FACTOR_FIELDS]
        if unknown:
            raise box._fail(unknown[0], f"is not a factor; factors are {', '.join(FACTOR_FIELDS)}")
        half = {}
        for k in box.table:
            v = box.number(k)
            if not 0 <= v < 1:
                raise box._fail(k, f"must be a relative half-range in [0, 1) (the factor "
                                f"1 - r must stay positive), got {v}")
            half[k] = v
        out[set_name] = UncertaintySpec(set_name, half)
    return out


def load_benchmark(path: str | Path | None = None) -> Benchmark:
    """Load and validate a benchmark definition.

    Parameters
    ----------
    path : str or Path, optional
        A ``benchmark.toml``; its ``[model_sets] file`` is read from the same
        folder.  Default: the definition shipped inside the package.

    Returns
    -------
    Benchmark

    Raises
    ------
    DefinitionError
        If a field is missing or has the wrong type; the message names the
        field and the file.

    Examples
    --------
    >>> bench = load_benchmark()
    >>> bench.definition, bench.control.h, len(bench.sequence.events)
    ('reconstructed-v1', 0.0005, 8)
    """
    if path is None:
        path = DATA / "benchmark.toml"
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise DefinitionError(f"{path.name}: not valid TOML: {exc}") from None
    def section(name: str) -> _Reader:
        if name not in data:
            raise DefinitionError(f"{path.name}: section [{name}] is missing")
        return _Reader(data[name], name, path.name)

    meta, plant, control = section("meta"), section("plant"), section("control")
    noise, seq, met = section("noise"), section("sequence"), section("metrics")
    cost, req, ref = section("cost"), section("requirements"), section("reference_controller")
    n_samples = seq.integer("n_samples", 1)
    order = met.raw("order")
    if not isinstance(order, list) or not all(isinstance(o, str) for o in order):
        raise met._fail("order", "must be a list of metric names")
    sets_file = section("model_sets").string("file")
    bench = Benchmark(
        name=meta.string("name"),
        definition=meta.string("definition"),
        plant=_plant(plant),
        gear=_gear(plant.sub("gear")),
        control=ControlSpec(control.number("h", True), control.integer("delay_samples", 0),
                            control.number("u_max", True)),
        noise=NoiseSpec(noise.string("kind"), noise.number("sigma"), noise.integer("seed")),
        sequence=SequenceSpec(n_samples, _window(seq, "rest"), seq.number("chirp_f0"),
                              seq.number("chirp_f1"), seq.integer("pulse_samples", 1),
                              _events(seq, n_samples)),
        metrics=MetricsSpec(tuple(order), met.integer("settle_final_samples", 1),
                            _window(met, "limit_cycle_window"),
                            _window(met, "limit_cycle_ref_window"),
                            met.number("limit_cycle_max", True),
                            met.number("limit_cycle_decay", True)),
        cost=CostSpec(cost.number("gamma", True), cost.numbers("reference", len(order)),
                      cost.number("beta_nom"), cost.number("beta_1"), cost.number("beta_2")),
        requirements=Requirements(
            req.number("settle_max_nom_M1", True), req.number("band_nom_M1", True),
            req.number("settle_max_M2", True), req.number("band_M2", True),
            req.number("tnoise_max", True), req.number("gain_factor", True),
            req.integer("delay_test_samples", 0)),
        reference_controller=ReferenceControllerSpec(
            ref.number("Kp"), ref.number("Ki"), ref.number("Kd"), ref.number("Tf"),
            ref.numbers("num_z"), ref.numbers("den_z")),
        model_sets=_model_sets(_sets_path(path, sets_file)),
        uncertainty=_uncertainty(data, path.name),
    )
    _check_consistency(bench, path.name)
    return bench


def _check_consistency(bench: Benchmark, file: str) -> None:
    """Cross-field checks: metric names, settle links and sets."""
    names = set(bench.metrics.order)
    for e in bench.sequence.events:
        if e.metric not in names or (e.settle is not None and e.settle not in names):
            raise DefinitionError(f"{file}: event {e.metric!r} names a metric not in "
                                  "metrics.order")
    for s in ("M1", "M2"):
        if s not in bench.model_sets:
            raise DefinitionError(f"model set {s} is missing from the model sets file")
    if abs(bench.plant.Td - bench.control.delay_samples * bench.control.h) > DELAY_TOL:
        raise DefinitionError(f"{file}: plant.Td is not control.delay_samples * control.h")
