"""A guaranteed lower bound on the robust stability margin over a box.

Branch and bound over sub-boxes, each certified by a small-gain test on the
sampled closed loop (delay and controller included), at one gear segment.

The test for a sub-box ``B`` with center ``p0``
-------------------------------------------------------------------------
1. The continuous model ``x' = A(p) x + B(p) u`` (eq. 9-16) in the scaled
   state ``x = T x~``, ``T = diag(I_4, w I_4)`` (velocities over a frequency
   ``w``), sampled with the ZOH::

       expm(X(p)) = [[Ad~, beta Bd~], [0, 1]],   X(p) = h [[T^-1 A T, beta T^-1 B], [0, 0]].

   Every entry of ``A`` and ``B`` is ``+-(sum of positive parameters) / J_i``,
   monotone in each factor, so its range over ``B`` follows from the
   factor intervals (exact interval bounds); ``|X(p) - X(p0)| <= W``
   entrywise, hence ``||X(p) - X(p0)||_2 <= ||W||_2 = dX``.
2. ``expm(X) - expm(Y) = int_0^1 e^{sX} (X - Y) e^{(1-s)Y} ds`` and
   ``||e^{sX}||_2 <= e^{s mu(X)}`` with the logarithmic norm
   ``mu(X) = lambda_max((X + X^T)/2) <= mu(X0) + dX`` (Dahlquist; Higham,
   *Functions of Matrices*, sec. 10.1), so
   ``||expm(X(p)) - expm(X(p0))||_2 <= dX e^{mu(X0) + dX}``.  This bounds
   ``dA >= ||Ad~(p) - Ad~(p0)||`` (beta = 0) and
   ``dB >= ||Bd~(p) - Bd~(p0)||`` (the best of a few beta > 0, divided by beta).
3. The closed loop of ``robustdesign.sampled`` depends on ``(Ad, Bd)`` only in
   its first ``n`` rows: ``M(p) = M0 + [dA E, dB E] Delta [F1; F2]`` with
   ``E = [I_n; 0]``, ``F1 = [I_n 0]``, ``F2`` the controller's torque row,
   ``Delta = diag((Ad~ - Ad~0)/dA, (Bd~ - Bd~0)/dB)``, ``||Delta||_2 <= 1``.
   If ``M0`` is Schur stable and
   ``g = max_{|z|=1} min_d ||D_d [F1; F2] (zI - M0)^-1 [dA E, dB E] D'_d^-1||_2 < 1``
   (``d`` weighs the two blocks, frequency by frequency: a D-scaled
   small-gain test, the mu upper bound of Doyle 1982 for two full blocks,
   itself bounded by the 2x2 matrix of the block norms) then no
   ``M(p)``, ``p`` in ``B``, has an eigenvalue on or outside the unit circle
   (small-gain theorem: ``det(zI - M0 - E_w Delta F_w) = det(zI - M0)
   det(I - Delta F_w R(z) E_w) != 0`` on the circle for every scaled
   ``s Delta``, ``0 <= s <= 1``, so no pole crosses it; Hinrichsen &
   Pritchard, *Mathematical Systems Theory I*, sec. 5.3, structured
   stability radius).
4. ``g`` is bounded rigorously on the circle: on an arc of half-width
   ``eps`` around ``z_j`` the resolvent identity
   ``R(z) = R(z_j) + (z_j - z) R(z_j) R(z)`` gives
   ``||F R(z) E|| <= ||F R_j E|| + eps ||F R_j|| ||R_j E|| / (1 - eps ||R_j||)``
   (when ``eps ||R_j|| < 1``); arcs whose bound is not below 1 are split
   (adaptive), and ``M`` real makes the lower half-circle the mirror image.

Assumptions (stated, not proven here): the floating-point eigenvalues and
singular values of LAPACK are exact to a relative ``1e-9`` (a safety margin
of that size is required on every inequality); the plant is the linear
model of eq. 9-16 at the segment's slope (the benchmark's "linearized loop");
``T``'s frequency and the ``beta`` values are free choices (any choice gives
a valid bound).  A sub-box whose center is unstable ends the search: the
box scaled by ``k`` is then certainly not stable.  A sub-box that fails the
test is split in two along the parameter whose removal shrinks ``dA + dB``
most, until the budget of sub-boxes is spent.

The margin's lower bound is the largest ``k`` (bisection) whose scaled box
is certified at every gear segment: it never exceeds the true margin.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _box_loops as bl

__all__ = ["Certificate", "certify_box", "certified_margin", "subbox_test"]

#: Relative safety margin on every floating-point inequality.
SAFETY = 1e-9


@dataclass(frozen=True)
class Certificate:
    """Outcome of :func:`certify_box` at one scale.

    Attributes
    ----------
    scale : float
        The box scaled by this factor about the nominal.
    certified : bool
        Every sub-box at every segment passed the small-gain test.
    subboxes : int
        Sub-boxes tested (all segments).
    worst_gain : float
        The largest small-gain bound ``g`` among the certified sub-boxes.
    omega : float
        Frequency (rad/s) where the largest ``g`` peaked.
    reason : str
        Why not certified ("" when certified).
    """

    scale: float
    certified: bool
    subboxes: int
    worst_gain: float
    omega: float
    reason: str = ""


def _intervals(loop, lo: np.ndarray, hi: np.ndarray):
    """Physical parameter intervals over a sub-box (the factor map is monotone)."""
    F_lo = loop.box.factor_array(lo)
    F_hi = loop.box.factor_array(hi)
    return bl.physical(loop.bench, F_lo[None]), bl.physical(loop.bench, F_hi[None])


def _chain_abs(a, b, c):
    return np.abs(bl._chain(np.asarray(a), np.asarray(b), np.asarray(c)))


def _deviation_bounds(loop, lo, hi, center, slope):
    """Entrywise bounds ``W_K, W_D`` (4x4) and ``W_B`` of A's lower blocks and B."""
    plo, phi = _intervals(loop, lo, hi)
    pc = bl.physical(loop.bench, loop.box.factor_array(center)[None])

    def stiff(p):
        return _chain_abs(p["k1"][0] * slope, p["k2"][0], p["k3"][0])

    def damp(p):
        return _chain_abs(*p["d"][0]) + np.diag(p["f"][0])

    J_lo, J_hi, J_c = plo["J"][0], phi["J"][0], pc["J"][0]
    out = []
    for f in (stiff, damp):
        S_lo, S_hi, S_c = f(plo), f(phi), f(pc)
        c = S_c / J_c[:, None]
        out.append(np.maximum(S_hi / J_lo[:, None] - c, c - S_lo / J_hi[:, None]))
    wB = max(1 / J_lo[0] - 1 / J_c[0], 1 / J_c[0] - 1 / J_hi[0])
    return out[0], out[1], wB


