"""Fixed-order robust design by alternating dilated LMIs (:func:`fixed_order`).

**Fixed-order robust design** for many family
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
  iteration budget, :func:`fixed_order` raises
  :class:`~robustdesign.design.result.DesignError` (the convex steps found
  no controller; not a proof that none exists).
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

from ...analysis.family import PlantFamily
from ...benchmark import Benchmark, load_benchmark
from ...controller import DiscreteController
from .._lmi_tools import DEFAULT_SOLVER, SolverError, min_eig, solve, sym
from ..result import Check, DesignBound, DesignError, DesignResult, Verification
from .region import STABLE, Region, Vertex, h2_lmis, region_lmi, vertex_lmis

__all__ = ["FixedOrderResult", "fixed_order", "certify"]

#: Relative slack of an H2 bound and of a bisection's end (the solver's accuracy).
BOUND_RTOL = 1e-9
#: Phase 1's region margin ``t`` must exceed this (a strictly feasible point).
STRICT_LMI = 1e-9
#: Floor of a region margin or a scaling that may vanish (it divides later).
MARGIN_FLOOR = 1e-12
#: A controller pole within this of ``z = 1`` (with ``|Im| < BOUND_RTOL``) is its integrator.
INTEGRATOR_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class FixedOrderResult(DesignResult):
    """A fixed-order LMI design: the controller and its certificates.

    Attributes
    ----------
    status : str
        ``"feasible"`` (region and H2 bound certified on every vertex and the
        region met on every member checked) or ``"region violated on some
        members"`` (certified on the vertices only).
    region : Region
    mu : float
        H2 bound ``max_i ||T_i||_2^2`` over the performance vertices.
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
    box_worst : dict
        Per screened box (``fixed_order(..., boxes=)``): its name -> the worst
        screened point ``(max |z - c| / r, point, gear segment)`` of the final loop.
    boxes : tuple
        The screened boxes (:class:`~robustdesign.analysis.uncertainty.UncertaintyBox`).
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
    box_worst: dict = field(default_factory=dict)
    boxes: tuple = field(default=(), repr=False)

    def certificate_eigenvalues(self) -> list[dict[str, float]]:
        """Smallest eigenvalue of every certified matrix, per vertex (all > 0 when valid)."""
        out = []
        for v, c in zip(self.vertices, self.certificates):
            A, B, C, D = v.closed_loop(self.omega)
            reg = v.pole_region(self.region)
            e = {"P_D": min_eig(c["P_D"]),
                 "region": min_eig(region_lmi(c["P_D"], c["G_D"], A, reg))}
            if v.performance:
                l1, l2 = h2_lmis(c["P_H"], c["G_H"], c["W"], A, B, C, D)
                e.update({"P_H": min_eig(c["P_H"]), "H2 (P)": min_eig(l1), "H2 (W)": min_eig(l2)})
            out.append(e)
        return out

    @property
    def bound(self) -> DesignBound:
        """The certified H2 bound ``mu`` (poles of every vertex inside the region)."""
        return DesignBound("mu", float(self.mu), "max_i ||T_i||_2^2 of (w, v, noise) -> (z, u) over "
                     f"the vertices, with every pole in |z - {self.region.center:g}| < "
                     f"{self.region.radius:.6g}")

    def verify(self, family) -> Verification:
        """The certificates' smallest eigenvalues (> 0), each performance vertex's
        exact H2 norm from a discrete Lyapunov equation (``<= mu``), the poles
        of every member in ``designed_for`` inside the region, computed afresh,
        and for each screened box the poles of its worst screened point (rebuilt by
        ``UncertaintyBox.members`` and ``FamilyMember.closed_loop_poles``, not by
        the batched screen) inside the region.
        """
        checks = []
        eigs = self.certificate_eigenvalues()
        worst = min(min(e.values()) for e in eigs) if eigs else -np.inf
        checks.append(Check("smallest certificate eigenvalue", worst, 0.0, worst > 0))
        h2 = 0.0
        for v in self.vertices:
            if v.performance:
                A, B, C, D = v.closed_loop(self.omega)
                P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
                h2 = max(h2, float(np.trace(C @ P @ C.T + D @ D.T)))
        checks.append(Check("max_i ||T_i||_2^2 (Lyapunov)", h2, self.mu,
                            h2 <= self.mu * (1 + BOUND_RTOL)))
        for name in self.designed_for:
            p = family[name].closed_loop_poles(self.controller)
            r = float(np.max(np.abs(p - self.region.center)) / self.region.radius)
            checks.append(Check(f"max |z - c| / r on {name}", r, 1.0, r < 1.0))
        for box in self.boxes:
            _, point, seg = self.box_worst[box.name]
            p = box.members(point)[seg].closed_loop_poles(self.controller)
            r = float(np.max(np.abs(p - self.region.center)) / self.region.radius)
            checks.append(Check(f"max |z - c| / r at the worst screened point of box "
                                f"{box.name}", r, 1.0, r < 1.0))
        return Verification(self.method, tuple(checks))

    def plot(self, fig=None):
        """Convergence and poles (:func:`robustdesign.plotting.lmi.plot_lmi_design`)."""
        from ...plotting.lmi import plot_lmi_design

        return plot_lmi_design(self, fig)

    def table(self) -> str:
        lines = [f"lmi design: {self.controller.name}, fixed order {self.info.get('order')} - "
                 f"{self.status}",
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
        F = region_lmi(c["P_D"], c["G_D"], A, v.pole_region(region))
        Gr = sym(G_ref[i]["G_D"])
        Mref = scipy.linalg.block_diag(Gr, Gr)
        cons += [cp.trace(c["P_D"]) == n, F >> (t if phase == 1 else eps[i]) * Mref]
        if phase == 2 and v.performance:
            c["P_H"] = cp.Variable((n, n), symmetric=True)
            c["W"] = cp.Variable((C.shape[0], C.shape[0]), symmetric=True)
            c["G_H"] = cp.Variable((n, n)) if G_fixed is None else G_fixed[i]["G_H"]
            l1, l2 = h2_lmis(c["P_H"], c["G_H"], c["W"], A, B, C, D)
            cons += [l1 >> 1e-10 * np.eye(l1.shape[0]), l2 >> 1e-10 * np.eye(l2.shape[0]),
                     cp.trace(c["W"]) <= mu]
        certs.append(c)
    if Om_fixed is None:
        cons += [cp.norm(Om, "fro") <= 1e4]
    if phase == 1:
        cons += [t <= 1e-3]
    prob = cp.Problem(cp.Maximize(t) if phase == 1 else cp.Minimize(mu), cons)
    status, sec = solve(prob, solver)
    if status not in ("optimal", "optimal_inaccurate") or (phase == 1 and not t.value > STRICT_LMI):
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
        reg = v.pole_region(region)
        out = max(out, float(np.abs(p - reg.center).max() / reg.radius))
    return out


def _lyapunov_certificates(vertices, Om, region, margin: float = 1e-6, h2: bool = False):
    """``G = P`` from Lyapunov equations of the loop with ``Om``: a feasible start of
    the dilated LMIs (``G = P`` turns them into the Lyapunov inequalities)."""
    out = []
    for v in vertices:
        A, B, C, D = v.closed_loop(Om)
        n = A.shape[0]
        reg = v.pole_region(region)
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
        lo, hi, best = 1.0 - BOUND_RTOL, cur * (1 + 1e-5), None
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
        reg = v.pole_region(region)
        At = (A - reg.center * np.eye(A.shape[0])) / reg.radius
        out.append(max(1.0 - float(np.linalg.norm(At, 2)), MARGIN_FLOOR))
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
        reg = v.pole_region(region)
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
                                 sort=lambda x, y: not (abs(x - 1) < INTEGRATOR_RTOL and abs(y) < BOUND_RTOL))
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


