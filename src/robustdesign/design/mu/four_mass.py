"""The benchmark's four-mass plant as an LFT in its real uncertain parameters.

Each factor of ``model_sets.csv`` (``Jm, Ja1, Ja2, Ja3, k1, k2, k3, d1, d2, d3,
fm, fa``) in a range ``[lower, upper]`` is written ``f = c + r delta`` with
``c`` the centre, ``r`` the half-width and ``delta`` in [-1, 1] (an affine
normalized coordinate: the box's own when the range is symmetric about
the nominal factor, as in the benchmark's M1 and M2).  With
``J q'' = T`` (BENCHMARK.md, "Plant"; eq. 1 of the paper, linearized at a
gear slope):

* a spring or damper ``p_i`` between masses ``i-1`` and ``i`` adds the torque
  pair ``-e_i w``, ``w = delta z``, ``z = r_p e_i^T q`` (``q'`` for a damper),
  ``e_i = u_{i-1} - u_i``: a real scalar block of rank one;
* ``fm`` adds ``-u_0 w``, ``z = r qm'``; ``fa`` (one factor on the three arm
  frictions) is a real scalar repeated three times, ``z_j = r fa_j0 qa_j'``;
* an inertia ``J_i = c_i (1 + rho_i delta)`` (``rho_i = r_i / c_i``) gives
  ``q_i'' = T_i / c_i - rho_i w``, ``w = delta z``, ``z = q_i''``: the
  standard LFT of ``1 / J`` (Zhou, Doyle & Glover, *Robust and Optimal
  Control*, 1996, section 10.2; S&P 2005, section 7.7.1), with the
  feedthrough ``-rho_i`` in its own channel (well posed for ``|rho_i| < 1``).

Closing ``w = diag(delta) z`` gives the linear model of
:meth:`robustdesign.plant.Plant.linear` of the perturbed plant exactly
(tested).  The sampled model (:meth:`FourMassLFT.sampled`) holds the
uncertainty channels' inputs over a sample, like the torque (ZOH), and
samples their outputs undelayed, as :mod:`robustdesign.design.hinf` does for
its spring channels: closing ``delta`` around it is an approximation of the
sampled perturbed plant (its error is of order ``h`` times the mode
frequencies; :func:`sampling_error` measures it on closed loops).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...plant import Plant
from .structure import Block, BlockStructure, StructureError

__all__ = ["FACTORS", "UncertainFactor", "FourMassLFT", "box_factors", "robust_stability_loop",
           "BoxStability", "box_stability",
           "sampling_error"]

#: Factor names of ``model_sets.csv`` in order.
FACTORS = ("Jm", "Ja1", "Ja2", "Ja3", "k1", "k2", "k3", "d1", "d2", "d3", "fm", "fa")


@dataclass(frozen=True)
class UncertainFactor:
    """One uncertain factor: name (as in ``model_sets.csv``), range ``[lower, upper]``.

    Examples
    --------
    >>> UncertainFactor("k1", 0.7, 1.3).half_width
    0.30000000000000004
    """

    name: str
    lower: float
    upper: float

    def __post_init__(self):
        if self.name not in FACTORS:
            raise StructureError(f"unknown factor {self.name!r}; known: {', '.join(FACTORS)}")
        if not (np.isfinite(self.lower) and np.isfinite(self.upper)):
            raise StructureError(f"factor {self.name}: range must be finite")
        if not 0 < self.lower < self.upper:
            raise StructureError(f"factor {self.name}: need 0 < lower < upper, got "
                                 f"[{self.lower}, {self.upper}]")

    @property
    def centre(self) -> float:
        """``(lower + upper) / 2``.

        Examples
        --------
        >>> UncertainFactor("fm", 0.5, 1.5).centre
        1.0
        """
        return 0.5 * (self.lower + self.upper)

    @property
    def half_width(self) -> float:
        """``(upper - lower) / 2``.

        Examples
        --------
        >>> UncertainFactor("fm", 0.5, 1.5).half_width
        0.5
        """
        return 0.5 * (self.upper - self.lower)


def as_factor(p) -> UncertainFactor:
    if isinstance(p, UncertainFactor):
        return p
    if isinstance(p, (tuple, list)) and len(p) == 3:
        return UncertainFactor(str(p[0]), float(p[1]), float(p[2]))
    if all(hasattr(p, a) for a in ("name", "lower", "upper")):
        return UncertainFactor(str(p.name), float(p.lower), float(p.upper))
    raise StructureError(f"an uncertain factor is (name, lower, upper), got {p!r}")


def box_factors(bench, set_name: str) -> list[UncertainFactor]:
    """The benchmark's box ``set_name`` (``[uncertainty]`` of ``benchmark.toml``).

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> f = box_factors(load_benchmark(), "M2")
    >>> len(f), f[4].name, round(f[4].lower, 3), round(f[4].upper, 3)
    (12, 'k1', 0.7, 1.3)
    """
    table = bench.uncertainty
    if set_name not in table:
        raise StructureError(f"no uncertainty box {set_name!r} in the definition "
                             f"(boxes: {', '.join(sorted(table)) or 'none'})")
    return [UncertainFactor(k, 1 - r, 1 + r) for k, r in table[set_name].half_ranges.items()]


@dataclass(frozen=True, eq=False)
class FourMassLFT:
    """The linearized four-mass plant at one gear slope as an LFT in ``delta``.

    Continuous model: ``x' = A x + Bw w + B [u, w_d, v]``,
    ``z = Cz x + Dzw w + Dzu [u, w_d, v]``, ``[y; z_tool] = C x``, ``w = Delta z``.

    Examples
    --------
    >>> from robustdesign import load_benchmark
    >>> lft = FourMassLFT.build(load_benchmark(), [("k1", 0.7, 1.3), ("Jm", 0.9, 1.1)], 16.7)
    >>> lft.structure.m_shape, lft.A.shape
    ((2, 2), (8, 8))
    """

    factors: tuple
    k1: float
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    Bw: np.ndarray = field(repr=False)
    Cz: np.ndarray = field(repr=False)
    Dzw: np.ndarray = field(repr=False)
    Dzu: np.ndarray = field(repr=False)

    @classmethod
    def build(cls, bench, factors, k1: float) -> "FourMassLFT":
        """The LFT of ``factors`` (each (name, lower, upper) or :class:`UncertainFactor`)
        at gear slope ``k1`` (Nm/rad, before the ``k1`` factor).

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> FourMassLFT.build(load_benchmark(), [("fa", 0.5, 1.5)], 100.0).structure.blocks
        (Block(kind='real', rows=3, cols=3, name='fa'),)
        """
        fs = tuple(as_factor(p) for p in factors)
        if not fs:
            raise StructureError("the box has no uncertain parameter: nothing to build an "
                                 "LFT of")
        names = [f.name for f in fs]
        if len(set(names)) != len(names):
            raise StructureError(f"a factor appears twice: {names}")
        if not (np.isfinite(k1) and k1 > 0):
            raise StructureError(f"gear slope k1 must be positive, got {k1!r}")
        centre = {k: 1.0 for k in FACTORS}
        centre.update({f.name: f.centre for f in fs})
        plant = Plant.from_factors(bench, "centre", centre)
        lin = plant.linear(k1 * centre["k1"])
        p0 = bench.plant
        Jc = np.diag(plant.inertia())
        unit = np.eye(4)
        cols, rows, jrows, blocks = [], [], [], []
        for f in fs:
            nm, r = f.name, f.half_width
            if nm in ("Jm", "Ja1", "Ja2", "Ja3"):
                blocks.append(Block.real(nm))
                cols.append(("J", ("Jm", "Ja1", "Ja2", "Ja3").index(nm), r / f.centre))
                continue
            if nm in ("k1", "k2", "k3", "d1", "d2", "d3"):
                i = int(nm[1])
                e = unit[i - 1] - unit[i]
                base = k1 if nm == "k1" else getattr(p0, nm)
                z = np.concatenate([e, np.zeros(4)]) if nm[0] == "k" else np.concatenate(
                    [np.zeros(4), e])
                cols.append(("T", -e, None))
                rows.append(r * base * z)
                blocks.append(Block.real(nm))
            elif nm == "fm":
                cols.append(("T", -unit[0], None))
                rows.append(r * p0.fm * np.concatenate([np.zeros(4), unit[0]]))
                blocks.append(Block.real(nm))
            else:                                        # fa: repeated on the three arm joints
                for j in (1, 2, 3):
                    cols.append(("T", -unit[j], None))
                    rows.append(r * getattr(p0, f"fa{j}") * np.concatenate([np.zeros(4),
                                                                            unit[j]]))
                blocks.append(Block.real(nm, repeat=3))
        nw = len(cols)
        Bw = np.zeros((8, nw))
        for j, (kind, v, rho) in enumerate(cols):
            if kind == "T":
                Bw[4:, j] = v / Jc
            else:
                Bw[4 + v, j] = -rho
        Cz = np.zeros((nw, 8))
        Dzw = np.zeros((nw, nw))
        Dzu = np.zeros((nw, 3))
        it = iter(rows)
        for j, (kind, v, rho) in enumerate(cols):
            if kind == "T":
                Cz[j] = next(it)
            else:                                        # z = the acceleration q_v''
                Cz[j] = lin.A[4 + v]
                Dzw[j] = Bw[4 + v]
                Dzu[j] = lin.B[4 + v]
        C = np.vstack([lin.C, lin.E])
        return cls(fs, float(k1), lin.A, lin.B, C, Bw, Cz, Dzw, Dzu)

    @property
    def structure(self) -> BlockStructure:
        """One real block per factor (``fa`` repeated three times).

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> lft = FourMassLFT.build(load_benchmark(), box_factors(load_benchmark(), "M1"), 16.7)
        >>> len(lft.structure), lft.structure.m_shape
        (12, (14, 14))
        """
        return BlockStructure([Block.real(f.name, 3 if f.name == "fa" else 1)
                               for f in self.factors])

    def delta_matrix(self, delta) -> np.ndarray:
        """``Delta = diag(delta_i I)`` for one normalized value per factor.

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> lft = FourMassLFT.build(load_benchmark(), [("fa", 0.5, 1.5)], 16.7)
        >>> np.diag(lft.delta_matrix([0.5])).tolist()
        [0.5, 0.5, 0.5]
        """
        delta = np.asarray(delta, dtype=float)
        if delta.shape != (len(self.factors),):
            raise StructureError(f"{delta.size} values for {len(self.factors)} factors")
        return np.diag(np.concatenate([[d] * b.rows for d, b in zip(delta, self.structure)]))

    def close(self, delta) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of the continuous model with ``w = Delta z`` closed.

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> b = load_benchmark()
        >>> lft = FourMassLFT.build(b, [("k2", 0.7, 1.3)], 16.7)
        >>> A, _ = lft.close([1.0])
        >>> ref = Plant.from_factors(b, "x", {**dict.fromkeys(FACTORS, 1.0), "k2": 1.3})
        >>> bool(np.allclose(A, ref.linear(16.7).A))
        True
        """
        Dl = self.delta_matrix(delta)
        X = np.linalg.solve(np.eye(Dl.shape[0]) - Dl @ self.Dzw, Dl)
        return self.A + self.Bw @ X @ self.Cz, self.B + self.Bw @ X @ self.Dzu

    def point_factors(self, delta) -> dict[str, float]:
        """The factors (all twelve) of a normalized point.

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> lft = FourMassLFT.build(load_benchmark(), [("k1", 0.7, 1.3)], 16.7)
        >>> lft.point_factors([-1.0])["k1"]
        0.7
        """
        out = dict.fromkeys(FACTORS, 1.0)
        for f, d in zip(self.factors, np.asarray(delta, dtype=float)):
            out[f.name] = f.centre + f.half_width * float(d)
        return out

    def sampled(self, h: float, delay: int = 1):
        """Sampled LFT: inputs ``(w_Delta, u, w_d, v)``, outputs ``(z_Delta, y, z_tool)``.

        ZOH of every input (the uncertainty channels too), ``delay`` samples on
        ``y``, the channel outputs undelayed (module docstring).

        Examples
        --------
        >>> from robustdesign import load_benchmark
        >>> b = load_benchmark()
        >>> P = FourMassLFT.build(b, [("k1", 0.7, 1.3)], 16.7).sampled(b.h)
        >>> P.ninputs, P.noutputs, P.nstates, P.dt
        (4, 3, 9, 0.0005)
        """
        import control

        from ...sampled import zoh

        nw = self.Bw.shape[1]
        Ad, Bd = zoh(self.A, np.hstack([self.Bw, self.B]), h)
        n, d = 8, int(delay)
        A = np.zeros((n + d, n + d))
        A[:n, :n] = Ad
        B = np.zeros((n + d, nw + 3))
        B[:n] = Bd
        C = np.zeros((nw + 2, n + d))
        D = np.zeros((nw + 2, nw + 3))
        C[:nw, :n] = self.Cz
        D[:nw] = np.hstack([self.Dzw, self.Dzu])
        C[nw + 1, :n] = self.C[1]
        if d == 0:
            C[nw, :n] = self.C[0]
        else:
            A[n, :n] = self.C[0]
            for i in range(1, d):
                A[n + i, n + i - 1] = 1.0
            C[nw, n + d - 1] = 1.0
        return control.ss(A, B, C, D, h)