def _expm_bound(X0: np.ndarray, W: np.ndarray) -> float:
    """``sup ||expm(X) - expm(X0)||_2`` over ``|X - X0| <= W`` (module docstring, step 2)."""
    dX = float(np.linalg.norm(W, 2)) * (1 + SAFETY)
    mu = float(np.linalg.eigvalsh(0.5 * (X0 + X0.T)).max())
    return dX * math.exp(mu + dX)


def _perturbation_sizes(A0, B0, WK, WD, wB, h, w):
    """``(dA, dB)`` of step 2 in the coordinates ``T = diag(I, w I)``."""
    Tinv_A_T = A0.copy()
    Tinv_A_T[:4, 4:] *= w
    Tinv_A_T[4:, :4] /= w
    Wa = np.zeros((8, 8))
    Wa[4:, :4] = WK / w
    Wa[4:, 4:] = WD
    dA = _expm_bound(h * Tinv_A_T, h * Wa)
    dB = math.inf
    b0 = B0 / np.r_[np.ones(4), w * np.ones(4)]
    wb = np.zeros(8)
    wb[4] = wB / w
    scale = np.abs(b0).max()
    for beta in np.geomspace(1e-2, 1e3, 12) / scale:
        X0 = np.zeros((9, 9))
        X0[:8, :8], X0[:8, 8] = h * Tinv_A_T, h * beta * b0
        W = np.zeros((9, 9))
        W[:8, :8], W[:8, 8] = h * Wa, h * beta * wb
        dB = min(dB, _expm_bound(X0, W) / beta)
    return dA, dB


