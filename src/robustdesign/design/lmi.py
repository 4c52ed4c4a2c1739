"""Controller synthesis by linear matrix inequalities (cvxpy, Clarabel by default).

Two designs:

(a) :func:`hinf_lmi` - **full-order H-infinity synthesis**, continuous time,
    by the LMI characterization of Gahinet & Apkarian (1994, "A linear
    matrix inequality approach to H-infinity control", *Int. J. Robust
    Nonlinear Control* 4, 421-448, Theorem 4.3): a controller with
    ``||T_zw||_inf < gamma`` exists iff there are symmetric ``R, S`` with::

        [N12 0]^T [A R + R A^T   R C1^T   B1    ] [N12 0]
        [0   I]   [C1 R          -gamma I D11   ] [0   I]  < 0
                  [B1^T          D11^T  -gamma I]

        [N21 0]^T [A^T S + S A   S B1     C1^T  ] [N21 0]
        [0   I]   [B1^T S        -gamma I D11^T ] [0   I]  < 0
                  [C1            D11    -gamma I]

        [[R, I], [I, S]] >= 0

    with ``N12``, ``N21`` bases of the null spaces of ``[B2^T, D12^T]`` and
    ``[C2, D21]``.  ``gamma`` enters linearly, so the optimal gamma is one
    semidefinite program (solved in balanced, time-scaled coordinates; gamma
    is invariant).  The controller is then built at ``gamma (1 + margin)``
    from the equivalent change-of-variables LMI of Scherer, Gahinet &
    Chilali (1997, *IEEE TAC* 42(7), 896-911), which returns the controller
    matrices in closed form, and its closed-loop norm is recomputed
    independently (``control.norm``).  Input: the generalized plant of
    :func:`hinf_plant` or any continuous python-control ``StateSpace``;
    ``control.hinfsyn`` (SLICOT SB10AD, two Riccati equations) solves the
    same problem for the cross-check.

(b) :func:`fixed_order` - **fixed-order robust design** for many family
    members at once, discrete time.  The closed loop of member ``i`` with
    the controller ``Omega`` is affine in ``Omega``:
    ``A_i(Omega) = A0_i + B0_i Omega C0_i`` (the plant is augmented with the
    integrator ``xi+ = xi + h e``; ``Omega`` maps ``[e; xi]`` to ``u``
    through ``n_c - 1`` free states).  For each vertex it asks

    * D-stability in the disk ``|z - c| < r``: ``(A_i - c I) / r`` is Schur,
      by the dilated condition of de Oliveira, Bernussou & Geromel (1999, "A
      new discrete-time robust stability condition", *Systems & Control
      Letters* 37, 261-265, Theorem 1)::

          [[P, (A_i - c I) G / r], [*, G + G^T - P]] > 0

    * an H2 bound ``||T_i||_2^2 < mu`` on the weighted channel
      ``(w, v, noise) -> (z, u)``, by the extended H2 characterization of
      de Oliveira, Geromel & Bernussou (2002, *Int. J. Control* 75(9),
      666-679, Theorem 3)::

          [[P, A_i G, B_i], [*, G + G^T - P, 0], [*, *, I]] > 0
          [[W, C_i G, D_i], [*, G + G^T - P, 0], [*, *, I]] > 0,  tr W < mu

    The conditions are bilinear in ``(Omega, G)``; with ``G`` frozen they are
    LMIs in ``(Omega, P, W, mu)`` (the controller parametrization of de
    Oliveira, Geromel & Bernussou 2002, section 4).  The iteration freezes
    ``G`` at a certificate of the *current* loop and takes one convex step:
    each vertex is put in the real modal coordinates of its current loop,
    where ``G = I`` certifies the region with the largest margin the poles
    allow, and the H2 slack is the loop's Gramian.  The current controller is
    feasible for every step, so each step can only improve on it.

    * Phase 1 (only when the start is outside the region): bisection on the
      disk radius, each trial one LMI; the loop is re-linearized after each
      accepted step.  If the requested region is not reached within the
      iteration budget, the result is ``status = "infeasible"`` with no
      controller (the convex steps found no controller; not a proof that
      none exists).
    * Phase 2: minimize ``mu`` inside the region; after each step the exact
      H2 norms are computed from Lyapunov equations (:func:`certify`, also
      the returned certificates), and the best controller is kept, so the
      printed certified value decreases monotonically.

    The optimization uses a vertex subset; afterwards the region is verified
    on every member of the family, and violators are added as vertices
    (cutting planes) for another round.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..analysis.family import FamilyMember, PlantFamily
from ..benchmark import Benchmark, load_benchmark
from ..controller import DiscreteController
from ._lmi_tools import DEFAULT_SOLVER, SolverError, min_eig, null_basis, solve, sym
from .result import DesignResult

__all__ = ["HinfLMIResult", "hinf_plant", "hinf_lmi", "SolverError", "Region", "Vertex",
           "FixedOrderResult", "fixed_order", "certify", "STABLE"]


# -- (a) full-order H-infinity by LMIs -------------------------------------------------
def hinf_plant(member: FamilyMember, tool_weight: float = 3e4, control_weight: float = 1e-2,
               noise_weight: float = 1e-4):
    """Continuous generalized plant ``P`` for the LMI/Riccati cross-check::

            w1 (torque disturbance, Nm) --+
                                          v
            u ------------------------> (+)--> arm --+--> z1 = tool_weight * z
            |                                        +--> y  = qm + noise_weight * w2
            +---------------------------------------------> z2 = control_weight * u

    Inputs ``(w1, w2, u)``, outputs ``(z1, z2, y)`` (one measurement, one
    control): the standard regular problem (``D12 = [0; rho]``, ``D21 = [0,
    eps]``, ``D11 = D22 = 0``).

    Examples
    --------
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> P = hinf_plant(m)
    >>> P.ninputs, P.noutputs, P.nstates
    (3, 3, 8)
    """
    import control

    pl = member.plant
    A, Bu, Cy, E = (np.asarray(M, dtype=float) for M in (pl.A, pl.B[:, :1], pl.C, pl.E))
    B = np.hstack([Bu, np.zeros_like(Bu), Bu])
    C = np.vstack([tool_weight * E, np.zeros_like(E), Cy])
    D = np.zeros((3, 3))
    D[1, 2], D[2, 1] = control_weight, noise_weight
    return control.ss(A, B, C, D, inputs=["w1", "w2", "u"], outputs=["z1", "z2", "y"],
                      name="hinf_plant")


@dataclass(frozen=True)
class HinfLMIResult:
    """Full-order H-infinity synthesis by LMIs (Gahinet & Apkarian 1994).

    Attributes
    ----------
    gamma : float
        Optimal gamma of the LMIs (the infimum, to solver accuracy).
    gamma_controller : float
        The gamma at which the controller was reconstructed (slightly above).
    controller : control.StateSpace
        Continuous controller ``u = K y`` (positive-feedback convention of
        ``control.hinfsyn``).
    R, S : ndarray
        Certificates at ``gamma_controller`` (strictly feasible there), in the
        coordinates the LMIs were solved
        in: states scaled by the balancing ``T`` and time by ``w0``
        (``scaling = (T, w0)``: ``A' = T^-1 A T / w0``, ``B' = T^-1 B / sqrt(w0)``,
        ``C' = C T / sqrt(w0)``; gamma is invariant).
    closed_loop_norm : float
        ``||T_zw||_inf`` of the loop with the controller, computed
        independently (``control.norm``).
    solver_time : float
        Seconds in the SDP solver (all three problems).
    """

    gamma: float
    gamma_controller: float
    controller: object
    R: np.ndarray
    S: np.ndarray
    closed_loop_norm: float
    solver_time: float
    lmis: dict = field(default_factory=dict, repr=False)
    scaling: tuple = (None, 1.0)

    def certificate_eigenvalues(self) -> dict[str, float]:
        """Smallest eigenvalue of each certified matrix (all must be >= 0).

        The two projected Riccati LMIs are negated (so ``< 0`` becomes ``> 0``).
        """
        return {k: min_eig(f(self.R, self.S, self.gamma_controller)) for k, f in self.lmis.items()}

    def __str__(self) -> str:
        eig = ", ".join(f"{k} {v:.3g}" for k, v in self.certificate_eigenvalues().items())
        return (f"H-infinity by LMIs (Gahinet & Apkarian 1994), full order "
                f"{self.controller.nstates}\n  gamma (LMI optimum)      {self.gamma:.6g}\n"
                f"  gamma (reconstruction)   {self.gamma_controller:.6g}\n"
                f"  closed-loop norm         {self.closed_loop_norm:.6g}\n"
                f"  certificate min eig      {eig}\n"
                f"  solver time              {self.solver_time:.2f} s")


def _partition(P, nmeas: int, ncon: int):
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    m1, p1 = B.shape[1] - ncon, C.shape[0] - nmeas
    if m1 < 1 or p1 < 1:
        raise ValueError(f"the plant needs at least one w and one z besides {ncon} control(s) "
                         f"and {nmeas} measurement(s); it has {B.shape[1]} inputs and "
                         f"{C.shape[0]} outputs")
    if np.abs(D[p1:, m1:]).max() > 0:
        raise ValueError("hinf_lmi needs D22 = 0 (no feedthrough from u to y)")
    return A, B[:, :m1], B[:, m1:], C[:p1], C[p1:], D[:p1, :m1], D[:p1, m1:], D[p1:, :m1]


def _scaling(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Diagonal state scaling ``T`` (balancing) and time scale ``w0`` of ``A``."""
    _, T = scipy.linalg.matrix_balance(A, permute=False, separate=False)
    w0 = max(float(np.abs(np.linalg.eigvals(A)).max()), 1e-6)
    return T, w0


def _riccati_lmis(A, B1, B2, C1, C2, D11, D12, D21):
    """Functions ``(R, S, gamma) -> matrix`` that must be >= 0 (numpy or cvxpy)."""
    n, m1, p1 = A.shape[0], B1.shape[1], C1.shape[0]
    N12 = null_basis(np.hstack([B2.T, D12.T]))
    N21 = null_basis(np.hstack([C2, D21]))
    W1 = scipy.linalg.block_diag(N12, np.eye(m1))
    W2 = scipy.linalg.block_diag(N21, np.eye(p1))

    def bmat(blocks):
        import cvxpy as cp
        return cp.bmat(blocks) if any(isinstance(b, cp.Expression) for r in blocks
                                      for b in r) else np.block(blocks)

    def lmi_R(R, S, g):
        M = bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                  [C1 @ R, -g * np.eye(p1), D11],
                  [B1.T, D11.T, -g * np.eye(m1)]])
        return -(W1.T @ M @ W1)

    def lmi_S(R, S, g):
        M = bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                  [B1.T @ S, -g * np.eye(m1), D11.T],
                  [C1, D11, -g * np.eye(p1)]])
        return -(W2.T @ M @ W2)

    def coupling(R, S, g):
        return bmat([[R, np.eye(n)], [np.eye(n), S]])

    return {"projected LMI (R)": lmi_R, "projected LMI (S)": lmi_S, "coupling [R I; I S]": coupling}


