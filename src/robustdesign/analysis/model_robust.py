"""Worst-case robust stability of a sampled loop over a box of the user's plant.

The search of :mod:`robustdesign.analysis.robust` for a
:class:`~robustdesign.analysis.model_box.ModelBox`:

1. the nominal point, every corner (when ``2^n <= max_corners``) and a seeded
   space-filling sample;
2. at each point, the spectral radius of the closed-loop matrix of every
   model the function returns (``robustdesign.sampled.closed_loop_matrix``:
   ZOH plant, measurement delay states, controller), and on a frequency grid
   the disk, gain and delay margins (:func:`robust.grid_margins`);
3. local maximization of the radius (L-BFGS-B on the normalized
   coordinates) from the ``starts`` worst points;
4. the worst radius confirmed by python-control's closed loop
   (``control.feedback`` of the sampled member and the controller: an
   independent path), the worst margins recomputed by
   :func:`~robustdesign.analysis.margins.loop_margins` with its pole checks.

Robust stability margin ``k`` (robstab's sense, the box scaled about its
nominal): the upper bound is the smallest scale of a destabilizing point
found (bisection along the rays from the nominal to the most unstable points
found, then a search just inside the smaller box, repeated while it finds a
nearer one; without an unstable point in the box, the same points scaled by
``k_search``).  The lower bound is certified when the
model function is a :class:`~robustdesign.analysis.multilinear.MultilinearTF`
(zero exclusion over the whole frequency range,
:mod:`robustdesign.analysis.tf_certificate`); a model function that is a
black box gets none (``margin_lower`` is None).  A found instability is
certain; a search that finds none proves nothing.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .._tolerances import DT_RTOL, SCALE_INSET, TIE_BREAK
from ..controller import DiscreteController
from ._response import ss_response
from ..sampled import closed_loop_matrix, delay_line
from .model_box import ModelBox
from .robust import (QUANTITIES, RadiusMap, RobustStability, WorstCase, grid_margins,
                     nearest_ray)
from .uncertainty import UncertaintyError

__all__ = ["ModelRobustStability", "robust_stability_models", "robust_stability", "model_radii",
           "box_radii"]

#: Unstable points whose rays are bisected for the upper bound, the most unstable first
#: (fewer than the benchmark's: each radius here calls the user's model function).
RAY_CANDIDATES = 32
#: Rounds of the upper bound's search after the first bisection, at most.
UPPER_ROUNDS = 6

#: A worst radius is confirmed when python-control's closed loop agrees with the fast
#: path to this (absolute; both are moduli of eigenvalues near 1).
CONFIRM_TOL = 1e-6


class ModelRobustStability(RobustStability):
    """:class:`RobustStability` over a :class:`ModelBox` (no gear slope column)."""

    def table(self) -> str:
        """The worst case per quantity (units in brackets), then the margin bounds."""
        lines = [f"robust stability of {self.controller!r} over box {self.box!r} "
                 f"({self.evaluations} points, {self.seconds:.1f} s)",
                 f"{'quantity':<34} {'worst':>10} {'w rad/s':>9} {'confirmed':>9}  where"]
        for q, (text, unit, _) in QUANTITIES.items():
            label = text + (f" ({unit})" if unit else "")
            if q not in self.worst:
                lines.append(f"{label:<34} {'-':>10}")
                continue
            w = self.worst[q]
            v = 1e3 * w.value if q == "delay" else w.value
            where = " ".join(f"{k}={x:.4g}" for k, x in w.factors.items())
            lines.append(f"{label:<34} {(f'{v:.6f}' if q == 'radius' else f'{v:.4g}'):>10} "
                         f"{w.omega:9.1f} {'yes' if w.confirmed else 'NO':>9}  {where}")
        up = (f"none found up to x{self.searched_scale:.3g}" if self.margin_upper is None
              else f"{self.margin_upper:.4g}")
        if self.certificate is None:
            lo = "not certified (the model function is a black box; a MultilinearTF is certified)"
        elif not self.certificate:
            lo = f"none certified ({getattr(self, '_certificate_reason', '')})"
        else:
            lo = (f"{self.margin_lower:.4g} (certified by zero exclusion, "
                  f"{self.certificate.items} items, {self.certificate.seconds:.2f} s)")
        lines.append(f"verdict: {self.verdict()}")
        lines.append(f"stability margin k (box scaled about nominal): lower {lo}, upper {up}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready summary (:meth:`RobustStability.to_dict`; no gear slope, NaN -> None)."""
        def clean(x):
            if isinstance(x, dict):
                return {k: clean(v) for k, v in x.items() if k not in ("k1", "segment")}
            return None if isinstance(x, float) and not math.isfinite(x) else x
        return clean(super().to_dict())

    def radius_map(self, n: int = 41, names: tuple[str, str] | None = None) -> RadiusMap:
        """Radius over two parameters (the two most influential), the others at the worst."""
        box, w = self._box, self.worst["radius"]
        if names is None:
            order = sorted(self.influence, key=lambda k: -abs(self.influence[k]))
            names = tuple(order[:2]) if len(order) >= 2 else (order[0], order[0])
        ix, iy = box.names.index(names[0]), box.names.index(names[1])
        g = np.linspace(-1, 1, n)
        X, Y = np.meshgrid(g, g)
        pts = np.repeat(w.point[None, :], n * n, axis=0)
        pts[:, ix], pts[:, iy] = X.ravel(), Y.ravel()
        r = model_radii(self._ctrl, box, pts)[:, w.segment]
        return RadiusMap(self.controller, self.box, names[0], names[1], box[names[0]].value(g),
                         box[names[1]].value(g), r.reshape(n, n), w.segment,
                         w.factors[names[0]], w.factors[names[1]])