def robust_stability_loop(lft: FourMassLFT, ctrl, h: float, delay: int = 1):
    """``N``: the uncertainty channels' loop ``z_Delta <- w_Delta`` with ``u = C(z) e``, ``e = -y``.

    Examples
    --------
    >>> from robustdesign import load_benchmark, reference_pid
    >>> b = load_benchmark()
    >>> lft = FourMassLFT.build(b, [("k1", 0.7, 1.3)], 100.0)
    >>> N = robust_stability_loop(lft, reference_pid(b), b.h)
    >>> N.ninputs, N.noutputs, N.nstates
    (1, 1, 11)
    """
    nw = lft.Bw.shape[1]
    P = lft.sampled(h, delay)
    idx_in = list(range(nw)) + [nw]                     # (w_Delta, u)
    idx_out = list(range(nw)) + [nw]                    # (z_Delta, y)
    Pw = P[idx_out, idx_in]
    return Pw.lft(-ctrl.to_control(), nu=1, ny=1)


def sampling_error(lft: FourMassLFT, ctrl, bench, delta) -> tuple[float, float]:
    """Closed-loop spectral radius at ``delta``: (sampled LFT closed, exact ZOH of the point).

    Examples
    --------
    >>> from robustdesign import load_benchmark, reference_pid
    >>> b = load_benchmark()
    >>> lft = FourMassLFT.build(b, [("k1", 0.7, 1.3)], 100.0)
    >>> a, e = sampling_error(lft, reference_pid(b), b, [0.0])
    >>> bool(abs(a - e) < 1e-9)
    True
    """
    from ...evaluation.checks import linearized_radii

    N = robust_stability_loop(lft, ctrl, bench.h)
    Dl = lft.delta_matrix(delta)
    # closing w = Delta z around N: A + B Delta (I - D Delta)^-1 C
    A, B, C, D = (np.asarray(M) for M in (N.A, N.B, N.C, N.D))
    Acl = A + B @ Dl @ np.linalg.solve(np.eye(Dl.shape[0]) - D @ Dl, C)
    a = float(np.abs(np.linalg.eigvals(Acl)).max())
    factors = lft.point_factors(delta)
    plant = Plant.from_factors(bench, "point", factors)
    radii = dict(linearized_radii(plant, ctrl, bench.h))
    e = radii[min(radii, key=lambda k: abs(k - lft.k1 * factors["k1"]))]
    return a, float(e)