def _block_gain(n11, n12, n21, n22):
    """``min_d ||[[n11, n12/d], [d n21, n22]]||_2`` of nonnegative block norms.

    The optimal ``d = sqrt(n12 / n21)`` makes the matrix symmetric, with norm
    its largest eigenvalue.  It bounds ``||D G D'^-1||`` for the block
    structure of ``Delta`` (the norm of a block matrix never exceeds the
    norm of the matrix of its block norms).
    """
    m = np.sqrt(n12 * n21)
    return 0.5 * (n11 + n22) + np.sqrt(0.25 * (n11 - n22) ** 2 + m ** 2)


def _norm2(X: np.ndarray) -> np.ndarray:
    """Spectral norms of a stack of matrices ``(..., m, n)``.

    The largest eigenvalue of the smaller Gram matrix (``X X^H`` or
    ``X^H X``, LAPACK's Hermitian solver), the vector norm when ``m`` or
    ``n`` is 1.  The Gram matrix's rounding moves its largest eigenvalue by
    a relative ``n^2`` ulp at most, far inside :data:`SAFETY`.
    """
    m, n = X.shape[-2:]
    if min(m, n) == 1:
        return np.sqrt(np.sum(X.real ** 2 + X.imag ** 2, axis=(-2, -1)))
    XH = np.conj(np.swapaxes(X, -1, -2))
    G = X @ XH if m <= n else XH @ X
    return np.sqrt(np.maximum(np.linalg.eigvalsh(G)[..., -1], 0.0))


def _circle_norms(M0T, F, E, scales, theta):
    """Block norms ``n``, row norms ``a``, column norms ``b`` and ``||R||`` at ``e^{j theta}``.

    The two column blocks are ``scales[j] E`` (one ``E``), so each norm that
    involves them is computed once and scaled: ``||X s E|| = s ||X E||`` (up to
    one rounding of the product, far inside :data:`SAFETY`).
    """
    N = M0T.shape[0]
    z = np.exp(1j * theta)
    R = np.linalg.inv(z[:, None, None] * np.eye(N) - M0T)
    FR = [Fi @ R for Fi in F]
    n_unit = [_norm2(X @ E) for X in FR]
    b_unit = _norm2(R @ E)
    n = [[n_unit[i] * scales[j] for j in range(2)] for i in range(2)]
    return n, [_norm2(X) for X in FR], [b_unit * s for s in scales], _norm2(R)


def _small_gain(M0T, F, E, scales, n0: int = 128, depth: int = 12, max_points: int = 8000,
                chunk: int = 64, threads: int = 1):
    """Rigorous upper bound of the D-scaled ``max_{|z|=1} ||F (zI - M0T)^-1 E||`` (step 4).

    ``F = (F1, F2)`` and ``(scales[0] E, scales[1] E)``: the rows and columns
    of the two blocks of ``Delta``; at each frequency the block gains are scaled by the
    best ``d`` (:func:`_block_gain`), which the small-gain argument allows
    frequency by frequency (the perturbation commutes with ``diag(d1 I, d2 I)``).
    The frequencies of a refinement level are computed in chunks of
    ``chunk`` on ``threads`` threads (the same numbers whatever the threads).
    Returns ``(bound, theta)`` with the angle of the largest sampled value;
    ``bound`` is ``inf`` once a sampled value reaches 1 (the test fails).
    """
    theta = (np.arange(n0) + 0.5) * math.pi / n0
    eps = np.full(n0, 0.5 * math.pi / n0)
    best, best_theta, worst_bound, used = 0.0, 0.0, 0.0, 0

    for _ in range(depth + 1):
        parts = bl.thread_map(lambda th: _circle_norms(M0T, F, E, scales, th),
                              [theta[i:i + chunk] for i in range(0, len(theta), chunk)],
                              threads)
        n = [[np.concatenate([p[0][i][j] for p in parts]) for j in range(2)] for i in range(2)]
        a = [np.concatenate([p[1][i] for p in parts]) for i in range(2)]
        b = [np.concatenate([p[2][j] for p in parts]) for j in range(2)]
        r = np.concatenate([p[3] for p in parts])
        used += len(theta)
        g = _block_gain(n[0][0], n[0][1], n[1][0], n[1][1])
        i = int(np.argmax(g))
        if g[i] > best:
            best, best_theta = float(g[i]), float(theta[i])
        if best >= 1.0 - SAFETY:
            return math.inf, best_theta
        er = eps * r
        ok = er < 1
        grow = np.where(ok, eps / np.where(ok, 1 - er, 1), np.inf)
        with np.errstate(invalid="ignore"):
            nb = [[n[i][j] + grow * a[i] * b[j] for j in range(2)] for i in range(2)]
            bound = np.where(ok, _block_gain(nb[0][0], nb[0][1], nb[1][0], nb[1][1]), np.inf)
        bound *= 1 + SAFETY
        done = bound < 1.0 - SAFETY
        if np.any(done):
            worst_bound = max(worst_bound, float(bound[done].max()))
        if np.all(done):
            return max(worst_bound, best), best_theta
        if used + 4 * int((~done).sum()) > max_points:
            return math.inf, best_theta
        th, ep = theta[~done], eps[~done] / 4
        theta = (th[:, None] + ep[:, None] * np.array([-3.0, -1.0, 1.0, 3.0])).ravel()
        eps = np.repeat(ep, 4)
    return math.inf, best_theta


