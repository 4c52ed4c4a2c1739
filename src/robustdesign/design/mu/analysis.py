"""Mu analysis of an N-Delta loop on a frequency grid.

``N`` is a stable LTI system (the closed loop ``F_l(P, K)``, continuous, in the
w-plane, or discrete); at every grid frequency the upper bound of
:func:`.ssv.mu_upper` (with its scales, the D-step's data) is computed, and at
the peak a lower bound from a destabilizing ``Delta`` (:func:`.ssv.mu_lower`).
``sup_omega mu(N(j omega)) < 1`` is robust stability (or robust performance,
with the performance block) against every structured ``Delta`` with
``||Delta||_oo <= 1`` (Packard & Doyle 1993, Theorem 9.1; Skogestad &
Postlethwaite, *Multivariable Feedback Control*, 2nd ed. 2005, eq. 8.98,
8.115); on a grid it is that statement at the grid's frequencies, so the grid
is refined at the frequencies of N's lightly damped poles (where mu peaks
between grid points).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...analysis._response import grid_points, ss_response
from .ssv import MuPoint, certificate_holds, mu_lower, mu_upper, perron_upper
from .structure import BlockStructure

__all__ = ["MuAnalysis", "mu_analysis", "frequency_response", "refined_grid"]


def _matrices(N):
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (N.A, N.B, N.C, N.D))
    dt = getattr(N, "dt", 0) or None
    if dt is True:
        raise ValueError("N is discrete with an unspecified sample time (dt=True)")
    return A, B, C, D, dt


def frequency_response(N, omega) -> np.ndarray:
    """``N(j omega)`` (continuous) or ``N(exp(j omega dt))`` (discrete), shape (n, p, m).

    Examples
    --------
    >>> import control
    >>> g = frequency_response(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), [1.0])
    >>> np.round(g[0, 0, 0], 6)
    np.complex128(0.5-0.5j)
    """
    A, B, C, D, dt = _matrices(N)
    return ss_response(A, B, C, D, grid_points(omega, dt))


def refined_grid(N, omega) -> np.ndarray:
    """``omega`` with the natural frequencies of N's poles inside its range added.

    Examples
    --------
    >>> import control
    >>> N = control.ss(control.tf([1.0], [1.0, 0.02, 100.0]))
    >>> w = refined_grid(N, np.logspace(-1, 2, 5))
    >>> bool(np.any(np.isclose(w, 10.0, rtol=1e-3)))
    True
    """
    A, _, _, _, dt = _matrices(N)
    omega = np.asarray(omega, dtype=float)
    p = np.linalg.eigvals(A) if A.size else np.zeros(0)
    if dt:
        p = p[np.abs(p) > 0]
        wn = np.abs(np.angle(p)) / dt
        wn = np.concatenate([wn, np.abs(np.log(p)) / dt])
    else:
        wn = np.concatenate([np.abs(p.imag), np.abs(p)])
    wn = wn[(wn >= omega.min()) & (wn <= omega.max())]
    return np.unique(np.concatenate([omega, wn]))


@dataclass(frozen=True, eq=False)
class MuAnalysis:
    """Mu bounds of an N-Delta loop over frequency.

    Attributes
    ----------
    structure : BlockStructure
    omega : ndarray
        Grid (rad/s; w-plane frequencies for a w-plane N).
    upper : ndarray
        Upper bound at each grid point (AB13MD, Fan, Tits & Doyle 1991).
    points : list of MuPoint
        The certificate (beta, D, G) at each grid point.
    lower : float
        Lower bound at the peak frequency (a destabilizing Delta), or NaN if not computed.
    delta : ndarray or None
        The padded ``Delta`` (norm 1) attaining ``lower``: ``det(I - N Delta / lower) = 0``.
    name : str
    """

    structure: BlockStructure
    omega: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    points: list = field(repr=False)
    lower: float = float("nan")
    delta: np.ndarray | None = field(default=None, repr=False)
    name: str = "N"

    @property
    def peak(self) -> float:
        """The largest upper bound on the grid.

        Examples
        --------
        >>> import control
        >>> from robustdesign.design.mu import Block
        >>> r = mu_analysis(control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]),
        ...                 [Block.complex()], [0.0, 1.0], lower=False)
        >>> round(r.peak, 6)
        2.0
        """
        return float(self.upper.max())

    @property
    def peak_omega(self) -> float:
        """Frequency of :attr:`peak`.

        Examples
        --------
        >>> import control
        >>> from robustdesign.design.mu import Block
        >>> r = mu_analysis(control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]),
        ...                 [Block.complex()], [0.0, 1.0], lower=False)
        >>> r.peak_omega
        0.0
        """
        return float(self.omega[int(np.argmax(self.upper))])

    def scales(self) -> np.ndarray:
        """The D scale of each block at each frequency, normalized so the last
        block's is 1, shape (n_omega, n_blocks) (the D-step's data).

        Examples
        --------
        >>> import control
        >>> from robustdesign.design.mu import Block
        >>> r = mu_analysis(control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]),
        ...                 [Block.complex()], [0.0, 1.0], lower=False)
        >>> r.scales().shape
        (2, 1)
        """
        first = [p for p, _ in self.structure.offsets()]
        d = np.array([pt.d[first] for pt in self.points])
        return d / d[:, -1:]

    def table(self) -> str:
        """Peak, frequency and both bounds.

        Examples
        --------
        >>> import control
        >>> from robustdesign.design.mu import Block
        >>> r = mu_analysis(control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]),
        ...                 [Block.complex()], [0.0, 1.0])
        >>> print(r.table().splitlines()[1])
          upper bound (peak)     2
        """
        kinds = ", ".join(f"{b.name or b.kind} {b.rows}x{b.cols}" + (" real" if b.kind == "real"
                          else "") for b in self.structure)
        rows = [("upper bound (peak)", f"{self.peak:.6g}"),
                ("at omega [rad/s]", f"{self.peak_omega:.6g}"),
                ("lower bound (at peak)", f"{self.lower:.6g}"),
                ("grid points", str(len(self.omega))),
                ("blocks", kinds)]
        width = max(len(k) for k, _ in rows)
        return "\n".join([f"mu analysis of {self.name}"]
                         + [f"  {k:<{width}}  {v}" for k, v in rows])

    def __str__(self) -> str:
        return self.table()

    def certified(self, N=None) -> bool:
        """Every grid point's certificate holds (eigenvalues of the FTD matrix).

        Examples
        --------
        >>> import control
        >>> from robustdesign.design.mu import Block
        >>> N = control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]])
        >>> mu_analysis(N, [Block.complex()], [0.0, 1.0]).certified(N)
        True
        """
        if N is None:
            raise ValueError("certified() needs the system N the bounds were computed for")
        G = frequency_response(N, self.omega)
        return all(certificate_holds(G[i], self.structure, self.points[i])
                   for i in range(len(self.omega)))

    def plot(self, fig=None):
        """Upper bound over frequency (:func:`robustdesign.plotting.mu.plot_mu`)."""
        from ...plotting.mu import plot_mu

        return plot_mu(self, fig)


def _upper_points(G, s: BlockStructure, mixed_points: int | None = None,
                  peak_only: bool = False) -> list[MuPoint]:
    """Upper bounds at every frequency; the slow ones only where they can set the peak.

    A quick, larger bound is computed everywhere first: with real blocks the
    complex one (``s.as_complex()``), with ``peak_only`` the Perron-scaled
    one (:func:`.ssv.perron_upper`).  The slow bound (AB13MD) follows at the
    frequencies in decreasing order of the quick one, until the next quick
    bound is below the largest slow one found; each point keeps the smaller
    of its bounds (both valid).  The peak is then the slow bound's peak on
    the grid, while the points it skipped keep their quick, valid bounds.
    Without ``peak_only`` a complex structure gets AB13MD everywhere (the
    D-step fits its scales at every frequency).
    """
    if s.complex_only and not peak_only:
        return [mu_upper(G[i], s) for i in range(G.shape[0])]
    quick = perron_upper if peak_only else mu_upper
    sq = s if peak_only else s.as_complex()
    points = [quick(G[i], sq) for i in range(G.shape[0])]
    best = 0.0
    for n, i in enumerate(np.argsort([-p.beta for p in points])):
        if points[i].beta <= best or (mixed_points is not None and n >= mixed_points):
            break
        p = mu_upper(G[i], s)
        if p.beta <= points[i].beta:
            points[i] = p
        best = max(best, points[i].beta)
    return points


def mu_analysis(N, structure, omega, lower: bool = True, refine: bool = False,
                name: str = "N", seed: int = 0, mixed_points: int | None = None,
                peak_only: bool = False) -> MuAnalysis:
    """Mu upper bound of ``N`` on a frequency grid, lower bound at its peak.

    Parameters
    ----------
    N : LTI state space (python-control) with ``A, B, C, D`` (and ``dt``)
        Its outputs are the blocks' inputs, its inputs their outputs, in the
        structure's order.
    structure : BlockStructure or list of Block
    omega : array_like
        Frequencies (rad/s).
    lower : bool
        Compute the lower bound at the peak frequency.
    refine : bool
        Add the natural frequencies of N's poles (:func:`refined_grid`).
    name : str
    seed : int
        Seed of the lower bound's starts.
    mixed_points : int, optional
        With real blocks: at most this many frequencies get the mixed bound
        (the others keep the complex one, larger and still valid); default:
        as many as can set the peak.
    peak_only : bool
        Only the peak is needed (a check of a bound, not the D-step's
        scales): AB13MD only where it can set the peak, the Perron-scaled
        bound elsewhere (:func:`_upper_points`); the same peak.

    Examples
    --------
    S&P 2005 eq. 8.89's check: ``mu`` of a single full complex block is the
    largest singular value:

    >>> import control
    >>> from robustdesign.design.mu import Block
    >>> N = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [2.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> r = mu_analysis(N, [Block.complex(2, 2)], [0.0], lower=False)
    >>> round(r.peak, 6) == round(float(np.sqrt(10.0)), 6)
    True
    """
    s = structure if isinstance(structure, BlockStructure) else BlockStructure(structure)
    omega = refined_grid(N, omega) if refine else np.asarray(omega, dtype=float)
    G = frequency_response(N, omega)
    if G.shape[1:] != s.m_shape:
        raise ValueError(f"N is {G.shape[1]} x {G.shape[2]} but the structure closes "
                         f"{s.m_shape[0]} x {s.m_shape[1]}")
    points = _upper_points(G, s, mixed_points, peak_only)
    upper = np.array([p.beta for p in points])
    lb, delta = float("nan"), None
    if lower:
        lb, delta = mu_lower(G[int(np.argmax(upper))], s, seed=seed)
    return MuAnalysis(s, omega, upper, points, lb, delta, name)