@dataclass(frozen=True, eq=False)
class BoxStability:
    """Mixed-mu robust stability of a controller over a box, per gear slope: an estimate.

    ``1 / peak`` is the scale of the box about its centre up to which the
    sampled-LFT loop (module docstring) keeps ``det(I - M Delta) != 0`` at the
    grid's frequencies (Packard & Doyle 1993, Theorem 9.1).  Between grid
    points and for the ZOH approximation of the uncertain channels nothing is
    proven: the proof over all frequencies and the exact sampled loop is the
    zero-exclusion certificate (``analysis.box_certificate``,
    ``MuResult.box_margin``).
    """

    controller: str
    box: str
    slopes: tuple
    analyses: tuple = field(repr=False)

    @property
    def peak(self) -> float:
        """The largest mu upper bound over the slopes.

        Examples
        --------
        >>> isinstance(BoxStability.peak, property)
        True
        """
        return max(a.peak for a in self.analyses)

    def table(self) -> str:
        """One row per slope: mu upper bound, frequency, margin lower bound.

        Examples
        --------
        >>> isinstance(BoxStability.table, object)
        True
        """
        lines = [f"robust stability of {self.controller} over the {self.box} box (mixed mu on "
                 f"a frequency grid: an estimate, not a proof)",
                 "   k1 [Nm/rad]  mu upper  at omega [rad/s]  grid margin"]
        for k1, a in zip(self.slopes, self.analyses):
            lines.append(f"  {k1:12.4g}  {a.peak:8.4g}  {a.peak_omega:16.4g}  {1 / a.peak:9.3g}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def box_stability(ctrl, bench, box, omega=None, mixed_points: int | None = None,
                  name: str | None = None) -> BoxStability:
    """Mixed-mu robust stability of ``ctrl`` over ``box`` at every gear slope.

    Parameters
    ----------
    ctrl : DiscreteController
    bench : Benchmark
    box : str or sequence of factors
        ``"M1"``, ``"M2"`` (:func:`box_factors`) or ``(name, lower, upper)`` factors.
    omega : array_like, optional
        Grid (rad/s, true frequencies); default 150 points from 1 rad/s to
        0.999 x Nyquist, refined at the loop's pole frequencies.
    mixed_points : int, optional
        Cap on the mixed evaluations per slope (:func:`.analysis.mu_analysis`).

    Examples
    --------
    >>> from robustdesign import load_benchmark, reference_pid
    >>> b = load_benchmark()
    >>> r = box_stability(reference_pid(b), b, [("k2", 0.95, 1.05)], omega=[10.0, 100.0])
    >>> len(r.analyses) == len(b.gear.slopes)
    True
    """
    from .analysis import mu_analysis

    factors = box_factors(bench, box) if isinstance(box, str) else [as_factor(f) for f in box]
    grid = (np.logspace(0, np.log10(0.999 * np.pi / bench.h), 150) if omega is None
            else np.asarray(omega, dtype=float))
    out = []
    for k1 in bench.gear.slopes:
        lft = FourMassLFT.build(bench, factors, k1)
        N = robust_stability_loop(lft, ctrl, bench.h)
        out.append(mu_analysis(N, lft.structure, grid, lower=False, refine=True,
                               mixed_points=mixed_points, name=f"k1={k1:.4g}"))
    return BoxStability(name or ctrl.name, box if isinstance(box, str) else "custom",
                        tuple(bench.gear.slopes), tuple(out))
