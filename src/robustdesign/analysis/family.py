"""The plant as a family of linear models: every model x every gear slope.

The paper linearizes the arm at each segment of the gear curve (eq. 9-16)::

    x' = A x + B [u, w, v]        continuous, x = [q; q'] (eq. 12)
    y  = qm = C x                 measured motor angle (eq. 15)
    z  = E x                      tool position (eq. 16)

and samples it at ``h`` with a zero-order hold, the measurement delayed by
``d`` samples (``d = 1`` in the benchmark) and the delay absorbed as states::

    [x; s]+ = [[Ad, 0], [S, N]] [x; s] + [[Bd], [0]] [u, w, v]
    y_k     = s_d = qm(t_{k-d})  (the measurement the controller sees, m_{k-d})
    z_k     = E x_k

with ``Ad, Bd`` the ZOH of ``(A, B)`` (``robustdesign.sampled.zoh``), ``s_1+ = C x``
and ``s_i+ = s_{i-1}``.  The controller closes the loop with ``u = C(z) e``,
``e = -y``: negative feedback around ``L(z) = C(z) G_yu(z)`` where ``G_yu``
already contains the delay ``z^-d`` (``FamilyMember.freqresp`` with
``discrete=True``).

API
---
``FamilyMember`` (one linear model)
    ``.name`` ("M2:7 / k1=94.53"), ``.model`` ("M2:7"), ``.set`` ("nom", "M1"
    or "M2"), ``.k1`` (Nm/rad), ``.segment`` (0 = k1_low ... 4 = k1_high),
    ``.n_segments``, ``.is_k1_low``, ``.is_k1_high``,
    ``.plant`` (:class:`robustdesign.plant.LinearPlant`), ``.h``, ``.delay``,
    ``.continuous`` and ``.discrete`` (python-control ``StateSpace`` with
    inputs (u, w, v) and outputs (y, z); python-control forbids "." in system
    names, so their ``name`` has "_" for "."), ``.zoh()`` -> ``(Ad, Bd, Cy)``
    of the undelayed torque-to-angle model, ``.freqresp(omega, output, input,
    discrete)``, ``.closed_loop_matrix(ctrl, gain, delay)``,
    ``.closed_loop_poles(...)``, ``.resonances()``, ``.antiresonances()``.
``PlantFamily`` (an immutable sequence of members)
    ``PlantFamily.from_benchmark(bench=None, sets=("nom", "M1", "M2"),
    delay=None)``; ``len``, iteration, ``family[i]``, ``family["nom / k1=16.7"]``;
    ``.names``; ``.nominal()``, ``.k1_extremes()``, ``.select(set=, model=,
    segment=)``, ``.filter(predicate)`` return families; ``.freqresp(omega,
    output="y", input="u", discrete=True)`` -> complex array
    (n_members, n_omega); ``.response(omega=None, output="accel", input="u",
    discrete=False)`` -> ``FamilyResponse`` (the curves with their labels;
    ``.plot()`` draws the paper's Figures 4-6).

Outputs for ``freqresp``: ``"y"`` (motor angle; the delayed measurement when
``discrete``), ``"z"`` (tool position) and, continuous only, ``"accel"``
(motor acceleration ``qm''``, the quantity of the paper's Figures 4-6).
"""
from __future__ import annotations

import builtins
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, Sequence

import numpy as np

from ..benchmark import Benchmark, load_benchmark
from ..controller import DiscreteController
from ..plant import LinearPlant, Plant
from ._response import SisoResponse, grid_points, ss_response
from ..sampled import closed_loop_matrix, delay_line, zoh
from .zeros import transmission_zeros

__all__ = ["FamilyMember", "PlantFamily", "FamilyResponse", "StateSpaceModel", "INPUTS", "OUTPUTS",
           "find_member", "worst_radius"]

#: Input names of the models, in order.
INPUTS = ("u", "w", "v")
#: Output names of the models, in order.
OUTPUTS = ("y", "z")