def _radius_of(ctrl, box, sampled) -> np.ndarray:
    return np.array([np.abs(np.linalg.eigvals(closed_loop_matrix(Ad, Bd, C, ctrl, 1.0,
                                                                  box.delay))).max()
                     for Ad, Bd, C in sampled])


def model_radii(ctrl, box: ModelBox, pts) -> np.ndarray:
    """Spectral radius ``(P, S)``: each point, each of the ``S`` models; NaN where the
    model function refuses the point (a scaled point outside what it accepts)."""
    rows = []
    for p in pts:
        try:
            r = _radius_of(ctrl, box, box.sampled(p))
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            r = np.full(box.n_models, np.nan)
        if len(r) != box.n_models:
            raise UncertaintyError(f"the model returned {len(r)} model(s) at "
                                   f"{box.label(p)}, {box.n_models} at the nominal")
        rows.append(r)
    return np.array(rows).reshape(len(rows), box.n_models)


def _grid(ctrl, box, pts, omega) -> dict[str, np.ndarray]:
    """Grid margins ``(P, S)`` per quantity (NaN where unstable or refused)."""
    z = np.exp(1j * omega * box.h)
    c = ss_response(ctrl.A, ctrl.B, ctrl.C, ctrl.D, z)[:, 0, 0] if ctrl.order else \
        np.full(z.shape, ctrl.D[0, 0], dtype=complex)
    out = {q: [] for q in QUANTITIES if q != "radius"}
    for p in pts:
        rows = {q: [] for q in out}
        for Ad, Bd, C in box.sampled(p):
            A, cd = delay_line(Ad, C, box.delay)
            B = np.zeros((A.shape[0], 1))
            B[:Ad.shape[0]] = Bd
            L = c * ss_response(A, B, cd, np.zeros((1, 1)), z)[:, 0, 0]
            g = grid_margins(L[None, :], omega)
            stable = _radius_of(ctrl, box, [(Ad, Bd, C)])[0] < 1
            for q in out:
                rows[q].append(float(g[q][0]) if stable else np.nan)
        for q in out:
            out[q].append(rows[q])
    return {q: np.array(v) for q, v in out.items()}