def hinf_lmi(P, nmeas: int = 1, ncon: int = 1, solver: str = DEFAULT_SOLVER,
             reconstruction_margin: float = 5e-3) -> HinfLMIResult:
    """Full-order continuous H-infinity synthesis by LMIs (module docstring, (a)).

    Parameters
    ----------
    P : control.StateSpace
        Continuous generalized plant, inputs ``(w, u)``, outputs ``(z, y)``,
        ``D22 = 0``.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    solver : str
        cvxpy SDP solver (default Clarabel).
    reconstruction_margin : float
        The controller is rebuilt at ``gamma (1 + margin)``, where the
        certificates are strictly feasible and well conditioned.

    Returns
    -------
    HinfLMIResult

    Raises
    ------
    SolverError
        The solver is missing or failed, or the LMIs are infeasible.

    Examples
    --------
    A first-order example (Gahinet & Apkarian's conditions are exact, so
    the LMI gamma equals the Riccati one of ``control.hinfsyn``):

    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> r = hinf_lmi(P)
    >>> _, _, g, _ = control.hinfsyn(P, 1, 1)
    >>> bool(abs(r.gamma / g - 1) < 1e-2), bool(r.closed_loop_norm <= r.gamma_controller * 1.001)
    (True, True)
    """
    import cvxpy as cp

    A, B1, B2, C1, C2, D11, D12, D21 = _partition(P, nmeas, ncon)
    T, w0 = _scaling(A)
    Ti = np.diag(1 / np.diag(T))
    sA, sq = Ti @ A @ T / w0, 1 / np.sqrt(w0)
    # u and y in units that make B2 and C2 of order one (gamma does not change)
    ku = 1 / np.abs(np.vstack([sq * Ti @ B2, D12])).max()
    ky = 1 / np.abs(np.hstack([sq * C2 @ T, D21])).max()
    scaled = (sA, sq * Ti @ B1, ku * sq * Ti @ B2, sq * C1 @ T, ky * sq * C2 @ T, D11,
              ku * D12, ky * D21)
    lmis = _riccati_lmis(*scaled)
    n = A.shape[0]
    R, S = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    eps = 1e-9
    cons = [sym(f(R, S, g)) >> eps * np.eye(f(np.eye(n), np.eye(n), 1.0).shape[0])
            for f in lmis.values()]
    prob = cp.Problem(cp.Minimize(g), cons)
    status, t1 = solve(prob, solver)
    if status not in ("optimal", "optimal_inaccurate") or g.value is None:
        raise SolverError(f"hinf_lmi: the gamma LMIs are {status} (solver {solver}); "
                          "check stabilizability/detectability of the plant")
    gamma = float(g.value)
    gk = gamma * (1 + reconstruction_margin)
    Rs, Ss, t3 = _feasible_at(lmis, n, gk, solver)
    # z scaled by 1 / gamma so that the reconstruction LMI is posed at 1 + margin
    zs = list(scaled)
    zs[3], zs[5], zs[6] = scaled[3] / gamma, scaled[5] / gamma, scaled[6] / gamma
    K, t2 = _reconstruct(tuple(zs), 1 + reconstruction_margin, solver)
    K = _unscale(K, w0, ku, ky)
    cl_norm = _closed_loop_norm(P, K, nmeas, ncon)
    return HinfLMIResult(gamma, gk, K, Rs, Ss, cl_norm, t1 + t2 + t3, lmis, (T, w0, ku, ky))