def worst_radius(ctrl, members) -> float:
    """The largest closed-loop pole modulus of ``ctrl`` over ``members`` (each member's
    sampled loop with its delay, :meth:`FamilyMember.closed_loop_poles`): stable below 1.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> r = worst_radius(reference_pid(), fam)
    >>> bool(r == max(abs(fam[i].closed_loop_poles(reference_pid())).max() for i in range(5)))
    True
    """
    return max(float(np.abs(m.closed_loop_poles(ctrl)).max()) for m in members)


def find_member(members, key):
    """The member of ``members`` named ``key``, or at ``key = (model, segment)``.

    Anything with ``name``, ``model`` and ``segment`` attributes works (family
    members, their margins).  Segments count from 0 (k1_low); negative ones
    from the end (-1: k1_high).  A miss raises ``KeyError`` listing the valid
    names and the nearest one.

    Examples
    --------
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> find_member(fam, ("nom", -1)).name
    'nom / k1=100'
    """
    import difflib

    members = list(members)
    if isinstance(key, tuple) and len(key) == 2 and isinstance(key[0], str):
        model, seg = key
        for m in members:
            n_seg = 1 + max(x.segment for x in members if x.model == m.model)
            if m.model == model and (m.segment == seg or m.segment - n_seg == seg):
                return m
        models = list(dict.fromkeys(m.model for m in members))
        near = difflib.get_close_matches(str(model), models, n=1)
        raise KeyError(f"no member at model {model!r}, segment {seg!r}"
                       + (f"; did you mean model {near[0]!r}?" if near else "")
                       + f" Models: {', '.join(map(repr, models[:25]))}"
                       + (", ..." if len(models) > 25 else "")
                       + "; segments 0 (k1_low) to -1 (k1_high)")
    for m in members:
        if m.name == key:
            return m
    if not members:
        raise KeyError(f"no member {key!r}: the family is empty")
    names = [m.name for m in members]
    near = difflib.get_close_matches(str(key), names, n=1, cutoff=0.6)
    listed = ", ".join(map(repr, names[:10])) + (f", ... ({len(names)} in all)"
                                                 if len(names) > 10 else "")
    first = members[0]
    raise KeyError(f"no member {key!r}" + (f"; did you mean {near[0]!r}?" if near else "")
                   + f" Members: {listed} (or select by (model, segment), e.g. "
                   f"({first.model!r}, {first.segment}))")


def _set_of(model: str) -> str:
    return "nom" if model == "nom" else model.partition(":")[0]


def discrete_matrices(plant: LinearPlant, h: float, delay: int):
    """ZOH of all three inputs with ``delay`` measurement-delay states (module doc)."""
    Ad, Bd = zoh(plant.A, plant.B, h)
    n = Ad.shape[0]
    A, c = delay_line(Ad, plant.C[:1], delay)
    B = np.zeros((A.shape[0], Bd.shape[1]))
    B[:n] = Bd
    C = np.zeros((2, A.shape[0]))
    C[0], C[1, :n] = c[0], plant.E[0]
    return A, B, C, np.zeros((2, B.shape[1]))


class StateSpaceModel:
    """A member's state-space matrices; the python-control ``StateSpace`` made on first use.

    ``A, B, C, D`` (arrays), ``dt`` (None: continuous), inputs ``u, w, v`` and
    outputs ``y, z``.  The numerical code reads the matrices; the python-control
    object (and python-control's import) is built only when asked for.

    Examples
    --------
    >>> m = StateSpaceModel(np.zeros((1, 1)), np.ones((1, 3)), np.ones((2, 1)),
    ...                     np.zeros((2, 3)), 0.001, "one")
    >>> m.A.shape, m.statespace().dt
    ((1, 1), 0.001)
    """

    __slots__ = ("A", "B", "C", "D", "dt", "name", "_ss")

    def __init__(self, A, B, C, D, dt=None, name: str = ""):
        self.A, self.B, self.C, self.D = A, B, C, D
        self.dt, self.name, self._ss = dt, name, None

    def statespace(self):
        """The python-control ``StateSpace`` (built once).

        Examples
        --------
        >>> m = StateSpaceModel(np.zeros((1, 1)), np.ones((1, 3)), np.ones((2, 1)),
        ...                     np.zeros((2, 3)), None, "one")
        >>> m.statespace().input_labels, m.statespace() is m.statespace()
        (['u', 'w', 'v'], True)
        """
        if self._ss is None:
            import control

            args = (self.A, self.B, self.C, self.D) + (() if self.dt is None else (self.dt,))
            self._ss = control.ss(*args, inputs=list(INPUTS), outputs=list(OUTPUTS),
                                  name=self.name)
        return self._ss