def _confirm_radius(ctrl, box, point, seg) -> WorstCase:
    """The worst radius by python-control's closed loop (an independent path)."""
    import control

    member = box.members(point)[seg]
    G = member.discrete[0, 0]
    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    poles = np.asarray(control.poles(control.feedback(K * G, 1)), dtype=complex)
    fast = float(_radius_of(ctrl, box, [box.sampled(point)[seg]])[0])
    j = int(np.argmax(np.abs(poles) + TIE_BREAK * (poles.imag >= 0)))
    pole = poles[j] if poles[j].imag >= 0 else np.conj(poles[j])
    r = float(np.abs(poles).max())
    return WorstCase("radius", r, np.array(point, float), box.factors(point), int(seg),
                     math.nan, complex(pole), float(abs(np.angle(pole)) / box.h),
                     abs(r - fast) < CONFIRM_TOL)


_FIELDS = {"disk": ("disk_alpha", "disk_omega", None),
           "gain_upper": ("gm_upper", "gm_upper_omega", "gm_upper"),
           "gain_lower": ("gm_lower", "gm_lower_omega", "gm_lower"),
           "delay": ("dm", "dm_omega", "delay")}


def _worst_margins(ctrl, box, pts, g, starts: int) -> dict:
    """The screened worst points per margin, recomputed by ``loop_margins``."""
    from .margins import loop_margins

    out = {}
    for q, (value_f, omega_f, check) in _FIELDS.items():
        larger_worse = QUANTITIES[q][2]
        v = np.where(np.isfinite(g[q]), g[q], -np.inf if larger_worse else np.inf)
        order = np.argsort(-v if larger_worse else v, axis=None, kind="stable")[:starts]
        best = None
        for flat in order:
            i, s = np.unravel_index(flat, v.shape)
            if not np.isfinite(v[i, s]):
                continue
            lm = loop_margins(ctrl, box.members(pts[i])[s])
            val = getattr(lm, value_f)
            if lm.stable and math.isfinite(val) and (
                    best is None or (val > best[0] if larger_worse else val < best[0])):
                best = (val, i, s, lm)
        if best is not None:
            val, i, s, lm = best
            ok = lm.verified if check is None else lm.checks.get(check, True)
            out[q] = WorstCase(q, float(val), pts[i].copy(), box.factors(pts[i]), int(s),
                               math.nan, complex(0), float(getattr(lm, omega_f)), bool(ok))
    return out


def _local_max(ctrl, box, x0, seg, maxiter, bound=1.0):
    """L-BFGS-B maximization of one model's radius over ``[-bound, bound]^n``."""
    import scipy.optimize

    def f(t):
        r = model_radii(ctrl, box, t[None, :])[0, seg]
        return -r if np.isfinite(r) else 0.0
    res = scipy.optimize.minimize(f, np.clip(x0, -bound, bound), method="L-BFGS-B",
                                  bounds=[(-bound, bound)] * len(x0),
                                  options={"maxiter": maxiter, "eps": 1e-7})
    return res.x, -float(res.fun)


class _Radius:
    """The largest radius of each point over its models (NaN as 0), counting the points."""

    def __init__(self, ctrl, box):
        self.ctrl, self.box, self.n = ctrl, box, 0

    def __call__(self, points) -> np.ndarray:
        points = np.atleast_2d(points)
        self.n += len(points)
        return np.nan_to_num(model_radii(self.ctrl, self.box, points), nan=0.0).max(axis=1)


