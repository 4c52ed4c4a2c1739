"""The pole region of the fixed-order design, its loop vertices and their LMI conditions.

A :class:`Region` is the disk ``|z - c| < r``; a :class:`Vertex` is one member's
closed loop, affine in the controller variable ``Omega``; ``region_lmi``
and ``h2_lmis`` are the dilated conditions of de Oliveira, Bernussou &
Geromel (1999) and de Oliveira, Geromel & Bernussou (2002) (see
:mod:`robustdesign.design.lmi.fixed_order`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ...analysis.family import FamilyMember
from .._lmi_tools import sym

__all__ = ["Region", "STABLE", "Vertex"]

#: A region ``|center| + radius`` up to this above 1 still lies inside the unit circle
#: (rounding of a radius computed from a decay rate).
DISK_RTOL = 1e-12


@dataclass(frozen=True)
class Vertex:
    """One closed-loop vertex: ``A_cl = A0 + B0 Omega C0`` and its H2 channel.

    ``performance`` is False for the vertices without an H2 bound: the
    stability-only vertices (the loop-gain and delay tests), which get the
    unit disk instead of the design region, and the box vertices of
    :func:`~robustdesign.design.lmi.fixed_order.fixed_order` (``in_region``
    True: the design region, no H2 bound).
    """

    name: str
    A0: np.ndarray
    B0: np.ndarray
    C0: np.ndarray
    Bw: np.ndarray
    Cz: np.ndarray
    Dzu: np.ndarray
    Dyw: np.ndarray
    performance: bool = True
    in_region: bool = False

    def pole_region(self, region: "Region") -> "Region":
        """The region this vertex's poles must lie in: ``region``, or the unit disk
        (:data:`STABLE`) for a stability-only vertex."""
        return region if (self.performance or self.in_region) else STABLE

    def transformed(self, L: np.ndarray) -> "Vertex":
        """The same vertex in the state coordinates ``x = L x~`` (Omega unchanged)."""
        Li = np.linalg.inv(L)
        return Vertex(self.name, Li @ self.A0 @ L, Li @ self.B0, self.C0 @ L, Li @ self.Bw,
                      self.Cz @ L, self.Dzu, self.Dyw, self.performance,
                      self.in_region)

    def closed_loop(self, Om):
        """``(A, B, C, D)`` of the loop; affine in ``Om`` (numpy or cvxpy)."""
        A = self.A0 + self.B0 @ Om @ self.C0
        B = self.Bw + self.B0 @ Om @ self.Dyw
        C = self.Cz + self.Dzu @ Om @ self.C0
        D = self.Dzu @ Om @ self.Dyw
        return A, B, C, D


def _loop_scaling(A, Bu, Cy, Om) -> np.ndarray:
    """Diagonal balancing (``scipy.linalg.matrix_balance``) of the loop's state matrix."""
    n, nk = A.shape[0], Om.shape[0] - 1
    Acl = np.block([[A + Bu @ Om[nk:, nk:] @ Cy, Bu @ Om[nk:, :nk]],
                    [Om[:nk, nk:] @ Cy, Om[:nk, :nk]]])
    _, (T, _) = scipy.linalg.matrix_balance(Acl, permute=False, separate=True)
    return T