def _statespace(model):
    return model.statespace() if isinstance(model, StateSpaceModel) else model


@dataclass(frozen=True, eq=False)
class FamilyMember:
    """One linear model of the family: a plant model at one gear slope.

    Build members through :meth:`PlantFamily.from_benchmark` or
    :meth:`FamilyMember.from_plant`; see the module docstring for the models.

    Examples
    --------
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> m = fam[0]
    >>> m.name, m.set, m.segment, m.discrete.nstates
    ('nom / k1=16.7', 'nom', 0, 9)
    >>> m.continuous.input_labels, m.discrete.output_labels
    (['u', 'w', 'v'], ['y', 'z'])
    """

    name: str
    model: str
    set: str
    k1: float
    segment: int
    plant: LinearPlant
    h: float
    delay: int
    models: tuple = field(repr=False)
    n_segments: int = 0

    def __post_init__(self):
        if self.n_segments <= self.segment:
            object.__setattr__(self, "n_segments", self.segment + 1)

    @property
    def continuous(self):
        """The continuous model (python-control ``StateSpace``; inputs u, w, v; outputs y, z).

        Examples
        --------
        >>> PlantFamily.from_benchmark(sets=("nom",))[0].continuous.nstates
        8
        """
        return _statespace(self.models[0])

    @property
    def discrete(self):
        """The sampled model with the measurement delay (python-control ``StateSpace``).

        Examples
        --------
        >>> PlantFamily.from_benchmark(sets=("nom",))[0].discrete.dt
        0.0005
        """
        return _statespace(self.models[1])

    def matrices(self, discrete: bool = True) -> tuple:
        """``(A, B, C, D)`` of the sampled (or the continuous) model, without python-control.

        Examples
        --------
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> [x.shape for x in m.matrices()]
        [(9, 9), (9, 3), (2, 9), (2, 3)]
        """
        sys = self.models[1 if discrete else 0]
        return tuple(np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))

    @property
    def is_k1_low(self) -> bool:
        """The softest gear segment (k1_low).

        Examples
        --------
        >>> [m.is_k1_low for m in PlantFamily.from_benchmark(sets=("nom",))]
        [True, False, False, False, False]
        """
        return self.segment == 0

    @property
    def is_k1_high(self) -> bool:
        """The stiffest gear segment (k1_high).

        Examples
        --------
        >>> [m.is_k1_high for m in PlantFamily.from_benchmark(sets=("nom",))]
        [False, False, False, False, True]
        """
        return self.segment == self.n_segments - 1

    @classmethod
    def from_plant(cls, model: str, plant: LinearPlant, segment: int, h: float,
                   delay: int = 1, n_segments: int = 0) -> "FamilyMember":
        """Wrap a :class:`LinearPlant` (continuous) with its sampled model.

        ``segment`` is the gear segment (0 = k1_low) of ``n_segments``.

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> b = load_benchmark()
        >>> m = FamilyMember.from_plant("nom", Plant.from_benchmark(b).linear(100.0), 4, b.h)
        >>> m.name, m.discrete.dt
        ('nom / k1=100', 0.0005)
        """
        if not (isinstance(delay, (int, np.integer)) and delay >= 0):
            raise ValueError(f"delay must be a whole number of samples >= 0, got {delay!r}")
        if not h > 0:
            raise ValueError(f"sample time h must be positive, got {h!r}")
        label = f"{model} / k1={plant.k1:.4g}"
        safe = label.replace(".", "_")
        Cc = np.vstack([plant.C, plant.E])
        cont = StateSpaceModel(plant.A, plant.B, Cc, np.zeros((2, 3)), None, safe)
        disc = StateSpaceModel(*discrete_matrices(plant, h, int(delay)), h, safe)
        return cls(label, model, _set_of(model), float(plant.k1), int(segment), plant,
                   float(h), int(delay), (cont, disc), int(n_segments))

    # -- models ---------------------------------------------------------------
    def zoh(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Ad, Bd, Cy)``: ZOH torque-to-motor-angle model without the delay.

        The arguments :func:`robustdesign.sampled.closed_loop_matrix`
        expects (Franklin, Powell & Workman, eq. 4.58).

        Examples
        --------
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> [a.shape for a in m.zoh()]
        [(8, 8), (8, 1), (1, 8)]
        """
        n = self.plant.A.shape[0]
        d = self.models[1]
        return np.array(d.A[:n, :n]), np.array(d.B[:n, :1]), np.array(self.plant.C)

    def closed_loop_matrix(self, ctrl: DiscreteController, gain: float = 1.0,
                           delay: int | None = None) -> np.ndarray:
        """State matrix of the sampled loop with ``u = gain C(z) e``, ``e = -y``.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> m.closed_loop_matrix(reference_pid()).shape  # 8 plant + 1 delay + 2 PID
        (11, 11)
        """
        Ad, Bd, Cy = self.zoh()
        return closed_loop_matrix(Ad, Bd, Cy, ctrl, gain, self.delay if delay is None else delay)

    def closed_loop_poles(self, ctrl: DiscreteController, gain: float = 1.0,
                          delay: int | None = None) -> np.ndarray:
        """Eigenvalues of :meth:`closed_loop_matrix` (stable: all ``|p| < 1``).

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> bool(np.abs(m.closed_loop_poles(reference_pid())).max() < 1)
        True
        """
        return np.linalg.eigvals(self.closed_loop_matrix(ctrl, gain, delay))

    # -- frequency domain -----------------------------------------------------
    def freqresp(self, omega, output: str = "y", input: str = "u",
                 discrete: bool = True) -> np.ndarray:
        """Complex frequency response from ``input`` to ``output`` on ``omega`` (rad/s).

        Parameters
        ----------
        omega : array_like
            1-D grid of angular frequencies; up to the Nyquist ``pi / h``
            for the discrete model.
        output : {"y", "z", "accel"}
            Motor angle (delayed measurement if ``discrete``), tool position,
            or motor acceleration ``qm''`` (continuous only, paper Fig. 4-6).
        input : {"u", "w", "v"}
            Motor torque, motor disturbance, tool disturbance.
        discrete : bool
            The sampled model ``G(e^{j omega h})`` (delay included) or the
            continuous ``G(j omega)``.

        Examples
        --------
        The delayed sampled response at low frequency is the continuous one
        (a rigid-body ``1 / (J_tot s^2)`` there) to within the sampling phase:

        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> gd, gc = m.freqresp([1.0]), m.freqresp([1.0], discrete=False)
        >>> bool(abs(gd[0] / gc[0] - 1) < 2e-3)
        True
        """
        return self._response(grid_points(omega, self.h if discrete else None),
                              output, input, discrete)

    def _response(self, points: np.ndarray, output: str, input: str,
                  discrete: bool) -> np.ndarray:
        if input not in INPUTS:
            raise ValueError(f"unknown input {input!r}; use one of {INPUTS}")
        j = INPUTS.index(input)
        if output == "accel":
            if discrete:
                raise ValueError("output 'accel' exists for the continuous model only; "
                                 "pass discrete=False")
            A, B = self.plant.A, self.plant.B
            return ss_response(A, B[:, j:j + 1], A[4:5], B[4:5, j:j + 1], points)[:, 0, 0]
        if output not in OUTPUTS:
            raise ValueError(f"unknown output {output!r}; use 'y', 'z' or 'accel'")
        return self._siso(discrete, OUTPUTS.index(output), j)(points)

    def _siso(self, discrete: bool, i: int, j: int) -> SisoResponse:
        """The channel ``input j -> output i`` as a :class:`SisoResponse`, made once."""
        cache = self.__dict__.setdefault("_siso_cache", {})
        if (discrete, i, j) not in cache:
            sys = self.models[1 if discrete else 0]
            cache[discrete, i, j] = SisoResponse(sys.A, sys.B[:, j:j + 1], sys.C[i:i + 1],
                                                 sys.D[i:i + 1, j:j + 1])
        return cache[discrete, i, j]

    # -- modes ----------------------------------------------------------------
    def poles(self) -> np.ndarray:
        """Poles of the continuous model (rad/s), sorted by modulus.

        Examples
        --------
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> p = m.poles()
        >>> p.size, bool(abs(p[0]) < 1e-9)  # rigid-body pole at the origin
        (8, True)
        """
        p = np.linalg.eigvals(self.plant.A)
        return p[np.argsort(np.abs(p), kind="stable")]

    def resonances(self) -> np.ndarray:
        """Natural frequencies ``|p|`` (rad/s) of the oscillatory pole pairs, ascending.

        Examples
        --------
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> np.round(m.resonances(), 1)  # nominal model at k1_low
        array([ 55.4,  90.7, 261.5])
        """
        p = self.poles()
        return np.sort(np.abs(p[p.imag > 0]))

    def antiresonances(self, output: str = "y") -> np.ndarray:
        """Natural frequencies (rad/s) of the complex zeros from u to ``output``.

        For ``y`` these are the modes of the arm with the motor locked
        (the zeros of ``qm / u``).

        Examples
        --------
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> np.round(m.antiresonances(), 1)  # nominal model at k1_low
        array([ 18.3,  89.6, 261.5])
        """
        z = self.antiresonance_zeros(output)
        return np.sort(np.abs(z[z.imag > 0]))

    def antiresonance_zeros(self, output: str = "y") -> np.ndarray:
        """Finite transmission zeros (rad/s) of the continuous model from u to ``output``.

        Examples
        --------
        >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
        >>> m.antiresonance_zeros().size, m.antiresonance_zeros("z").size
        (6, 5)
        """
        if output not in OUTPUTS:
            raise ValueError(f"unknown output {output!r}; use 'y' or 'z'")
        c = self.models[0]
        i = OUTPUTS.index(output)
        return transmission_zeros(c.A, c.B[:, :1], c.C[i:i + 1], c.D[i:i + 1, :1])


@dataclass(frozen=True, eq=False)
class FamilyResponse:
    """Frequency responses of a family on one grid, with the members' labels.

    Attributes
    ----------
    omega : ndarray
        Angular frequencies (rad/s).
    response : ndarray of complex
        Shape (n_members, n_omega).
    names, models, sets : list of str
    segments : list of int
        Gear segment of each member (0 = k1_low, ``n_segments - 1`` = k1_high).
    n_segments : int
    k1 : list of float
    output, input : str
    discrete : bool

    Examples
    --------
    >>> r = PlantFamily.from_benchmark(sets=("nom",)).response(np.logspace(0, 3, 50))
    >>> r.response.shape, r.output, r.magnitude_db().shape
    ((5, 50), 'accel', (5, 50))
    """

    omega: np.ndarray
    response: np.ndarray
    names: list
    models: list
    sets: list
    segments: list
    n_segments: int
    k1: list
    output: str
    input: str
    discrete: bool

    def magnitude_db(self) -> np.ndarray:
        """``20 log10 |response|``.

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("nom",))
        >>> r = fam.response([1e4], output="accel")       # far above the modes: 1 / Jm
        >>> bool(np.allclose(r.magnitude_db(), -20 * np.log10(5e-3), atol=0.1))
        True
        """
        return 20 * np.log10(np.abs(self.response))

    def plot(self, segments=("low", "high"), ax=None):
        """Amplitude curves, k1_high solid, k1_low dashed (paper, Fig. 4-6).

        Delegates to :func:`robustdesign.plotting.analysis.plot_family_response`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> r = PlantFamily.from_benchmark(sets=("nom",)).response(np.logspace(0, 3, 20))
        >>> len(r.plot().axes[0].lines)
        2
        """
        from ..plotting.analysis import plot_family_response

        return plot_family_response(self, segments=segments, ax=ax)


class PlantFamily(Sequence):
    """An immutable, ordered collection of :class:`FamilyMember`.

    Examples
    --------
    >>> fam = PlantFamily.from_benchmark()
    >>> len(fam), len(fam.nominal()), len(fam.k1_extremes()), len(fam.select(set="M1"))
    (105, 5, 42, 50)
    >>> fam["M2:7 / k1=94.53"].model
    'M2:7'
    >>> fam.freqresp(np.logspace(0, 3, 7)).shape
    (105, 7)
    """

    def __init__(self, members: Iterable[FamilyMember]):
        self._members = tuple(members)
        for m in self._members:
            if not isinstance(m, FamilyMember):
                raise TypeError(f"a PlantFamily holds FamilyMember objects, got "
                                f"{type(m).__name__}")
        self._index = {m.name: i for i, m in enumerate(self._members)}
        if len(self._index) != len(self._members):
            raise ValueError("family members must have distinct names")

    @classmethod
    def from_benchmark(cls, bench: Benchmark | None = None,
                       sets: Iterable[str] = ("nom", "M1", "M2"),
                       delay: int | None = None) -> "PlantFamily":
        """Every model of ``sets`` at every gear segment slope (5 per model).

        Parameters
        ----------
        bench : Benchmark, optional
            The definition (default: the shipped one).
        sets : iterable of str
            Any of ``"nom"``, ``"M1"``, ``"M2"`` (or ``"all"``).
        delay : int, optional
            Measurement delay in samples (default: the benchmark's, 1).

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("nom",))
        >>> fam.names[0], fam.names[-1]
        ('nom / k1=16.7', 'nom / k1=100')
        """
        bench = bench if bench is not None else load_benchmark()
        d = bench.control.delay_samples if delay is None else delay
        if isinstance(sets, str):
            sets = (sets,)
        models: list[str] = []
        for s in sets:
            models += [m for m in bench.model_names(s) if m not in models]
        out = []
        for name in models:
            plant = Plant.from_benchmark(bench, name)
            for seg, k1 in enumerate(plant.gear.slopes):
                out.append(FamilyMember.from_plant(name, plant.linear(k1), seg, bench.h, d,
                                                   len(plant.gear.slopes)))
        return cls(out)

    # -- sequence protocol ------------------------------------------------------
    def __len__(self) -> int:
        return len(self._members)

    def __iter__(self) -> Iterator[FamilyMember]:
        return iter(self._members)

    def __getitem__(self, key):
        """A member by name, by ``(model, segment)`` or by position; a slice is a family.

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("nom", "M2"))
        >>> fam["M2:1", 0].name, fam[("M2:1", -1)].name
        ('M2:1 / k1=11.69', 'M2:1 / k1=70')
        """
        if isinstance(key, str) and key in self._index:
            return self._members[self._index[key]]
        if isinstance(key, (str, tuple)):
            return find_member(self._members, key)
        if isinstance(key, slice):
            return PlantFamily(self._members[key])
        return self._members[key]

    def member(self, model: str, segment: int = -1) -> FamilyMember:
        """The member of ``model`` at gear ``segment`` (0 = k1_low, -1 = k1_high).

        Examples
        --------
        >>> PlantFamily.from_benchmark(sets=("nom", "M2")).member("M2:1", segment=0).k1
        11.69
        """
        return find_member(self._members, (model, segment))

    def __repr__(self) -> str:
        return f"PlantFamily({len(self)} members: {', '.join(self.names[:3])}{', ...' if len(self) > 3 else ''})"

    @property
    def names(self) -> list[str]:
        """Member names in order.

        Examples
        --------
        >>> PlantFamily.from_benchmark(sets=("nom",)).names[:2]
        ['nom / k1=16.7', 'nom / k1=37.52']
        """
        return [m.name for m in self._members]

    @property
    def models(self) -> list[str]:
        """Distinct model names in order.

        Examples
        --------
        >>> PlantFamily.from_benchmark(sets=("nom", "M1")).models[:3]
        ['nom', 'M1:1', 'M1:2']
        """
        return list(dict.fromkeys(m.model for m in self._members))

    # -- subsets ----------------------------------------------------------------
    def filter(self, predicate: Callable[[FamilyMember], bool]) -> "PlantFamily":
        """The members for which ``predicate(member)`` is true.

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("nom",))
        >>> fam.filter(lambda m: m.k1 > 50).names
        ['nom / k1=58.35', 'nom / k1=79.17', 'nom / k1=100']
        """
        return PlantFamily(m for m in self._members if predicate(m))

    def select(self, set: str | Iterable[str] | None = None,
               model: str | Iterable[str] | None = None,
               segment: int | Iterable[int] | None = None) -> "PlantFamily":
        """Members of the given set(s), model(s) and gear segment(s) (None: any).

        Segments count from 0 (k1_low); negative ones from the end (-1: k1_high).

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("nom", "M1"))
        >>> fam.select(model="M1:3", segment=(0, 4)).names
        ['M1:3 / k1=17.87', 'M1:3 / k1=107']
        """
        def as_set(v):
            return None if v is None else ({v} if isinstance(v, (str, int)) else builtins.set(v))

        sets, models, segs = as_set(set), as_set(model), as_set(segment)
        return self.filter(lambda m: (sets is None or m.set in sets)
                           and (models is None or m.model in models)
                           and (segs is None or m.segment in segs
                                or m.segment - m.n_segments in segs))

    def nominal(self) -> "PlantFamily":
        """The members of the nominal model (all its gear slopes).

        Examples
        --------
        >>> len(PlantFamily.from_benchmark(sets=("nom", "M2")).nominal())
        5
        """
        return self.filter(lambda m: m.model == "nom")

    def k1_extremes(self) -> "PlantFamily":
        """The members at the softest (k1_low) and stiffest (k1_high) gear segment.

        Examples
        --------
        >>> PlantFamily.from_benchmark(sets=("nom",)).k1_extremes().names
        ['nom / k1=16.7', 'nom / k1=100']
        """
        return self.filter(lambda m: m.is_k1_low or m.is_k1_high)

    # -- frequency domain -------------------------------------------------------
    def freqresp(self, omega, output: str = "y", input: str = "u",
                 discrete: bool = True) -> np.ndarray:
        """Responses of all members, complex array of shape (n_members, n_omega).

        See :meth:`FamilyMember.freqresp` for the arguments.

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("nom",))
        >>> fam.freqresp([10.0, 100.0], output="accel", discrete=False).shape
        (5, 2)
        """
        if not self._members:
            raise ValueError("the family is empty")
        pts = grid_points(omega, self._members[0].h if discrete else None)
        out = np.empty((len(self), pts.size), dtype=complex)
        for i, m in enumerate(self._members):
            out[i] = m._response(pts, output, input, discrete)
        return out

    def response(self, omega=None, output: str = "accel", input: str = "u",
                 discrete: bool = False) -> FamilyResponse:
        """The responses as a :class:`FamilyResponse` (default: the paper's Fig. 4-6).

        Parameters
        ----------
        omega : array_like, optional
            Grid in rad/s; default 2000 log-spaced points from 1 rad/s to ``pi/h``.
        output, input, discrete
            As in :meth:`FamilyMember.freqresp`; the default is the motor
            acceleration over the motor torque of the continuous model.

        Examples
        --------
        >>> fam = PlantFamily.from_benchmark(sets=("M1",)).k1_extremes()
        >>> r = fam.response()
        >>> r.response.shape, sorted(set(r.segments)), r.n_segments
        ((20, 2000), [0, 4], 5)
        """
        if not self._members:
            raise ValueError("the family is empty")
        if omega is None:
            omega = np.logspace(0, np.log10(np.pi / self._members[0].h), 2000)
        omega = np.asarray(omega, dtype=float)
        ms = self._members
        n_seg = max(m.n_segments for m in ms)
        return FamilyResponse(omega, self.freqresp(omega, output, input, discrete),
                              [m.name for m in ms], [m.model for m in ms], [m.set for m in ms],
                              [m.segment for m in ms], n_seg, [m.k1 for m in ms], output, input,
                              bool(discrete))
