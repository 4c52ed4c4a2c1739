"""Scrambled Sobol' points, the same as :class:`scipy.stats.qmc.Sobol`, without its import.

Importing :mod:`scipy.stats` costs about a second, most of a ``robust``
command's start; the box samples need only the sequence.  The points are
those of ``scipy.stats.qmc.Sobol(d, scramble=True, seed=seed).random(n)``
bit for bit (a test compares them), built in three steps:

1. Direction numbers (Bratley and Fox, "Algorithm 659", ACM TOMS 14(1),
   1988, sec. 2): from a primitive polynomial ``x^s + a_1 x^{s-1} + ... + 1``
   and initial ``m_1..m_s``, ``m_j = 2^s m_{j-s} xor m_{j-s} xor_k a_k 2^k
   m_{j-k}``, scaled to ``v_j = m_j 2^{B-j}`` (B = 30 bits); the
   polynomials and initial values of Joe and Kuo (2008, file
   ``data/sobol_joe_kuo_6.txt``).
2. Linear matrix scrambling and a digital shift (Matousek, "On the L2
   discrepancy for anchored boxes", J. Complexity 14, 1998): each dimension's
   ``v_j`` is multiplied over GF(2) by a random lower-triangular bit matrix
   with a unit diagonal, and the points are xored with a random shift; the
   bits are drawn from ``numpy.random.default_rng(seed)`` in scipy's order
   (the shift's bits, then the matrices').
3. Point ``k`` is the shift xored with the ``v_b`` of the set bits of the
   Gray code ``k xor (k >> 1)`` (Antonov and Saleev, 1979), times ``2^-B``.

Dimensions beyond the table fall back to scipy.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["sobol_points", "MAX_DIM"]

BITS = 30
_TABLE = Path(__file__).with_name("data") / "sobol_joe_kuo_6.txt"


@lru_cache(maxsize=1)
def _table() -> tuple[tuple[int, int, tuple[int, ...]], ...]:
    """``(s, a, m)`` of dimensions 2, 3, ... from the data file."""
    rows = []
    for line in _TABLE.read_text().splitlines():
        if line.startswith("#") or line.startswith("d "):
            continue
        d, s, a, *m = (int(x) for x in line.split())
        if d != len(rows) + 2 or len(m) != s:
            raise RuntimeError(f"{_TABLE}: malformed row {line!r}")
        rows.append((s, a, tuple(m)))
    return tuple(rows)


MAX_DIM = 64


def _directions(dim: int) -> np.ndarray:
    """Unscrambled direction numbers ``v (dim, BITS)``, uint32, column ``j`` worth ``2^{B-1-j}``."""
    m = np.zeros((dim, BITS), dtype=np.int64)
    m[0] = 1
    for d, (s, a, init) in enumerate(_table()[:dim - 1], start=1):
        m[d, :s] = init
        for j in range(s, BITS):
            new = m[d, j - s] ^ (m[d, j - s] << s)
            for k in range(1, s):
                if (a >> (s - 1 - k)) & 1:
                    new ^= m[d, j - k] << k
            m[d, j] = new
    return (m << (BITS - 1 - np.arange(BITS))).astype(np.uint32)


def _scrambled(v: np.ndarray, seed) -> tuple[np.ndarray, np.ndarray]:
    """Direction numbers after the linear matrix scramble, and the digital shift."""
    dim = v.shape[0]
    rng = np.random.default_rng(seed)
    shift_bits = rng.integers(2, size=(dim, BITS), dtype=np.uint32)
    shift = (shift_bits.astype(np.uint64) << np.arange(BITS, dtype=np.uint64)).sum(axis=1)
    L = np.tril(rng.integers(2, size=(dim, BITS, BITS), dtype=np.uint32))
    L[:, np.arange(BITS), np.arange(BITS)] = 1
    # row p of L as a B-bit number, its column 0 the most significant bit
    rows = (L.astype(np.uint64) << np.arange(BITS - 1, -1, -1, dtype=np.uint64)).sum(axis=2)
    # bit (B-1-p) of the scrambled v_j is the parity of (row p) & v_j
    parity = np.bitwise_count(rows[:, :, None] & v[:, None, :].astype(np.uint64)) & 1
    weights = np.uint64(1) << np.arange(BITS - 1, -1, -1, dtype=np.uint64)
    out = (parity.astype(np.uint64) * weights[None, :, None]).sum(axis=1)
    return out.astype(np.uint32), shift.astype(np.uint32)


def sobol_points(dim: int, n: int, seed) -> np.ndarray:
    """The first ``n`` points of the scrambled Sobol' sequence in ``[0, 1)^dim``, float (n, dim).

    ``scipy.stats.qmc.Sobol(dim, scramble=True, seed=seed).random(n)``.
    """
    if dim > MAX_DIM or n > 2 ** BITS:
        import warnings

        from scipy.stats import qmc

        with warnings.catch_warnings():  # balance warning for n not a power of 2
            warnings.simplefilter("ignore", UserWarning)
            return qmc.Sobol(d=dim, scramble=True, seed=seed).random(int(n))
    v, shift = _scrambled(_directions(dim), seed)
    k = np.arange(n, dtype=np.uint64)
    gray = k ^ (k >> np.uint64(1))
    x = np.broadcast_to(shift, (n, dim)).copy()
    for b in range(BITS):
        on = ((gray >> np.uint64(b)) & np.uint64(1)).astype(bool)
        x[on] ^= v[:, b]
    return x * (1.0 / 2 ** BITS)
