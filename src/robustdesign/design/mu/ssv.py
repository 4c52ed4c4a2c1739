"""Bounds on the structured singular value of one complex matrix.

``mu(M) = 1 / min{ ||Delta|| : Delta in the structure, det(I - M Delta) = 0 }``
(Doyle 1982; Packard & Doyle, Automatica 29, 1993, eq. 3.1), 0 when no
structured ``Delta`` makes ``I - M Delta`` singular.

Upper bound (Fan, Tits & Doyle, IEEE TAC 36, 1991, Theorem 3.5; Young,
Newlin & Doyle 1995): ``mu(M) <= beta`` when there are scales ``D > 0``
commuting with the structure and ``G = G^H`` (non-zero on the real blocks
only) with

    M^H D M + j (G M - M^H G) - beta^2 D  <=  0.                    (FTD)

Two independent solvers of (FTD): SLICOT AB13MD (:func:`mu_upper`, the
routine that implements exactly that paper; ``D`` and ``G`` diagonal, real
blocks scalar) and a bisection on beta over the LMI solved by cvxpy with
Clarabel (:func:`mu_upper_lmi`; full Hermitian ``D_i``, ``G_i`` on repeated
real scalars, so it is never larger than AB13MD's on the same structure).
:func:`certificate_holds` checks a returned ``(beta, D, G)`` by the
eigenvalues of (FTD) alone, which is how ``verify()`` methods re-check a
bound without trusting the solver.

Lower bound (:func:`mu_lower`): any structured ``Delta`` with ``||Delta|| = 1``
and a real eigenvalue ``lambda > 0`` of ``M Delta`` gives ``mu(M) >= lambda``
(``det(I - M Delta / lambda) = 0``): a destabilizing point, searched by
local optimization from seeded starts and returned with the bound.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..._tolerances import TINY
from .structure import Block, BlockStructure

__all__ = ["MuPoint", "mu_upper", "perron_upper", "mu_upper_lmi", "certificate_holds", "mu_lower",
           "structured_delta"]

#: A 1 x 1 complex value with ``|Im| <=`` this times its modulus is real (AB13MD returns 0
#: for a 1 x 1 real block, so it is answered here).
REAL_RTOL = 1e-14
#: ``certificate_holds``: the D scales of a complex block must be equal to this (relative).
BLOCK_SCALE_RTOL = 1e-9
#: ``mu_upper_lmi``: the bisection starts above ``sigma_max`` by this factor (rounding
#: allowance), so the bound lies in ``[0, 1]`` after the scaling.
UPPER_ROUND_UP = 1.0 + 1e-9
#: ``mu_lower``: step of the forward-difference gradient in the block angles.
FD_STEP = 1e-7


@dataclass(frozen=True)
class MuPoint:
    """An upper bound of mu at one matrix with its certificate.

    ``d`` and ``g``: the diagonals of ``D^(1/2)``-type scales in AB13MD's
    form (``M^H diag(d)^2 M + j(diag(g) M - M^H diag(g)) - beta^2 diag(d)^2 <= 0``)
    on the padded square matrix.
    """

    beta: float
    d: np.ndarray
    g: np.ndarray


def _as_structure(structure) -> BlockStructure:
    return structure if isinstance(structure, BlockStructure) else BlockStructure(structure)


def mu_upper(M, structure) -> MuPoint:
    """Mixed real/complex mu upper bound by SLICOT AB13MD (Fan, Tits & Doyle 1991).

    A repeated real scalar is split into independent real scalars (AB13MD
    takes real blocks of size 1 only): the bound then holds for the repeated
    one too, possibly less tight.

    Examples
    --------
    Rank one: ``mu = |v^H u|`` for complex scalars (Packard & Doyle 1993, section 9.1)
    ... here with ``M = u v^T``, two complex scalar blocks:

    >>> u, v = np.array([1.0, 2.0]), np.array([3.0, -1.0])
    >>> s = BlockStructure([Block.complex(), Block.complex()])
    >>> round(mu_upper(np.outer(u, v), s).beta, 6)   # sum |u_i v_i| = 3 + 2
    5.0
    """
    from slycot import ab13md

    s = _as_structure(structure)
    Z = s.square(M)
    sizes, types = s.scalar_blocks()
    if Z.shape == (1, 1):                      # AB13MD returns 0 for a 1 x 1 real block
        z = complex(Z[0, 0])
        beta = abs(z) if (types[0] == 2 or abs(z.imag) <= REAL_RTOL * abs(z)) else 0.0
        return MuPoint(beta, np.ones(1), np.zeros(1))
    if not np.all(np.isfinite(Z)):
        raise ValueError("M has NaN or infinite entries")
    beta, d, g, _ = ab13md(Z, np.array(sizes), np.array(types))
    return MuPoint(float(beta), np.asarray(d, dtype=float), np.asarray(g, dtype=float))


#: Added to every block norm (relative to the largest) before the Perron vectors are
#: taken: keeps a reducible block-norm matrix's scales finite.  Any positive scales give
#: a valid bound, so this shapes only how tight it is.
PERRON_FLOOR = 1e-9


def perron_upper(M, structure) -> MuPoint:
    """A quick mu upper bound: ``sigma_max(D M D^-1)`` with Perron scales ``D``.

    ``B`` is the matrix of the blocks' spectral norms of ``M`` (on AB13MD's
    scalar partition); with ``x`` and ``y`` its right and left Perron vectors,
    ``d_i = sqrt(y_i / x_i)`` makes ``D B D^-1`` have one Perron vector on both
    sides, so ``||D B D^-1|| = rho(B)`` (Safonov, IEE Proc. D 129, 1982;
    Skogestad & Postlethwaite 2005, section 8.8.3, "Perron-optimal scaling").
    Any ``D > 0`` commuting with the structure gives ``mu(M) <= sigma_max(D M D^-1)``
    (S&P eq. 8.87), computed here exactly; ``G = 0``, so the point's
    certificate is checked by :func:`certificate_holds` like AB13MD's.  Not
    below AB13MD's bound on the same structure (to AB13MD's tolerance),
    usually within a few per cent of it, at a small fraction of the cost.

    Examples
    --------
    Rank one, two complex scalars: Perron scaling is optimal here, ``sum |u_i v_i|``:

    >>> u, v = np.array([1.0, 2.0]), np.array([3.0, -1.0])
    >>> s = BlockStructure([Block.complex(), Block.complex()])
    >>> round(perron_upper(np.outer(u, v), s).beta, 6)
    5.0
    """
    s = _as_structure(structure)
    Z = s.square(M)
    if not np.all(np.isfinite(Z)):
        raise ValueError("M has NaN or infinite entries")
    sizes, _ = s.scalar_blocks()
    edges = np.concatenate(([0], np.cumsum(sizes)))
    k = len(sizes)
    B = np.empty((k, k))
    for i in range(k):
        for j in range(k):
            blk = Z[edges[i]:edges[i + 1], edges[j]:edges[j + 1]]
            B[i, j] = np.linalg.norm(blk, 2)
    B += PERRON_FLOOR * max(B.max(), TINY)
    w, V = np.linalg.eig(B)
    x = np.abs(V[:, int(np.argmax(w.real))].real)
    w, V = np.linalg.eig(B.T)
    y = np.abs(V[:, int(np.argmax(w.real))].real)
    scale = np.sqrt(np.maximum(y, TINY) / np.maximum(x, TINY))
    d = np.repeat(scale / scale.max(), sizes)
    beta = float(np.linalg.norm((d[:, None] * Z) / d[None, :], 2))
    return MuPoint(beta, d, np.zeros_like(d))


def certificate_holds(M, structure, point: MuPoint, rtol: float = 1e-6) -> bool:
    """Do ``point``'s scales prove ``mu(M) <= point.beta``?  Eigenvalues of (FTD).

    The largest eigenvalue of ``M^H D^2 M + j(G M - M^H G) - beta^2 D^2`` must be
    ``<= rtol * beta^2 * max(d)^2`` (rounding), with ``d > 0`` and ``D``, ``G``
    constant on each complex block and ``G = 0`` there.

    Examples
    --------
    >>> s = BlockStructure([Block.complex(), Block.complex()])
    >>> M = np.outer([1.0, 2.0], [3.0, -1.0])
    >>> p = mu_upper(M, s)
    >>> certificate_holds(M, s, p), certificate_holds(M, s, MuPoint(4.0, p.d, p.g))
    (True, False)
    """
    s = _as_structure(structure)
    Z = s.square(M)
    d, g = np.asarray(point.d, dtype=float), np.asarray(point.g, dtype=float)
    if d.shape != (Z.shape[0],) or g.shape != d.shape or np.any(d <= 0):
        return False
    for b, (p, n) in zip(s.blocks, s.offsets()):
        if b.kind == "complex" and (np.ptp(d[p:p + n]) > BLOCK_SCALE_RTOL * d[p:p + n].max()
                                    or np.any(g[p:p + n] != 0)):
            return False
    D2, G = np.diag(d ** 2), np.diag(g)
    H = Z.conj().T @ D2 @ Z + 1j * (G @ Z - Z.conj().T @ G) - point.beta ** 2 * D2
    H = (H + H.conj().T) / 2
    return bool(np.linalg.eigvalsh(H).max() <= rtol * point.beta ** 2 * d.max() ** 2
                + TINY)


def _lmi_problem(Z, s: BlockStructure):
    """The (FTD) feasibility problem with beta^2 a cvxpy parameter (DPP)."""
    import cvxpy as cp

    n = Z.shape[0]
    beta2 = cp.Parameter(nonneg=True)
    D = 0
    G = np.zeros((n, n))
    for b, (p, k) in zip(s.blocks, s.offsets()):
        E = np.zeros((n, k))
        E[p:p + k, :] = np.eye(k)
        if b.kind == "real":
            Di = cp.Variable((k, k), hermitian=True) if k > 1 else cp.Variable((1, 1))
            Gi = cp.Variable((k, k), hermitian=True) if k > 1 else cp.Variable((1, 1))
            D = D + E @ Di @ E.T
            G = G + E @ Gi @ E.T
        else:
            D = D + cp.Variable(nonneg=True) * (E @ E.T)
    ZH = Z.conj().T
    lhs = ZH @ D @ Z + 1j * (G @ Z - ZH @ G) - beta2 * D
    cons = [(lhs + lhs.H) / 2 << 0, D >> np.eye(n)]
    return cp.Problem(cp.Minimize(0), cons), beta2


def mu_upper_lmi(M, structure, rtol: float = 1e-4, upper: float | None = None) -> float:
    """Mixed mu upper bound: bisection on beta over the LMI (FTD) (cvxpy + Clarabel).

    Independent of :func:`mu_upper` (another algorithm, another solver); full
    Hermitian ``D_i`` and ``G_i`` on a repeated real scalar ``delta I_r``
    (Fan, Tits & Doyle 1991, section 3), a scalar ``d_i I`` on a full complex
    block.

    M is first balanced by the similarity ``D M D^-1`` with AB13MD's
    complex-structure scales (it changes neither mu nor the LMI's bound, only
    the conditioning: the benchmark's channels differ by 1e4 in scale, where
    the unbalanced LMI fails in Clarabel).

    Parameters
    ----------
    M : array_like
    structure : BlockStructure
    rtol : float
        Relative width of the final bisection interval (the bound returned is
        its feasible end).
    upper : float, optional
        A known upper bound to start from (default: ``sigma_max`` of the
        balanced M, the bound with ``G = 0``).

    Examples
    --------
    >>> s = BlockStructure([Block.complex(), Block.complex()])
    >>> round(mu_upper_lmi(np.outer([1.0, 2.0], [3.0, -1.0]), s), 3)
    5.0
    """
    import cvxpy as cp

    s = _as_structure(structure)
    Z = s.square(M)
    if Z.shape[0] > 1:       # conditioning only: a similarity by the complex-mu D scales
        d = mu_upper(M, s.as_complex()).d
        Z = (d[:, None] * Z) / d[None, :]
    hi = float(np.linalg.norm(Z, 2)) if upper is None else float(upper)
    if hi == 0.0:
        return 0.0
    hi *= UPPER_ROUND_UP
    lo = 0.0
    prob, beta2 = _lmi_problem(Z / hi, s)        # scaled: the bound lies in [0, 1]
    lo_s, hi_s = lo, 1.0
    while hi_s - lo_s > rtol * hi_s:
        mid = 0.5 * (lo_s + hi_s)
        beta2.value = mid ** 2
        with warnings.catch_warnings():       # an inaccurate solve counts as infeasible
            warnings.simplefilter("ignore")
            try:
                prob.solve(solver=cp.CLARABEL)
                ok = prob.status == "optimal"
            except cp.SolverError:
                ok = False
        if ok:
            hi_s = mid
        else:
            lo_s = mid
    return hi_s * hi


def structured_delta(structure, theta) -> np.ndarray:
    """The padded structured ``Delta`` (norm <= 1) of a real parameter vector.

    Real block: ``cos(theta)`` (so every value in [-1, 1]); complex block:
    the rank-one ``u v^H / (|u| |v|)`` of ``2 size`` angle-free components
    (real and imaginary parts of u and v, then normalized).  ``theta`` has
    ``sum(1 for real) + sum(4 size for complex)`` entries.

    Examples
    --------
    >>> s = BlockStructure([Block.real(), Block.complex()])
    >>> D = structured_delta(s, [0.0, 1.0, 0.0, 1.0, 0.0])
    >>> np.round(np.diag(D), 6)
    array([1.+0.j, 1.+0.j])
    """
    s = _as_structure(structure)
    n = sum(b.size for b in s.blocks)
    Delta = np.zeros((n, n), dtype=complex)
    theta = np.asarray(theta, dtype=float)
    i = 0
    for b, (p, k) in zip(s.blocks, s.offsets()):
        if b.kind == "real":
            Delta[p:p + k, p:p + k] = math.cos(theta[i]) * np.eye(k)
            i += 1
        else:
            u = theta[i:i + k] + 1j * theta[i + k:i + 2 * k]
            v = theta[i + 2 * k:i + 3 * k] + 1j * theta[i + 3 * k:i + 4 * k]
            i += 4 * k
            nu, nv = np.linalg.norm(u), np.linalg.norm(v)
            if nu > 0 and nv > 0:
                Delta[p:p + k, p:p + k] = np.outer(u, v.conj()) / (nu * nv)
    return Delta


def _n_theta(s: BlockStructure) -> int:
    return sum(1 if b.kind == "real" else 4 * b.size for b in s.blocks)


def _candidate(ev) -> int:
    """The eigenvalue a destabilizing search pushes onto the positive real axis."""
    return int(np.argmax(np.abs(ev) + ev.real))


def _make_real(Z, s, theta, tol, steps: int = 30):
    """Newton steps (minimal norm) on the imaginary part of the chosen eigenvalue."""
    def chosen(th):
        ev = np.linalg.eigvals(Z @ structured_delta(s, th))
        return ev[_candidate(ev)]

    theta = np.array(theta, dtype=float)
    for _ in range(steps):
        lam = chosen(theta)
        if abs(lam.imag) <= 0.1 * tol * abs(lam):
            break
        grad = np.empty(theta.size)
        for i in range(theta.size):
            t = theta.copy()
            t[i] += FD_STEP
            ev = np.linalg.eigvals(Z @ structured_delta(s, t))
            grad[i] = (ev[int(np.argmin(np.abs(ev - lam)))].imag - lam.imag) / FD_STEP
        if not np.any(grad):
            break
        theta = theta - lam.imag * grad / (grad @ grad)
    return theta


def mu_lower(M, structure, starts: int = 4, seed: int = 0, tol: float = 1e-7):
    """A lower bound of mu from a destabilizing structured ``Delta``.

    Maximizes the largest real positive eigenvalue ``lambda`` of ``M Delta``
    over structured ``Delta`` of norm <= 1 (:func:`structured_delta`), by
    L-BFGS-B from seeded random starts with a growing penalty on the
    eigenvalue's imaginary part, then Newton steps that make it real; for
    a structure of complex blocks only, the phase of ``Delta`` is free, so
    the spectral radius itself is the objective.  A point counts only if
    its eigenvalue is real to ``tol`` (relative), so the bound is always
    valid: ``det(I - M Delta / lambda) = 0`` at the returned ``Delta / lambda``.

    Returns
    -------
    (float, ndarray)
        The bound (0 when no destabilizing point was found) and the padded
        ``Delta`` (norm 1) that attains it.

    Examples
    --------
    >>> s = BlockStructure([Block.complex(), Block.complex()])
    >>> lb, Delta = mu_lower(np.outer([1.0, 2.0], [3.0, -1.0]), s)
    >>> round(lb, 4)
    5.0
    """
    from scipy.optimize import minimize

    s = _as_structure(structure)
    Z = s.square(M)
    rng = np.random.default_rng(seed)
    nt = _n_theta(s)
    complex_only = s.complex_only

    def value(theta, penalty):
        ev = np.linalg.eigvals(Z @ structured_delta(s, theta))
        if complex_only:
            return -float(np.abs(ev).max())
        lam = ev[_candidate(ev)]
        return -float(lam.real - penalty * abs(lam.imag))

    best, best_delta = 0.0, np.zeros_like(Z)
    for k in range(starts):
        theta = rng.uniform(-np.pi, np.pi, nt) if k else np.full(nt, 0.3)
        for penalty in (1.0, 10.0, 1e3):
            theta = minimize(value, theta, args=(penalty,), method="L-BFGS-B").x
        if not complex_only:
            theta = _make_real(Z, s, theta, tol)
        Delta = structured_delta(s, theta)
        ev = np.linalg.eigvals(Z @ Delta)
        if complex_only:
            j = int(np.argmax(np.abs(ev)))
            lam = abs(ev[j])
            Delta = Delta * np.exp(-1j * np.angle(ev[j]))     # rotate: eigenvalue real > 0
        else:
            ok = (ev.real > 0) & (np.abs(ev.imag) <= tol * np.abs(ev))
            lam = float(ev.real[ok].max()) if np.any(ok) else 0.0
        if lam > best:
            best, best_delta = float(lam), Delta
    return best, best_delta
