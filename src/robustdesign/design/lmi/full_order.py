"""Full-order H-infinity synthesis by LMIs (:func:`hinf_lmi`; cvxpy, Clarabel by default).

**Full-order H-infinity synthesis**, continuous time,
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
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ...analysis.family import FamilyMember, PlantFamily  # noqa: F401 (doctests)
from ..generalized import GeneralizedPlant
from .._lmi_tools import DEFAULT_SOLVER, SolverError, min_eig, solve, sym

__all__ = ["HinfLMIResult", "hinf_plant", "hinf_lmi"]

#: Margin of every LMI ``F >> STRICT_LMI I``: a strict inequality the solver can meet.
STRICT_LMI = 1e-9


def hinf_plant(member: FamilyMember, tool_weight: float = 3e4, control_weight: float = 1e-2,
               noise_weight: float = 1e-4):
    """Continuous generalized plant ``P`` for the LMI/Riccati cross-check::

            w1 (torque disturbance, Nm) --+
                                          v
            u ------------------------> (+)--> arm --+--> z1 = tool_weight * z
            |                                        +--> y  = qm + noise_weight * w2
            +---------------------------------------------> z2 = control_weight * u

    A :class:`~robustdesign.design.generalized.GeneralizedPlant`: inputs
    ``(w1, w2, u)``, outputs ``(z1, z2, y)`` (control ``u``, measurement ``y``): the standard regular problem (``D12 = [0; rho]``, ``D21 = [0,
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
    sys = control.ss(A, B, C, D, inputs=["w1", "w2", "u"], outputs=["z1", "z2", "y"],
                     name="hinf_plant")
    return GeneralizedPlant(sys, u=("u",), y=("y",))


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


def _partition(P: GeneralizedPlant):
    if not isinstance(P, GeneralizedPlant):
        raise TypeError(f"hinf_lmi needs a GeneralizedPlant (named w, u -> z, y), got "
                        f"{type(P).__name__}")
    if np.abs(P.D22).max() > 0:
        raise ValueError("hinf_lmi needs D22 = 0 (no feedthrough from u to y)")
    return P.A, P.B1, P.B2, P.C1, P.C2, P.D11, P.D12, P.D21


def _scaling(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Diagonal state scaling ``T`` (balancing) and time scale ``w0`` of ``A``."""
    _, T = scipy.linalg.matrix_balance(A, permute=False, separate=False)
    w0 = max(float(np.abs(np.linalg.eigvals(A)).max()), 1e-6)
    return T, w0


def _riccati_lmis(A, B1, B2, C1, C2, D11, D12, D21):
    """Functions ``(R, S, gamma) -> matrix`` that must be >= 0 (numpy or cvxpy)."""
    n, m1, p1 = A.shape[0], B1.shape[1], C1.shape[0]
    N12 = scipy.linalg.null_space(np.hstack([B2.T, D12.T]))
    N21 = scipy.linalg.null_space(np.hstack([C2, D21]))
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


def hinf_lmi(P: GeneralizedPlant, solver: str = DEFAULT_SOLVER,
             reconstruction_margin: float = 5e-3) -> HinfLMIResult:
    """Full-order continuous H-infinity synthesis by LMIs (module docstring, (a)).

    Parameters
    ----------
    P : GeneralizedPlant
        Continuous, its controls ``u`` and measurements ``y`` named, ``D22 = 0``.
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
    >>> sys = control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                  [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
    ...                  inputs=["w", "v", "u"], outputs=["x", "zu", "y"])
    >>> P = GeneralizedPlant(sys, u=("u",), y=("y",))
    >>> r = hinf_lmi(P)
    >>> _, _, g, _ = control.hinfsyn(sys, 1, 1)
    >>> bool(abs(r.gamma / g - 1) < 1e-2), bool(r.closed_loop_norm <= r.gamma_controller * 1.001)
    (True, True)
    """
    import cvxpy as cp

    A, B1, B2, C1, C2, D11, D12, D21 = _partition(P)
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
    eps = STRICT_LMI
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
    cl_norm = _closed_loop_norm(P, K)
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


def _closed_loop_norm(P: GeneralizedPlant, K) -> float:
    import control

    cl = P.lft(K)
    if np.real(np.linalg.eigvals(cl.A)).max() >= 0:
        return float("inf")
    return float(control.norm(cl, p="inf", tol=1e-8))