def vertex_lmis(member: FamilyMember, nk: int, ky: np.ndarray, Om_ref=None, gain: float = 1.0,
            delay: int | None = None, performance: bool = True, in_region: bool = False,
            weights=(1e3, 1.0), sigma: float = 1e-4) -> Vertex:
    """Augmented plant ``[x; delay line; xi]`` of one member, measured ``[e; xi] * ky``."""
    d = member.delay if delay is None else int(delay)
    m = member if d == member.delay else FamilyMember.from_plant(
        member.model, member.plant, member.segment, member.h, d)
    Ad, Bd, Cd = (np.asarray(M, dtype=float) for M in (m.discrete.A, m.discrete.B, m.discrete.C))
    n = Ad.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = Ad
    A[n, :n] = -m.h * Cd[0]                          # xi+ = xi + h e, e = -y
    A[n, n] = 1.0
    Bu = np.vstack([gain * Bd[:, :1], [[0.0]]])
    Bwv = np.vstack([Bd[:, 1:3], np.zeros((1, 2))])
    Cy = np.vstack([np.hstack([-Cd[:1], [[0.0]]]), np.eye(1, n + 1, n)]) * ky[:, None]
    Dn = np.array([[-sigma], [0.0]]) * ky[:, None]                # noise on e
    # scale the plant states (diagonal balancing of the loop with Om_ref) for conditioning
    T = np.ones(n + 1) if Om_ref is None else _loop_scaling(A, Bu, Cy, Om_ref)[:n + 1]
    Ti = 1 / T
    A, Bu, Bwv, Cy = A * Ti[:, None] * T[None, :], Bu * Ti[:, None], Bwv * Ti[:, None], Cy * T
    Cz = np.vstack([weights[0] * np.hstack([Cd[1], [0.0]]) * T, np.zeros((1, n + 1))])
    N = n + 1 + nk
    A0 = scipy.linalg.block_diag(A, np.zeros((nk, nk)))
    B0 = np.block([[np.zeros((n + 1, nk)), Bu], [np.eye(nk), np.zeros((nk, 1))]])
    C0 = np.block([[np.zeros((nk, n + 1)), np.eye(nk)], [Cy, np.zeros((2, nk))]])
    Bw = np.vstack([np.hstack([Bwv, np.zeros((n + 1, 1))]), np.zeros((nk, 3))])
    Dyw = np.vstack([np.zeros((nk, 3)), np.hstack([np.zeros((2, 2)), Dn])])
    Czl = np.hstack([Cz, np.zeros((2, nk))])
    Dzu = np.zeros((2, nk + 1))
    Dzu[1, nk] = weights[1] * gain
    name = (m.name + (f" x{gain:g}" if gain != 1.0 else "")
            + (f" delay {d}" if d != member.delay else ""))
    return Vertex(name, A0, B0, C0, Bw, Czl, Dzu, Dyw, performance, in_region)


@dataclass(frozen=True)
class Region:
    """The disk ``|z - center| < radius`` of the z-plane (an LMI region).

    Examples
    --------
    >>> Region(0.0, 0.999).contains(np.array([0.5, 0.9995]))
    array([ True, False])
    """

    center: float
    radius: float

    def __post_init__(self):
        if not (self.radius > 0 and abs(self.center) + self.radius <= 1.0 + DISK_RTOL):
            raise ValueError(f"the region |z - {self.center}| < {self.radius} must be a disk "
                             "inside the unit circle (|center| + radius <= 1)")

    def contains(self, poles) -> np.ndarray:
        """True for the poles strictly inside the disk."""
        return np.abs(np.asarray(poles) - self.center) < self.radius

    @property
    def decay_rate(self) -> float:
        """Smallest guaranteed decay rate ``-ln(center + radius) / h`` per sample."""
        return -float(np.log(self.center + self.radius))


#: The unit disk, shrunk by 1e-6: plain stability for the stability-only vertices.
STABLE = Region(0.0, 1.0 - 1e-6)


def region_lmi(P, G, A, region: Region):
    """de Oliveira et al. (1999): ``[[P, (A - cI) G / r], [*, G + G^T - P]]``."""
    import cvxpy as cp

    n = A.shape[0]
    AG = (A - region.center * np.eye(n)) @ G / region.radius
    blocks = [[P, AG], [AG.T, G + G.T - P]]
    return sym(cp.bmat(blocks)) if _is_expr(P, G, A) else sym(np.block(blocks))


def h2_lmis(P, G, W, A, B, C, D):
    """de Oliveira, Geromel & Bernussou (2002), extended H2 conditions."""
    import cvxpy as cp

    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    Z = np.zeros
    S = G + G.T - P
    b1 = [[P, A @ G, B], [(A @ G).T, S, Z((n, m))], [B.T, Z((m, n)), np.eye(m)]]
    b2 = [[W, C @ G, D], [(C @ G).T, S, Z((n, m))], [D.T, Z((m, n)), np.eye(m)]]
    mk = (lambda b: sym(cp.bmat(b))) if _is_expr(P, G, W, A, B, C, D) else \
        (lambda b: sym(np.block(b)))
    return mk(b1), mk(b2)


def _is_expr(*xs) -> bool:
    import cvxpy as cp
    return any(isinstance(x, cp.Expression) for x in xs)