def _feasible_at(lmis, n, gamma, solver):
    """Certificates ``R, S`` strictly feasible at a fixed ``gamma`` (best centred)."""
    import cvxpy as cp

    R, S, t = (cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True),
               cp.Variable())
    cons = [sym(f(R, S, gamma)) >> t * np.eye(f(np.eye(n), np.eye(n), 1.0).shape[0])
            for f in lmis.values()]
    cons += [R << 1e4 * np.eye(n), S << 1e4 * np.eye(n)]
    status, sec = solve(cp.Problem(cp.Maximize(t), cons), solver)
    if status not in ("optimal", "optimal_inaccurate") or R.value is None:
        raise SolverError(f"hinf_lmi: the certificates at gamma = {gamma:.6g} are {status}")
    return sym(R.value), sym(S.value), sec


def _reconstruct(plant, gamma, solver):
    """Controller at ``gamma`` by the change of variables of Scherer, Gahinet & Chilali.

    (1997, "Multiobjective output-feedback control via LMI optimization",
    *IEEE TAC* 42(7), eq. (26) and the inversion of sec. IV-B): one LMI in
    ``X, Y, A^, B^, C^, D^`` (``Y`` in the ``A Y + Y A^T`` block), then
    ``M N^T = I - Y X`` with ``M = I``.
    """
    import control
    import cvxpy as cp

    A, B1, B2, C1, C2, D11, D12, D21 = plant
    n, m1, p1, m2, p2 = A.shape[0], B1.shape[1], C1.shape[0], B2.shape[1], C2.shape[0]
    X, Y = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, p2))
    Ch, Dh = cp.Variable((m2, n)), cp.Variable((m2, p2))
    I = np.eye(n)
    M = cp.bmat([
        [A @ Y + Y @ A.T + B2 @ Ch + (B2 @ Ch).T, (Ah + (A + B2 @ Dh @ C2).T).T,
         B1 + B2 @ Dh @ D21, (C1 @ Y + D12 @ Ch).T],
        [Ah + (A + B2 @ Dh @ C2).T, A.T @ X + X @ A + Bh @ C2 + (Bh @ C2).T,
         X @ B1 + Bh @ D21, (C1 + D12 @ Dh @ C2).T],
        [(B1 + B2 @ Dh @ D21).T, (X @ B1 + Bh @ D21).T, -gamma * np.eye(m1),
         (D11 + D12 @ Dh @ D21).T],
        [C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2, D11 + D12 @ Dh @ D21, -gamma * np.eye(p1)]])
    eps, t = 1e-6, cp.Variable()
    # centre the coupling [Y I; I X] so that N = I - Y X is well conditioned
    cons = [sym(M) << -eps * np.eye(M.shape[0]),
            cp.bmat([[Y, I], [I, X]]) >> t * np.eye(2 * n),
            X << 1e3 * I, Y << 1e3 * I,
            cp.norm(cp.bmat([[Ah, Bh], [Ch, Dh]]), "fro") <= 1e5]
    obj = cp.Maximize(t)
    status, sec = solve(cp.Problem(obj, cons), solver)
    if status not in ("optimal", "optimal_inaccurate") or X.value is None:
        raise SolverError(f"hinf_lmi: the controller LMI at gamma = {gamma:.6g} is {status}")
    Xv, Yv = sym(X.value), sym(Y.value)
    _reconstruct.last = (status, min_eig(-sym(M.value)), Xv, Yv)
    Dk = Dh.value
    N = I - Xv @ Yv                                   # M N^T = I - Y X with M = I
    Ck = Ch.value - Dk @ C2 @ Yv
    Bk = np.linalg.solve(N, Bh.value - Xv @ B2 @ Dk)
    Ak = np.linalg.solve(N, Ah.value - N @ Bk @ C2 @ Yv - Xv @ B2 @ Ck
                         - Xv @ (A + B2 @ Dk @ C2) @ Yv)
    return control.ss(Ak, Bk, Ck, Dk), sec