def _upper_margin(ctrl, box, pts, unstable, starts, maxiter, rounds=UPPER_ROUNDS):
    """Destabilizing bound on the margin and the points evaluated for it.

    Ray bisection from the most unstable points found
    (:func:`robust.nearest_ray`); then, repeatedly, the searched points
    scaled to just inside the bound and a local maximization there: each
    round that finds an unstable point nearer the nominal lowers it, and the
    rounds stop at the first that does not.
    """
    if not unstable:
        return None, 0
    radius_of = _Radius(ctrl, box)
    upper, _ = nearest_ray(radius_of, unstable, radius_of(np.array(unstable)),
                           RAY_CANDIDATES, 30)
    for _ in range(rounds):
        inner = pts * upper * (1 - SCALE_INSET)
        rr = radius_of(inner)
        i = int(np.argmax(rr))
        seg = int(np.argmax(model_radii(ctrl, box, inner[i:i + 1])[0]))
        x, v = _local_max(ctrl, box, inner[i], seg, maxiter, upper * (1 - SCALE_INSET))
        bad = np.flatnonzero(rr >= 1)
        cands, radii = list(inner[bad]) + ([x] if v >= 1 else []), list(rr[bad]) + (
            [v] if v >= 1 else [])
        if not cands:
            break
        k, _ = nearest_ray(radius_of, cands, radii, RAY_CANDIDATES, 30)
        if k >= upper:
            break
        upper = k
    return upper, radius_of.n


def _check(ctrl, box, samples):
    if not isinstance(ctrl, DiscreteController):
        raise TypeError(f"robust stability needs a DiscreteController, got "
                        f"{type(ctrl).__name__}")
    if abs(ctrl.dt - box.h) > DT_RTOL * box.h:
        raise UncertaintyError(f"the controller samples at dt = {ctrl.dt:g} s, the box's "
                               f"models at h = {box.h:g} s; build the box with h=ctrl.dt")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise UncertaintyError(f"samples must be an integer >= 0, got {samples!r}")


def robust_stability_models(ctrl: DiscreteController, box: ModelBox, samples: int = 256,
                            seed: int = 0, method: str = "sobol", starts: int = 3,
                            maxiter: int = 30, max_corners: int = 4096, margins: bool = True,
                            k_search: float = 4.0, n_omega: int = 400, certify: bool = True,
                            certify_budget: int = 20_000, certify_steps: int = 10,
                            upper: bool = True, **ignored) -> ModelRobustStability:
    """Worst-case stability and margins of ``ctrl`` over a :class:`ModelBox` (module doc).

    Parameters as :func:`robustdesign.analysis.robust.robust_stability`;
    ``k_search`` is the scale searched for the margin's upper bound when the
    box itself holds no unstable point, ``n_omega`` the points of the
    margins' log grid (0.01 rad/s to ``pi/h``).  ``certify`` (a
    :class:`MultilinearTF` model only) bisects the certified scale below the
    upper bound (:func:`~robustdesign.analysis.tf_certificate.certified_margin_tf`
    with ``certify_steps`` certificates of at most ``certify_budget`` tests).

    Returns
    -------
    ModelRobustStability

    Examples
    --------
    An integrator ``k / s`` under proportional control with one sample of
    delay: ``z^2 - z + g`` with ``g = k h Kp`` is unstable from ``g = 1``, so
    for ``k`` in ``[50, 150]`` about 80 (``h Kp = 0.01``) from ``k = 100``,
    the box scaled by ``(100 - 80) / (150 - 80) = 2/7``:

    >>> import control
    >>> box = ModelBox(lambda k: control.tf([k], [1, 0]), {"k": (50.0, 80.0, 150.0)},
    ...                h=0.01, delay=1)
    >>> P = DiscreteController.from_tf([1.0], [1.0], 0.01, "P")
    >>> res = robust_stability_models(P, box, samples=8, margins=False)
    >>> res.stable, round(res.margin_upper, 6), res.worst["radius"].confirmed
    (False, 0.285714, True)
    """
    t0 = time.perf_counter()
    _check(ctrl, box, samples)
    pts = [np.zeros((1, box.dim))]
    if 2 ** box.dim <= max_corners:
        pts.append(box.corners())
    if samples:
        pts.append(box.sample(int(samples), seed, method))
    pts = np.concatenate(pts)
    r = model_radii(ctrl, box, pts)
    evaluations = len(pts)
    flat = np.where(np.isfinite(r), r, -np.inf)
    best = None
    for i in np.argsort(-flat.max(axis=1), kind="stable")[:starts]:
        s = int(np.argmax(flat[i]))
        x, v = _local_max(ctrl, box, pts[i], s, maxiter)
        cand = (v, x, s) if v >= flat[i, s] else (flat[i, s], pts[i], s)
        if best is None or cand[0] > best[0]:
            best = cand
    worst = {"radius": _confirm_radius(ctrl, box, best[1], best[2])}
    if margins:
        omega = np.logspace(-2, math.log10(math.pi / box.h), n_omega)
        worst.update(_worst_margins(ctrl, box, pts, _grid(ctrl, box, pts, omega), starts))
    unstable = [pts[i] for i in np.flatnonzero(flat.max(axis=1) >= 1)]
    if worst["radius"].value >= 1:
        unstable.append(best[1])
    stable = bool(worst["radius"].value < 1 and not unstable)
    if not upper:              # the unit box only
        unstable, k_search, certify = [], 1.0, False
    elif not unstable:         # the worst points, scaled: the likeliest to destabilize
        far = pts[np.argsort(-flat.max(axis=1), kind="stable")[:64]] * k_search
        rf = model_radii(ctrl, box, far)
        evaluations += len(far)
        unstable = [far[i] for i in np.flatnonzero(np.nan_to_num(rf, nan=0).max(axis=1) >= 1)]
    upper, n = _upper_margin(ctrl, box, pts, unstable, starts, maxiter)
    evaluations += n
    w = worst["radius"]
    influence = {}
    if len(pts) > box.dim + 1:
        X = np.column_stack([np.ones(len(pts)), pts])
        y = np.nan_to_num(r[:, w.segment], nan=0.0)
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        influence = {n: float(c) for n, c in zip(box.names, coef[1:])}
    lower, cert, reason = _certified(ctrl, box, upper, stable, certify, k_search,
                                     certify_steps, certify_budget)
    res = ModelRobustStability(ctrl.name, box.name, stable, worst,
                               lower, upper, w.omega, k_search, evaluations,
                               time.perf_counter() - t0, cert, influence, None, (pts, r))
    object.__setattr__(res, "_certificate_reason", reason)
    object.__setattr__(res, "_box", box)
    object.__setattr__(res, "_ctrl", ctrl)
    return res