def subbox_test(loop, lo: np.ndarray, hi: np.ndarray, segment: int):
    """Small-gain test of one sub-box ``[lo, hi]`` (normalized) at one gear segment.

    Returns ``(status, g, omega, (dA, dB))`` with status ``"certified"``,
    ``"unstable"`` (the center's loop is unstable: a destabilizing point)
    or ``"failed"`` (the test is inconclusive).
    """
    center = 0.5 * (lo + hi)
    slope = float(loop.slopes[segment])
    F = loop.box.factor_array(center)[None]
    A, B = bl.continuous_stack(loop.bench, F, [slope])
    A0, B0 = A[0, 0], B[0, 0]
    n = 8
    Mb = np.zeros((n + 1, n + 1))
    Mb[:n, :n], Mb[:n, n] = A0 * loop.h, B0 * loop.h
    import scipy.linalg  # here: an evaluation imports this package, not scipy
    E = scipy.linalg.expm(Mb)
    M0 = loop.structure.matrices(E[:n, :n], E[:n, n])
    if np.abs(np.linalg.eigvals(M0)).max() >= 1.0 - SAFETY:
        return "unstable", math.inf, math.nan, (math.nan, math.nan)
    WK, WD, wB = _deviation_bounds(loop, lo, hi, center, slope)
    kdiag = np.abs(np.diag(A0[4:, :4]))
    w = math.sqrt(kdiag.max())
    dA, dB = _perturbation_sizes(A0, B0, WK, WD, wB, loop.h, w)
    N = M0.shape[0]
    s = np.ones(N)
    s[4:8] = w
    M0T = M0 * s[None, :] / s[:, None]
    Ecol = np.zeros((N, n))
    Ecol[:n, :n] = np.eye(n)
    F1 = np.zeros((n, N))
    F1[:, :n] = np.eye(n)
    F2 = (loop.structure.u_row * s)[None, :]
    g, th = _small_gain(M0T, (F1, F2), Ecol, (dA, dB), threads=getattr(loop, "threads", 1))
    status = "certified" if g < 1.0 - SAFETY else "failed"
    return status, g, th / loop.h, (dA, dB)


def _split_dim(loop, lo, hi, segment) -> int:
    """The parameter whose collapse (to its midpoint) shrinks dA + dB most."""
    center = 0.5 * (lo + hi)
    slope = float(loop.slopes[segment])
    F = loop.box.factor_array(center)[None]
    A, B = bl.continuous_stack(loop.bench, F, [slope])
    w = math.sqrt(np.abs(np.diag(A[0, 0][4:, :4])).max())
    best, best_d = None, 0
    for d in range(len(lo)):
        if hi[d] - lo[d] <= 0:
            continue
        l2, h2 = lo.copy(), hi.copy()
        l2[d] = h2[d] = center[d]
        WK, WD, wB = _deviation_bounds(loop, l2, h2, center, slope)
        v = sum(_perturbation_sizes(A[0, 0], B[0, 0], WK, WD, wB, loop.h, w))
        if best is None or v < best:
            best, best_d = v, d
    return best_d