def _unscale(K, w0, ku, ky):
    """Undo the time scaling ``s' = s / w0`` and the u, y units (``u = ku K' ky y``)."""
    import control

    return control.ss(w0 * K.A, np.sqrt(w0) * K.B * ky, ku * np.sqrt(w0) * K.C, ku * K.D * ky)


def _closed_loop_norm(P, K, nmeas, ncon) -> float:
    import control

    cl = P.lft(K, nu=ncon, ny=nmeas)
    if np.real(np.linalg.eigvals(cl.A)).max() >= 0:
        return float("inf")
    return float(control.norm(cl, p="inf", tol=1e-8))


# -- (b) fixed-order robust design by alternating dilated LMIs --------------------------
@dataclass(frozen=True)
class Vertex:
    """One closed-loop vertex: ``A_cl = A0 + B0 Omega C0`` and its H2 channel.

    ``performance`` is False for stability-only vertices (the loop-gain and
    delay tests), which get the unit disk instead of the design region.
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

    def transformed(self, L: np.ndarray) -> "Vertex":
        """The same vertex in the state coordinates ``x = L x~`` (Omega unchanged)."""
        Li = np.linalg.inv(L)
        return Vertex(self.name, Li @ self.A0 @ L, Li @ self.B0, self.C0 @ L, Li @ self.Bw,
                      self.Cz @ L, self.Dzu, self.Dyw, self.performance)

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


def _vertex(member: FamilyMember, nk: int, ky: np.ndarray, Om_ref=None, gain: float = 1.0,
            delay: int | None = None, performance: bool = True,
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
    return Vertex(name, A0, B0, C0, Bw, Czl, Dzu, Dyw, performance)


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
        if not (self.radius > 0 and abs(self.center) + self.radius <= 1.0 + 1e-12):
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


def _region_lmi(P, G, A, region: Region):
    """de Oliveira et al. (1999): ``[[P, (A - cI) G / r], [*, G + G^T - P]]``."""
    import cvxpy as cp

    n = A.shape[0]
    AG = (A - region.center * np.eye(n)) @ G / region.radius
    blocks = [[P, AG], [AG.T, G + G.T - P]]
    return sym(cp.bmat(blocks)) if _is_expr(P, G, A) else sym(np.block(blocks))


def _h2_lmis(P, G, W, A, B, C, D):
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


@dataclass(frozen=True, eq=False)
class FixedOrderResult(DesignResult):
    """A fixed-order LMI design: controller (None when infeasible) and certificates.

    Attributes
    ----------
    status : str
        ``"feasible"`` (region and H2 bound certified on every vertex) or
        ``"infeasible"`` (phase 1 could not reach the region; no controller).
    region : Region
    mu : float
        H2 bound ``max_i ||T_i||_2^2`` over the performance vertices (nan if infeasible).
    history : list of (int, float)
        ``(1, max |z - c| / r over the vertices)`` after each phase-1 step,
        then ``(2, certified max_i ||T_i||_2^2)`` after each phase-2 step.
    vertices : list of Vertex
    certificates : list of dict
        Per vertex the matrices ``P_D, G_D`` (region) and ``P_H, G_H, W`` (H2).
    omega : ndarray
        The controller variable in the scaled measurement units.
    member_radius : dict
        ``max |z - c| / r`` of the closed loop for every member checked.
    member_poles : dict
        The closed-loop poles of every member checked.
    """

    status: str = "feasible"
    region: Region = STABLE
    mu: float = float("nan")
    history: list = field(default_factory=list)
    vertices: list = field(default_factory=list, repr=False)
    certificates: list = field(default_factory=list, repr=False)
    omega: np.ndarray | None = None
    member_radius: dict = field(default_factory=dict, repr=False)
    member_poles: dict = field(default_factory=dict, repr=False)

    def certificate_eigenvalues(self) -> list[dict[str, float]]:
        """Smallest eigenvalue of every certified matrix, per vertex (all > 0 when valid)."""
        out = []
        for v, c in zip(self.vertices, self.certificates):
            A, B, C, D = v.closed_loop(self.omega)
            reg = self.region if v.performance else STABLE
            e = {"P_D": min_eig(c["P_D"]),
                 "region": min_eig(_region_lmi(c["P_D"], c["G_D"], A, reg))}
            if v.performance:
                l1, l2 = _h2_lmis(c["P_H"], c["G_H"], c["W"], A, B, C, D)
                e.update({"P_H": min_eig(c["P_H"]), "H2 (P)": min_eig(l1), "H2 (W)": min_eig(l2)})
            out.append(e)
        return out

    def table(self) -> str:
        lines = [f"lmi design: fixed order {self.info.get('order')} - {self.status}",
                 f"  region         |z - {self.region.center:g}| < {self.region.radius:.6g}"]
        lines += [f"  {k:<14} {v:.6g}" if isinstance(v, float) else f"  {k:<14} {v}"
                  for k, v in self.info.items()]
        return "\n".join(lines)


def _convex_step(vertices, region, Om_fixed, G_fixed, phase: int, solver: str, G_ref=None,
                 eps=None):
    """One convex step: ``Om`` free with every ``G`` fixed, or ``G`` free with ``Om`` fixed.

    Phase 1 maximizes the margin ``t`` of the region LMIs (``F_i >= t I``,
    ``tr P_i = n``; feasible iff ``t > 0``); phase 2 minimizes the H2 bound
    ``mu`` with the region LMIs kept strict.  Margins are relative to the
    reference ``G_ref`` (default ``G_fixed``): ``F_i >= t blkdiag(G_i, G_i)``, so
    that certificates with a wide eigenvalue spread are not drowned.
    Returns ``(Om, certificates, objective, seconds, status)``.
    """
    import cvxpy as cp

    eps = [1e-7] * len(vertices) if eps is None else eps
    G_ref = G_fixed if G_ref is None else G_ref
    nrow, ncol = vertices[0].B0.shape[1], vertices[0].C0.shape[0]
    Om = cp.Variable((nrow, ncol)) if Om_fixed is None else Om_fixed
    t, mu = cp.Variable(), cp.Variable()
    cons, certs = [], []
    for i, v in enumerate(vertices):
        n = v.A0.shape[0]
        A, B, C, D = v.closed_loop(Om)
        c = {"P_D": cp.Variable((n, n), symmetric=True)}
        c["G_D"] = cp.Variable((n, n)) if G_fixed is None else G_fixed[i]["G_D"]
        F = _region_lmi(c["P_D"], c["G_D"], A, region if v.performance else STABLE)
        Gr = sym(G_ref[i]["G_D"])
        Mref = scipy.linalg.block_diag(Gr, Gr)
        cons += [cp.trace(c["P_D"]) == n, F >> (t if phase == 1 else eps[i]) * Mref]
        if phase == 2 and v.performance:
            c["P_H"] = cp.Variable((n, n), symmetric=True)
            c["W"] = cp.Variable((C.shape[0], C.shape[0]), symmetric=True)
            c["G_H"] = cp.Variable((n, n)) if G_fixed is None else G_fixed[i]["G_H"]
            l1, l2 = _h2_lmis(c["P_H"], c["G_H"], c["W"], A, B, C, D)
            cons += [l1 >> 1e-10 * np.eye(l1.shape[0]), l2 >> 1e-10 * np.eye(l2.shape[0]),
                     cp.trace(c["W"]) <= mu]
        certs.append(c)
    if Om_fixed is None:
        cons += [cp.norm(Om, "fro") <= 1e4]
    if phase == 1:
        cons += [t <= 1e-3]
    prob = cp.Problem(cp.Maximize(t) if phase == 1 else cp.Minimize(mu), cons)
    status, sec = solve(prob, solver)
    if status not in ("optimal", "optimal_inaccurate") or (phase == 1 and not t.value > 1e-9):
        return None, None, float("nan"), sec, status
    val = lambda x: x.value if isinstance(x, cp.Expression) else x
    certs = [{k: (sym(val(x)) if k in ("P_D", "P_H", "W") else val(x)) for k, x in c.items()}
             for c in certs]
    return val(Om), certs, float(val(t if phase == 1 else mu)), sec, status


def _radius(vertices, Om, region) -> float:
    """``max |z - c| / r`` over the region vertices (stability vertices: ``|z|``)."""
    out = 0.0
    for v in vertices:
        p = np.linalg.eigvals(v.closed_loop(Om)[0])
        reg = region if v.performance else STABLE
        out = max(out, float(np.abs(p - reg.center).max() / reg.radius))
    return out


def _lyapunov_certificates(vertices, Om, region, margin: float = 1e-6, h2: bool = False):
    """``G = P`` from Lyapunov equations of the loop with ``Om``: a feasible start of
    the dilated LMIs (``G = P`` turns them into the Lyapunov inequalities)."""
    out = []
    for v in vertices:
        A, B, C, D = v.closed_loop(Om)
        n = A.shape[0]
        reg = region if v.performance else STABLE
        At = (A - reg.center * np.eye(n)) / reg.radius
        rho = float(np.abs(np.linalg.eigvals(At)).max())
        P = scipy.linalg.solve_discrete_lyapunov(At / max(1.0, rho * (1 + margin)), np.eye(n))
        c = {"G_D": sym(P) * n / np.trace(P)}
        if h2 and v.performance:
            Q = B @ B.T
            Q = Q + 1e-3 * np.trace(Q) / n * np.eye(n)
            c["G_H"] = sym(scipy.linalg.solve_discrete_lyapunov(A, Q))
        out.append(c)
    return out


def _phase1(vertices, region, Om, iters, solver, log, history):
    """Drive the loop into ``region`` on every vertex: bisection on the disk radius,
    each trial one LMI in ``(Om, P)`` with ``G`` from the current loop's Lyapunov
    certificates.  Returns ``(Om, radius ratio reached, seconds)``."""
    seconds = 0.0
    cur = _radius(vertices, Om, region)
    for k in range(iters):
        if cur < 1:
            break
        vertices = _modal(vertices, Om)
        G = [{"G_D": np.eye(v.A0.shape[0])} for v in vertices]
        lo, hi, best = 1.0 - 1e-9, cur * (1 + 1e-5), None
        for trial in range(7):
            ratio = lo if trial == 0 else np.sqrt(lo * hi)
            r = Region(region.center, min(region.radius * ratio, 1.0 - abs(region.center)))
            Om_new, _, t, sec, status = _convex_step(vertices, r, None, G, 1, solver)
            seconds += sec
            if Om_new is not None:
                hi, best = ratio, Om_new
                if trial == 0:
                    break
            else:
                lo = ratio if trial else lo
        if best is None:
            log(f"  phase 1 iter {k:2d}  no progress from radius ratio {cur:.6f}")
            break
        new = _radius(vertices, best, region)
        history.append((1, new))
        log(f"  phase 1 iter {k:2d}  max |z - c| / r = {new:.6f}")
        if new >= cur * (1 - 1e-7):
            Om, cur = best, min(cur, new)
            break
        Om, cur = best, new
    return Om, cur, seconds, vertices


def _modal(vertices, Om):
    """Each vertex in the real modal coordinates of its loop with ``Om``.

    There the loop matrix is block diagonal with 2x2 blocks ``[[a, b], [-b, a]]``
    (``scipy.linalg.cdf2rdf``), whose norm is the pole modulus: ``G = P = I``
    certifies any disk containing the poles with the largest possible margin,
    so the LMIs of the next step are as well conditioned as the poles allow.
    A similarity per vertex leaves ``Omega`` and the poles unchanged.
    """
    out = []
    for v in vertices:
        w, V = np.linalg.eig(v.closed_loop(Om)[0])
        Lr, Vr = scipy.linalg.cdf2rdf(w, V)
        # scale each modal block (the same factor on both states of a pair keeps
        # its form) so that its rows of B and columns of C are balanced
        t = v.transformed(Vr)
        _, B, C, _ = t.closed_loop(Om)
        scale = np.ones(len(w))
        j = 0
        while j < len(w):
            k = j + 2 if j + 1 < len(w) and Lr[j, j + 1] != 0 else j + 1
            nb, nc = np.linalg.norm(B[j:k]), np.linalg.norm(C[:, j:k])
            scale[j:k] = np.sqrt(nb / nc) if nb > 0 and nc > 0 else 1.0
            j = k
        out.append(v.transformed(Vr * scale[None, :]))
    return out


def _phase2(vertices, region, Om, iters, tol, solver, log, history):
    """Lower the H2 bound by controller steps, each an LMI in ``(Omega, P, W, mu)``.

    Before each step every vertex is expressed in the real modal coordinates
    of its current loop (:func:`_modal`), where ``G_D = I`` certifies the
    region with the largest margin the poles allow, and ``G_H`` is the
    loop's (slightly regularized) controllability Gramian, with which the
    current controller is feasible.  After each step the exact H2 norms are
    computed (:func:`certify`); the best controller is kept and the loop
    stops when the certified value decreases by less than ``tol`` or
    increases.  A solver failure after the first step also stops it.
    """
    seconds, status = 0.0, "not run"
    best = certify(vertices, Om, region)[1]
    log(f"  phase 2 start    certified max ||T_i||_2^2 = {best:.6g}")
    for k in range(iters):
        vertices = _modal(vertices, Om)
        gh = [c.get("G_H") for c in _lyapunov_certificates(vertices, Om, region, h2=True)]
        G = [{"G_D": np.eye(v.A0.shape[0]), **({"G_H": g} if g is not None else {})}
             for v, g in zip(vertices, gh)]
        eps = [min(1e-7, 0.1 * m) for m in _whitened_margins(vertices, Om, region)]
        try:
            Om_new, c, mu, sec, status = _convex_step(vertices, region, None, G, 2, solver,
                                                      eps=eps)
        except SolverError as exc:
            if k == 0:
                raise
            log(f"  phase 2 iter {k:2d}  solver failed ({exc}); keeping the last iterate")
            break
        seconds += sec
        if Om_new is None:
            if k == 0:
                raise SolverError(f"fixed_order: the first H2 step is {status} "
                                  f"(solver {solver})")
            log(f"  phase 2 iter {k:2d}  controller step {status}; keeping the last iterate")
            break
        try:
            exact = certify(vertices, Om_new, region)[1]
        except ValueError:                   # left the region: numerically inaccurate step
            log(f"  phase 2 iter {k:2d}  step left the region; keeping the last iterate")
            break
        history.append((2, exact))
        log(f"  phase 2 iter {k:2d}  LMI bound {mu:.6g}, certified max ||T_i||_2^2 = "
            f"{exact:.6g}  ({sec:.1f} s)")
        if exact < best:
            done = best - exact < tol * exact
            Om, best = Om_new, exact
            if done:
                break
        else:
            break
    return Om, best, seconds, vertices


def _whitened_margins(vertices, Om, region) -> list[float]:
    """``1 - ||(A - cI)/r||_2`` per vertex: the margin of ``F`` at ``P = G = I``."""
    out = []
    for v in vertices:
        A = v.closed_loop(Om)[0]
        reg = region if v.performance else STABLE
        At = (A - reg.center * np.eye(A.shape[0])) / reg.radius
        out.append(max(1.0 - float(np.linalg.norm(At, 2)), 1e-12))
    return out


def certify(vertices, Om, region):
    """Certificates of the loop with ``Om`` from Lyapunov equations (no solver).

    For a fixed controller the dilated conditions hold with ``G = P``, ``P``
    the solution of the (dual) Lyapunov equation of ``(A - cI)/r`` with
    right-hand side ``I`` (region) and of ``A`` with ``B B^T + delta I``
    (H2, ``W = C P C^T + D D^T + delta I``): a certificate exists iff the
    loop is in the region, and ``mu = max_i tr W_i`` is then the H2 bound.
    Returns ``(certificates, mu)``; raises ``ValueError`` if a vertex leaves
    the region.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> r = fixed_order(PlantFamily.from_benchmark(sets=("nom",)), reference_pid(),
    ...                 Region(0.0, 0.9999), iters=1, stability_checks=False, verbose=False)
    >>> certs, mu = certify(r.vertices, r.omega, r.region)
    >>> mu == r.mu, sorted(certs[0])
    (True, ['G_D', 'G_H', 'P_D', 'P_H', 'W'])
    """
    certs, mu = [], 0.0
    for v in vertices:
        A, B, C, D = v.closed_loop(Om)
        n = A.shape[0]
        reg = region if v.performance else STABLE
        At = (A - reg.center * np.eye(n)) / reg.radius
        if np.abs(np.linalg.eigvals(At)).max() >= 1:
            raise ValueError(f"vertex {v.name}: the loop leaves the region")
        P = sym(scipy.linalg.solve_discrete_lyapunov(At, np.eye(n)))
        c = {"P_D": P, "G_D": P}
        if v.performance:
            Q = B @ B.T
            Q = Q + 1e-6 * max(np.trace(Q), 1e-30) / n * np.eye(n)
            Ph = sym(scipy.linalg.solve_discrete_lyapunov(A, Q))
            W = C @ Ph @ C.T + D @ D.T
            W = sym(W) + 1e-6 * max(np.trace(W), 1e-30) * np.eye(W.shape[0])
            c.update({"P_H": Ph, "G_H": Ph, "W": W})
            mu = max(mu, float(np.trace(W)))
        certs.append(c)
    return certs, mu


def _omega_from_controller(ctrl: DiscreteController) -> tuple[np.ndarray, int]:
    """``Omega = [[Ak, Bk], [Ck, Dk]]`` acting on ``[e; xi]`` from a controller with
    one integrator (its pole at 1 split off, ``xi = h sum e``)."""
    A = np.array(ctrl.A)
    T, U, k = scipy.linalg.schur(A, output="real",
                                 sort=lambda x, y: not (abs(x - 1) < 1e-6 and abs(y) < 1e-9))
    if A.shape[0] - k != 1:
        raise ValueError(f"the initial controller needs exactly one integrator (pole at z = 1); "
                         f"{ctrl.name!r} has {A.shape[0] - k}")
    X = scipy.linalg.solve_sylvester(T[:k, :k], -T[k:, k:], -T[:k, k:])
    V = U @ np.block([[np.eye(k), X], [np.zeros((1, k)), np.eye(1)]])
    Bt, Ct = np.linalg.solve(V, ctrl.B), ctrl.C @ V
    if abs(T[k, k] - 1) > 1e-6:
        raise ValueError(f"the initial controller's slowest pole is {T[k, k]:.8g}, not an "
                         "integrator at z = 1")
    h = ctrl.dt
    Om = np.zeros((k + 1, k + 2))
    Om[:k, :k], Om[:k, k] = T[:k, :k], Bt[:k, 0]
    Om[k, :k], Om[k, k] = Ct[0, :k], ctrl.D[0, 0]
    Om[k, k + 1] = Ct[0, k] * Bt[k, 0] / h
    return Om, k


def _controller_from_omega(Om: np.ndarray, ky: np.ndarray, h: float, name: str):
    """SISO controller ``e -> u`` with states ``[x_k, xi]`` (``Om`` in scaled units)."""
    nk = Om.shape[0] - 1
    Ak, Bk, Ck, Dk = Om[:nk, :nk], Om[:nk, nk:] * ky, Om[nk:, :nk], Om[nk:, nk:] * ky
    A = np.zeros((nk + 1, nk + 1))
    A[:nk, :nk], A[:nk, nk] = Ak, Bk[:, 1]
    A[nk, nk] = 1.0
    B = np.vstack([Bk[:, :1], [[h]]])
    C = np.hstack([Ck, Dk[:, 1:]])
    return DiscreteController(A, B, C, Dk[:, :1], h, name)


def _balance_controller(Om, vertex: Vertex) -> np.ndarray:
    """The same controller in the state coordinates that balance its loop with ``vertex``."""
    nk = Om.shape[0] - 1
    A = vertex.closed_loop(Om)[0]
    _, (T, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    t = T[A.shape[0] - nk:]
    out = np.array(Om)
    out[:nk, :nk] = Om[:nk, :nk] / t[:, None] * t[None, :]
    out[:nk, nk:] = Om[:nk, nk:] / t[:, None]
    out[nk:, :nk] = Om[nk:, :nk] * t[None, :]
    return out


def _scaled(Om, ky):
    out = np.array(Om, dtype=float)
    nk = out.shape[0] - 1
    out[:, nk:] = out[:, nk:] / ky
    return out


def fixed_order(family: PlantFamily, initial: DiscreteController, region: Region,
                vertices: list[str] | None = None, order: int | None = None,
                bench: Benchmark | None = None, stability_checks: bool = True,
                weights: tuple[float, float] = (1e3, 1.0), iters: int = 8,
                tol: float = 2e-3, rounds: int = 3, solver: str = DEFAULT_SOLVER,
                name: str = "LMI fixed order", verbose: bool = True) -> FixedOrderResult:
    """Fixed-order robust controller: region + H2 on vertices (module docstring, (b)).

    Parameters
    ----------
    family : PlantFamily
        Members on which the region is verified (and from which vertices are drawn).
    initial : DiscreteController
        Start of the iteration, with one integrator; its order is the design
        order (reduce it first, e.g. with ``analysis.convert.balanced_truncation``).
    region : Region
        The pole region ``|z - c| < r`` guaranteed on every vertex.
    vertices : list of str, optional
        Member names used in the optimization (default: every model of the
        family at its softest and stiffest gear slope).  Members of
        ``family`` whose loop leaves the region are added, up to ``rounds``
        times (cutting planes), and the problem solved again.
    order : int, optional
        Must equal ``initial.order`` when given (a check).
    bench : Benchmark, optional
        For the measurement noise and the gain/delay tests.
    stability_checks : bool
        Add the nominal model at both extreme slopes with the loop gain x2.5
        and with the benchmark's test delay as stability-only vertices.
    weights : (float, float)
        H2 output weights on the tool position (per m) and the torque (per Nm).
    iters, tol : int, float
        Iterations per phase; stop phase 2 when mu improves by less than ``tol``.
    rounds : int
        Cutting-plane rounds.
    solver : str
        cvxpy SDP solver (default Clarabel; :class:`SolverError` if missing).
    name : str
    verbose : bool
        Print the convergence.

    Returns
    -------
    FixedOrderResult
        ``status = "infeasible"`` and ``controller = None`` when the region
        cannot be reached.

    Examples
    --------
    The reference PID (order 2: its integrator and one free state) on the
    nominal model's two extreme gear slopes, the region ``|z| < 0.9999``:

    >>> from robustdesign import reference_pid
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> r = fixed_order(fam, reference_pid(), Region(0.0, 0.9999), iters=1,
    ...                 stability_checks=False, verbose=False)
    >>> r.status, r.controller.order, max(r.member_radius.values()) < 1
    ('feasible', 2, True)
    >>> all(v > 0 for e in r.certificate_eigenvalues() for v in e.values())
    True
    """
    bench = bench if bench is not None else load_benchmark()
    log = print if verbose else (lambda *a: None)
    if not isinstance(region, Region):
        raise TypeError(f"region must be a Region (a disk |z - c| < r), got "
                        f"{type(region).__name__}")
    if not isinstance(initial, DiscreteController):
        raise TypeError(f"the initial controller must be a DiscreteController, got "
                        f"{type(initial).__name__}")
    if order is not None and order != initial.order:
        raise ValueError(f"order {order} given but the initial controller has order "
                         f"{initial.order}; reduce it to the design order first")
    Om0, nk = _omega_from_controller(initial)
    ky = np.maximum(np.abs(Om0[nk, nk:]), 1e-12)
    names = list(vertices) if vertices is not None else [
        m.name for m in family.k1_extremes()]
    Om = _balance_controller(_scaled(Om0, ky), _vertex(family[names[0]], nk, ky))
    sigma = bench.noise.sigma
    extra = []
    if stability_checks:
        nom = family.nominal() if len(family.nominal()) else PlantFamily.from_benchmark(
            bench, sets=("nom",))
        for m in nom.k1_extremes():
            extra += [_vertex(m, nk, ky, Om, gain=bench.requirements.gain_factor,
                              performance=False, weights=weights, sigma=sigma),
                      _vertex(m, nk, ky, Om, delay=bench.requirements.delay_test_samples,
                              performance=False, weights=weights, sigma=sigma)]
    history, seconds = [], 0.0
    for rnd in range(rounds):
        verts = [_vertex(family[nm], nk, ky, Om, weights=weights, sigma=sigma)
                 for nm in names] + extra
        log(f"round {rnd}: {len(names)} vertices + {len(extra)} stability-only")
        Om, reached, sec, _ = _phase1(verts, region, Om, iters, solver, log, history)
        seconds += sec
        if not reached < 1:
            log(f"infeasible: the region could not be reached (max |z - c| / r = {reached:.6f})")
            return FixedOrderResult("lmi", None, {"order": nk + 1, "reached |z-c|/r": reached,
                                                  "solver time [s]": seconds},
                                    "infeasible", region, float("nan"), history, verts)
        Om, mu, sec, verts = _phase2(verts, region, Om, iters, tol, solver, log, history)
        certs, mu = certify(verts, Om, region)
        seconds += sec
        ctrl = _controller_from_omega(Om, ky, initial.dt, name)
        poles = {m.name: m.closed_loop_poles(ctrl) for m in family}
        radius = {k: float(np.max(np.abs(p - region.center)) / region.radius)
                  for k, p in poles.items()}
        outside = [k for k, r in sorted(radius.items(), key=lambda kv: -kv[1]) if r >= 1]
        log(f"  verified on {len(family)} members: {len(outside)} outside the region")
        if not outside:
            break
        names.append(outside[0])
    info = {"order": ctrl.order, "vertices": len(names), "mu (H2 bound)": mu,
            "max member |z-c|/r": max(radius.values()), "solver time [s]": seconds,
            "convex steps": len(history)}
    status = "feasible" if not outside else "region violated on some members"
    return FixedOrderResult("lmi", ctrl, info, status, region, mu, history, verts, certs,
                            Om, radius, poles)