def _certified(ctrl, box, upper, stable, certify, k_search, steps, budget):
    """``(margin_lower, certificate, reason)``: certificate None when not attempted
    (a black-box model, ``certify=False``), False when none was found."""
    from .multilinear import MultilinearTF
    from .tf_certificate import certified_margin_tf

    if not certify or not isinstance(box.model_fn, MultilinearTF):
        return None, None, ""
    if not stable and upper is None:
        return None, False, "an unstable point was found"
    lower, cert = certified_margin_tf(ctrl, box, upper, max_scale=k_search, steps=steps,
                                      budget=budget)
    if lower is None:
        return None, False, cert
    return lower, cert, ""


def box_radii(ctrl, box, points) -> np.ndarray:
    """Closed-loop spectral radius ``(P, S)`` at normalized points of any box.

    A box of the user's plant: :func:`model_radii` (one column per model, NaN
    where its function refuses a point); a box of the benchmark: the batched
    :meth:`robustdesign.analysis.robust.BoxLoop.radii` (one column per gear slope).
    """
    if isinstance(box, ModelBox):
        return model_radii(ctrl, box, points)
    from .robust import BoxLoop

    return BoxLoop(ctrl, box).radii(points)[0]


def robust_stability(ctrl, box, *args, **kwargs):
    """:func:`robust_stability_models` for a :class:`ModelBox`, else the benchmark's search.

    The benchmark's boxes go to :func:`robustdesign.analysis.robust.robust_stability`
    (its docstring: parameters, certified lower bound); a box of the user's
    plant (:meth:`UncertaintyBox.from_model`) to :func:`robust_stability_models`.
    """
    if isinstance(box, ModelBox):
        return robust_stability_models(ctrl, box, *args, **kwargs)
    from . import robust

    return robust.robust_stability(ctrl, box, *args, **kwargs)