def certify_box(loop, scale: float, budget: int = 64) -> Certificate:
    """Certify the box scaled by ``scale`` at every gear segment (module docstring).

    Parameters
    ----------
    loop : BoxLoop
        Controller and box (``robustdesign.analysis.robust.BoxLoop``).
    scale : float
        Scale of the box about its nominal (normalized coordinates in
        ``[-scale, scale]``).
    budget : int
        Sub-boxes per gear segment before giving up.

    Returns
    -------
    Certificate

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> from robustdesign.analysis.robust import BoxLoop
    >>> loop = BoxLoop(reference_pid(), UncertaintyBox.from_ranges({"k1": 0.3}))
    >>> c = certify_box(loop, 0.003)
    >>> c.certified, c.worst_gain < 1
    (True, True)
    """
    total, worst, omega = 0, 0.0, math.nan
    dim = loop.box.dim
    for seg in range(loop.slopes.size):
        queue = [(-scale * np.ones(dim), scale * np.ones(dim))]
        used = 0
        while queue:
            lo, hi = queue.pop()
            used += 1
            total += 1
            status, g, om, _ = subbox_test(loop, lo, hi, seg)
            if status == "unstable":
                return Certificate(scale, False, total, worst, omega,
                                   f"unstable sub-box center at segment {seg}")
            if status == "certified":
                if g > worst:
                    worst, omega = g, om
                continue
            if used + len(queue) + 2 > budget:
                return Certificate(scale, False, total, worst, omega,
                                   f"budget of {budget} sub-boxes spent at segment {seg}")
            d = _split_dim(loop, lo, hi, seg)
            mid = 0.5 * (lo[d] + hi[d])
            a_hi, b_lo = hi.copy(), lo.copy()
            a_hi[d], b_lo[d] = mid, mid
            queue += [(lo, a_hi), (b_lo, hi)]
    return Certificate(scale, True, total, worst, omega)


def certified_margin(loop, k_max: float, budget: int = 32, rel_tol: float = 0.05,
                     max_steps: int = 5, seconds: float | None = None):
    """Largest certified scale in ``(0, k_max]`` by bisection; ``(None, last)`` if none.

    A bisection on a certificate that is not monotone in the scale (a larger
    box may pass where a smaller one spent its budget) still returns a
    certified scale: every value returned passed :func:`certify_box`.
    ``seconds`` caps the time: the search stops with the best scale
    certified so far.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> from robustdesign.analysis.robust import BoxLoop
    >>> loop = BoxLoop(reference_pid(), UncertaintyBox.from_ranges({"k1": 0.3}))
    >>> k, cert = certified_margin(loop, 0.04, budget=4, max_steps=1)
    >>> k is not None and k <= 0.04 and cert.certified
    True
    """
    import time

    t_end = math.inf if seconds is None else time.perf_counter() + seconds
    lo_k, cert_lo = 0.0, None
    hi_k = float(k_max)
    c = certify_box(loop, hi_k, budget)
    if c.certified:
        return hi_k, c
    last = c
    # geometric search down for a first certified scale, then bisection
    k = hi_k / 4
    while k > float(k_max) * 1e-4 and time.perf_counter() < t_end:
        c = certify_box(loop, k, budget)
        if c.certified:
            lo_k, cert_lo = k, c
            break
        hi_k, last = k, c
        k /= 4
    if cert_lo is None:
        return None, last
    for _ in range(max_steps):
        if hi_k - lo_k <= rel_tol * lo_k or time.perf_counter() > t_end:
            break
        mid = 0.5 * (lo_k + hi_k)
        c = certify_box(loop, mid, budget)
        if c.certified:
            lo_k, cert_lo = mid, c
        else:
            hi_k = mid
    return lo_k, cert_lo