def _box_screen(ctrl: DiscreteController, boxes, region: Region, per_box: int = 2):
    """Screen the loop over each box's points at every gear slope, or every model of a
    box of one's own plant (:func:`~robustdesign.analysis.model_robust.box_radii`; a
    point its model function refuses counts as outside).

    Returns ``(worst, violators)``: per box name its worst ``(max |z| / r, point,
    segment)``, and the members to add as vertices: for each box the worst
    violating point of each gear slope (``max |z| / r >= 1``), the ``per_box``
    worst of those (a box is screened with ``region.center == 0``).
    """
    from ...analysis.model_robust import box_radii

    worst, add = {}, []
    for box, points in boxes:
        ratio = np.nan_to_num(box_radii(ctrl, box, points), nan=np.inf) / region.radius
        i, seg = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        worst[box.name] = (float(ratio[i, seg]), points[i], int(seg))
        per_slope = [(float(ratio[:, s].max()), int(np.argmax(ratio[:, s])), s)
                     for s in range(ratio.shape[1]) if ratio[:, s].max() >= 1]
        for _, i, s in sorted(per_slope, key=lambda t: -t[0])[:per_box]:
            add.append(box.members(points[i])[s])
    return worst, add


def fixed_order(family: PlantFamily, initial: DiscreteController, region: Region,
                vertices: list[str] | None = None, order: int | None = None,
                bench: Benchmark | None = None, stability_checks: bool = True,
                weights: tuple[float, float] = (1e3, 1.0), iters: int = 8,
                tol: float = 2e-3, rounds: int = 3, boxes=(), solver: str = DEFAULT_SOLVER,
                name: str = "LMI fixed order", verbose=True) -> FixedOrderResult:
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
    boxes : sequence of (UncertaintyBox, ndarray)
        Boxes (the benchmark's, or of one's own plant, ``UncertaintyBox.from_model``)
        and points of each (normalized coordinates, e.g. ``box.corners()``)
        on which the region is screened after each round, at every gear slope;
        the worst violating points (:func:`_box_screen`) become vertices with the
        region and no H2 bound (box vertices), and the problem is solved again.
        Needs ``region.center == 0``.
    solver : str
        cvxpy SDP solver (default Clarabel; :class:`SolverError` if missing).
    name : str
    verbose : bool or callable
        Print the convergence (a callable receives each line instead).

    Returns
    -------
    FixedOrderResult

    Raises
    ------
    DesignError
        The region cannot be reached from ``initial`` (phase 1).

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
    log = verbose if callable(verbose) else (print if verbose else (lambda *a: None))
    if not isinstance(region, Region):
        raise TypeError(f"region must be a Region (a disk |z - c| < r), got "
                        f"{type(region).__name__}")
    if not isinstance(initial, DiscreteController):
        raise TypeError(f"the initial controller must be a DiscreteController, got "
                        f"{type(initial).__name__}")
    if order is not None and order != initial.order:
        raise ValueError(f"order {order} given but the initial controller has order "
                         f"{initial.order}; reduce it to the design order first")
    if len(boxes) and region.center != 0:
        raise ValueError(f"a box is screened on |z| < r only; the region has center "
                         f"{region.center:g}")
    Om0, nk = _omega_from_controller(initial)
    ky = np.maximum(np.abs(Om0[nk, nk:]), MARGIN_FLOOR)
    names = list(vertices) if vertices is not None else [
        m.name for m in family.k1_extremes()]
    Om = _balance_controller(_scaled(Om0, ky), vertex_lmis(family[names[0]], nk, ky))
    sigma = bench.noise.sigma
    extra = []
    if stability_checks:
        nom = family.nominal() if len(family.nominal()) else PlantFamily.from_benchmark(
            bench, sets=("nom",))
        for m in nom.k1_extremes():
            extra += [vertex_lmis(m, nk, ky, Om, gain=bench.requirements.gain_factor,
                              performance=False, weights=weights, sigma=sigma),
                      vertex_lmis(m, nk, ky, Om, delay=bench.requirements.delay_test_samples,
                              performance=False, weights=weights, sigma=sigma)]
    history, seconds, box_members, box_worst = [], 0.0, [], {}
    for rnd in range(rounds):
        verts = ([vertex_lmis(family[nm], nk, ky, Om, weights=weights, sigma=sigma)
                  for nm in names]
                 + [vertex_lmis(m, nk, ky, Om, performance=False, in_region=True,
                            weights=weights, sigma=sigma) for m in box_members] + extra)
        log(f"round {rnd}: {len(names)} vertices + {len(box_members)} box vertices + "
            f"{len(extra)} stability-only")
        Om, reached, sec, _ = _phase1(verts, region, Om, iters, solver, log, history)
        seconds += sec
        if not reached < 1:
            raise DesignError(f"{name}: infeasible - the convex steps could not bring the "
                              f"closed-loop poles into |z - {region.center:g}| < "
                              f"{region.radius:.6g} (max |z - c| / r = {reached:.6f} after "
                              f"{iters} steps; not a proof that no controller exists)")
        Om, mu, sec, verts = _phase2(verts, region, Om, iters, tol, solver, log, history)
        certs, mu = certify(verts, Om, region)
        seconds += sec
        ctrl = _controller_from_omega(Om, ky, initial.dt, name)
        poles = {m.name: m.closed_loop_poles(ctrl) for m in family}
        radius = {k: float(np.max(np.abs(p - region.center)) / region.radius)
                  for k, p in poles.items()}
        outside = [k for k, r in sorted(radius.items(), key=lambda kv: -kv[1]) if r >= 1]
        log(f"  verified on {len(family)} members: {len(outside)} outside the region")
        box_worst, add = _box_screen(ctrl, boxes, region) if len(boxes) else ({}, [])
        for b, (r, _, seg) in box_worst.items():
            log(f"  box {b}: worst screened max |z| / r = {r:.6f} (gear segment {seg})")
        if add:
            log(f"  {len(add)} box vertices added: " + "; ".join(m.name for m in add))
        if not outside and not add:
            break
        if outside:
            names.append(outside[0])
        box_members += add
    info = {"order": ctrl.order, "vertices": len(names), "box vertices": len(box_members),
            "mu (H2 bound)": mu, "max member |z-c|/r": max(radius.values()),
            **{f"box {b} max |z|/r": v[0] for b, v in box_worst.items()},
            "solver time [s]": seconds, "convex steps": len(history)}
    status = ("feasible" if not outside and all(v[0] < 1 for v in box_worst.values())
              else "region violated on some members")
    return FixedOrderResult("lmi", ctrl, info, status, region, mu, history, verts, certs,
                            Om, radius, poles, box_worst, tuple(b for b, _ in boxes))
