"""Certificates of robust stability over a box: found once, stored, checked by anyone.

A :class:`BoxCertificate` says: the loop of this controller (digest) on this
plant definition (digest) is stable for every parameter of this box scaled
by ``scale`` about its nominal, at every gear segment.  It carries the
evidence: per segment, a cover of ``[0, pi/h]`` x box by items (a
frequency interval times a sub-box) with the direction of each item's
exclusion test, or a mark that the item is proven by passivity (its
frequency interval has ``Re K < 0``; :mod:`robustdesign.analysis.zero_exclusion`,
steps 4 and 5).  Finding the
cover is a branch and bound; checking it recomputes every item's test,
checks that the items cover everything and that the nominal loop is stable.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._tolerances import NYQUIST_RTOL
from . import zero_exclusion as zx
from .family import worst_radius

__all__ = ["BoxCertificate", "CertificateCheck", "find_certificate", "certified_margin",
           "load_certificate", "shipped_certificate", "controller_digest", "plant_digest"]

#: ``certified_margin`` tries scales at most this (relative) below the box's largest scale.
MAX_SCALE_INSET = 1e-9

FORMAT = "robustdesign box certificate 2"
#: Formats read: 1 has no passivity items.
FORMATS = ("robustdesign box certificate 1", FORMAT)

ASSUMPTIONS = (
    "the linearized sampled loop of the evaluator at each gear slope (ZOH, delay, controller)",
    "fa1, fa2, fa3 vary independently over fa's range (a larger box than fa's)",
    "items marked passive: the collocated chain's mobility is positive real for positive "
    "parameters, so no pole crosses where Re K < 0 (zero_exclusion, step 5)",
    f"LAPACK eigenvalues and the controller's frequency response exact to {zx.LAPACK_TOL:g}",
    f"controller poles within {zx.INTEGRATOR_TOL:g} of z = 1 are integrators",
    f"corner values exact to {zx.ROUNDING:g} of their absolute-value evaluation",
)


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a, dtype=float))
        h.update(repr(a.shape).encode() + a.tobytes())
    return h.hexdigest()


def controller_digest(ctrl) -> str:
    """SHA-256 of the controller's matrices and sample time."""
    return _digest(ctrl.A, ctrl.B, ctrl.C, ctrl.D, [ctrl.dt])


def plant_digest(bench, delay: int) -> str:
    """SHA-256 of the nominal physical parameters, gear slopes, ``h`` and delay certified."""
    p = bench.plant
    vals = [getattr(p, k) for k in ("Jm", "Ja1", "Ja2", "Ja3", "fm", "fa1", "fa2", "fa3",
                                    "k2", "k3", "d1", "d2", "d3")]
    return _digest(vals, bench.gear.slopes, [bench.h, delay])


@dataclass(frozen=True)
class CertificateCheck:
    """Outcome of :meth:`BoxCertificate.check`: ``ok`` and one line saying why."""

    ok: bool
    reason: str
    items: int = 0
    seconds: float = 0.0

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        return ("certificate holds: " if self.ok else "certificate REJECTED: ") + self.reason


@dataclass(frozen=True)
class BoxCertificate:
    """Evidence that a controller's loop is stable over a scaled box (module docstring).

    Attributes
    ----------
    controller, box : str
        Names, for tables.
    controller_digest, plant_digest : str
        What was certified (:func:`controller_digest`, :func:`plant_digest`).
    ranges : dict
        Factor -> ``(lower, upper, nominal)`` of the unscaled box.
    scale : float
        The certified scale (robstab's margin is at least this).
    delay : int
    slopes : tuple of float
    covers : tuple of SegmentCover
        One per slope.
    critical_omega : float
        Frequency (rad/s) of the smallest relative margin over all items.
    seconds : float
        Time taken to find it.
    """

    controller: str
    box: str
    controller_digest: str
    plant_digest: str
    ranges: dict
    scale: float
    delay: int
    slopes: tuple
    covers: tuple
    critical_omega: float = math.nan
    seconds: float = field(default=0.0, compare=False)
    assumptions: tuple = field(default=ASSUMPTIONS)

    @property
    def items(self) -> int:
        """Items of the proof, over every segment."""
        return sum(len(c) for c in self.covers)

    # -- checking ------------------------------------------------------------------
    def check(self, ctrl, box, bench=None) -> CertificateCheck:
        """Recompute the proof for ``ctrl`` over ``box``; reject it with a reason if it fails.

        Parameters
        ----------
        ctrl : DiscreteController
        box : UncertaintyBox
            Must have the certificate's ranges (the scale is the certificate's).
        bench : Benchmark, optional
            Default: the box's.
        """
        t0 = time.perf_counter()
        bench = bench or box.bench

        def no(reason):
            return CertificateCheck(False, reason, self.items, time.perf_counter() - t0)

        if controller_digest(ctrl) != self.controller_digest:
            return no(f"stale: made for another controller than {ctrl.name!r} (digest differs)")
        if plant_digest(bench, self.delay) != self.plant_digest:
            return no("stale: made for another plant definition, sample time or delay")
        ranges = {p.name: (p.lower, p.upper, p.nominal) for p in box.parameters}
        if {k: tuple(v) for k, v in self.ranges.items()} != ranges:
            return no(f"made for another box than {box.name!r} (ranges differ)")
        if len(self.covers) != len(bench.gear.slopes) or \
                not np.array_equal(np.asarray(self.slopes), np.asarray(bench.gear.slopes)):
            return no("the gear segments differ from the definition's")
        try:
            qf = zx.ControllerFactor(ctrl, self.delay)
        except zx.CertificateError as exc:
            return no(str(exc))
        r = _nominal_radius(ctrl, box, self.delay)
        if not r < 1 - zx.LAPACK_TOL:
            return no(f"the nominal loop is not stable (spectral radius {r:.12g})")
        w_end = math.pi / bench.h
        for seg, (slope, cov) in enumerate(zip(bench.gear.slopes, self.covers)):
            gap = _coverage_gap(cov, w_end)
            if gap:
                return no(f"segment {seg}: {gap}")
            cb = zx.chain_box(bench, box, self.scale, slope)
            margin = np.empty(len(cov))
            pas, hul = np.flatnonzero(cov.passive), np.flatnonzero(~cov.passive)
            margin[pas] = zx.passive_margins(qf, cov.w_lo[pas], cov.w_hi[pas])
            if hul.size:
                lo, hi = cb.sub(cov.frac_lo[hul], cov.frac_hi[hul])
                margin[hul] = zx.item_margins(qf, cov.w_lo[hul], cov.w_hi[hul], lo, hi,
                                              np.exp(1j * cov.angle[hul]))["margin"]
            bad = np.flatnonzero(~(margin > 0))
            if bad.size:
                i = int(bad[0])
                test = "is not passive (Re K >= 0)" if cov.passive[i] else "does not exclude zero"
                return no(f"segment {seg}: item {i} ({cov.w_lo[i]:.6g}..{cov.w_hi[i]:.6g} rad/s) "
                          f"{test} (margin {margin[i]:.3g})")
        return CertificateCheck(True, f"stable over {self.box} x{self.scale:.4g} at all "
                                      f"{len(self.covers)} gear segments ({self.items} items)",
                                self.items, time.perf_counter() - t0)

    def own_box(self, bench):
        """The (unscaled) box the certificate was made for, rebuilt from its ranges."""
        from .uncertainty import UncertainParameter, UncertaintyBox

        return UncertaintyBox([UncertainParameter(k, *v) for k, v in self.ranges.items()],
                              bench, self.box)

    def implied_scale(self, box) -> float:
        """The largest ``t`` with ``box.scaled(t)`` inside the certified box (0 if none).

        A box of fewer or narrower ranges about the same nominal (M1 inside M2)
        is proven stable up to that scale by this certificate.
        """
        t = math.inf
        for p in box.parameters:
            if p.name not in self.ranges:
                return 0.0
            lo, hi, nom = self.ranges[p.name]
            if nom != p.nominal:
                return 0.0
            if p.nominal > p.lower:
                t = min(t, self.scale * (nom - lo) / (p.nominal - p.lower))
            if p.upper > p.nominal:
                t = min(t, self.scale * (hi - nom) / (p.upper - p.nominal))
        return t if math.isfinite(t) else 0.0

    def margin_for(self, ctrl, box, bench=None) -> tuple[float | None, CertificateCheck]:
        """The certified margin of ``box`` this certificate proves, after checking it in full.

        ``(scale, check)``: ``scale`` None when the check fails or the box is
        not inside the certified one; the certificate's own box gives its scale.
        """
        bench = bench or box.bench
        check = self.check(ctrl, self.own_box(bench), bench)
        if not check:
            return None, check
        t = self.implied_scale(box)
        if not t > 0:
            return None, CertificateCheck(False, f"box {box.name!r} is not inside the "
                                                 f"certified {self.box} x{self.scale:.4g}",
                                          check.items, check.seconds)
        if box.name != self.box:
            check = CertificateCheck(True, check.reason + f"; it holds {box.name} up to x{t:.4g}",
                                     check.items, check.seconds)
        return t, check

    # -- storage -----------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready form (arrays as lists; float64 values round-trip exactly)."""
        return {"format": FORMAT, "controller": self.controller, "box": self.box,
                "controller_digest": self.controller_digest, "plant_digest": self.plant_digest,
                "ranges": {k: list(v) for k, v in self.ranges.items()}, "scale": self.scale,
                "delay": self.delay, "slopes": list(self.slopes),
                "critical_omega": self.critical_omega, "seconds": round(self.seconds, 3),
                "assumptions": list(self.assumptions),
                "segments": [{"w_lo": c.w_lo.tolist(), "w_hi": c.w_hi.tolist(),
                              "angle": c.angle.tolist(), "splits": _splits(c),
                              "passive": np.flatnonzero(c.passive).tolist()}
                             for c in self.covers]}

    @classmethod
    def from_dict(cls, data: dict, where: str = "certificate") -> "BoxCertificate":
        """Inverse of :meth:`to_dict`; a malformed one raises ``ValueError`` naming ``where``."""
        try:
            if data.get("format") not in FORMATS:
                raise ValueError(f"format {data.get('format')!r} is none of {FORMATS}")
            covers = tuple(_cover(s) for s in data["segments"])
            for c in covers:
                n = len(c.w_lo)
                if not (c.w_hi.shape == (n,) and c.frac_lo.shape == (n, 14)
                        and c.frac_hi.shape == (n, 14) and c.angle.shape == (n,)):
                    raise ValueError("segment arrays of inconsistent shapes")
            return cls(str(data["controller"]), str(data["box"]),
                       str(data["controller_digest"]), str(data["plant_digest"]),
                       {k: tuple(float(x) for x in v) for k, v in data["ranges"].items()},
                       float(data["scale"]), int(data["delay"]),
                       tuple(float(x) for x in data["slopes"]), covers,
                       float(data.get("critical_omega", math.nan)),
                       float(data.get("seconds", 0.0)), tuple(data.get("assumptions", ())))
        except (KeyError, TypeError, AttributeError, IndexError) as exc:
            raise ValueError(f"{where}: malformed certificate ({exc})") from None
        except ValueError as exc:
            raise ValueError(f"{where}: malformed certificate ({exc})") from None

    def save(self, path) -> None:
        """Write the certificate as JSON (gzip-compressed when ``path`` ends in ``.gz``)."""
        text = (json.dumps(self.to_dict()) + "\n").encode()
        path = Path(path)
        if path.suffix == ".gz":
            import gzip

            text = gzip.compress(text, mtime=0)
        path.write_bytes(text)


def _splits(cov) -> list:
    """Each item's sub-box as ``[[parameter index, lower, upper], ...]`` (the halved ones only)."""
    out = []
    for lo, hi in zip(cov.frac_lo, cov.frac_hi):
        cut = np.flatnonzero((lo != 0) | (hi != 1))
        out.append([[int(a), float(lo[a]), float(hi[a])] for a in cut])
    return out


def _cover(seg: dict):
    """Inverse of the stored form of one segment (:func:`_splits`)."""
    n = len(seg["w_lo"])
    lo, hi = np.zeros((n, len(zx.PHYS))), np.ones((n, len(zx.PHYS)))
    if len(seg["splits"]) != n:
        raise ValueError("segment arrays of inconsistent lengths")
    for i, cuts in enumerate(seg["splits"]):
        for a, l, u in cuts:
            lo[i, int(a)], hi[i, int(a)] = float(l), float(u)
    passive = np.zeros(n, dtype=bool)
    marked = np.asarray(seg.get("passive", []), dtype=np.int64)
    if marked.size and (marked.min() < 0 or marked.max() >= n):
        raise ValueError("a passive item index outside the segment")
    passive[marked] = True
    return zx.SegmentCover(np.asarray(seg["w_lo"], dtype=float),
                           np.asarray(seg["w_hi"], dtype=float), lo, hi,
                           np.asarray(seg["angle"], dtype=float), passive)


def load_certificate(path) -> BoxCertificate:
    """Read a certificate written by :meth:`BoxCertificate.save`."""
    import gzip

    path = Path(path)
    try:
        raw = path.read_bytes()
        data = json.loads(gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw)
    except (OSError, EOFError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read certificate ({exc})") from None
    return BoxCertificate.from_dict(data, str(path))


def shipped_certificate(controllers, stem: str, set: str) -> Path | None:
    """The certificate file stored beside a folder of controllers, if there is one.

    ``<controllers>/../certificates/<stem>_<set>.json.gz``, else the first
    ``<stem>_*.json.gz`` there (a certificate of a larger box may hold this
    one: :meth:`BoxCertificate.margin_for` says how far), else None.

    Examples
    --------
    >>> shipped_certificate("/nowhere/controllers", "mu_C2", "M2") is None
    True
    """
    where = Path(controllers).parent / "certificates"
    path = where / f"{stem}_{set}.json.gz"
    if path.is_file():
        return path
    others = sorted(where.glob(f"{stem}_*.json.gz")) if where.is_dir() else []
    return others[0] if others else None


def _nominal_radius(ctrl, box, delay: int) -> float:
    """Largest closed-loop pole modulus of the box's nominal point over the gear slopes."""
    members = box.members(box.coordinates({p.name: p.nominal for p in box.parameters}), delay)
    return worst_radius(ctrl, members)


def _coverage_gap(cov, w_end: float) -> str:
    """'' when the items cover ``[0, w_end] x [0, 1]^14``, else what is missing.

    Between consecutive frequency end points the sub-boxes of the items
    spanning them must have total volume 1 and pairwise disjoint interiors
    (finitely many closed boxes then cover the unit cube).
    """
    if len(cov) == 0:
        return "no items"
    if np.any(cov.frac_lo < 0) or np.any(cov.frac_hi > 1) or np.any(cov.frac_lo >= cov.frac_hi):
        return "a sub-box outside the box or empty"
    if np.any(cov.w_lo >= cov.w_hi) or cov.w_lo.min() != 0 or cov.w_hi.max() < w_end:
        return f"the frequency intervals do not span [0, {w_end:.6g}] rad/s"
    # dyadic fractions (halvings) make every volume, and their sum, exact in floating point
    dyadic = lambda x, bits: np.all(np.mod(np.ldexp(x, bits), 1.0) == 0)
    if not (dyadic(cov.frac_lo, 26) and dyadic(cov.frac_hi, 26)):
        return "a sub-box that is not a repeated halving of the box"
    vol = np.prod(cov.frac_hi - cov.frac_lo, axis=1)
    if not dyadic(vol, 52):
        return "sub-boxes halved too often (more than 52 times)"
    ends = np.unique(np.concatenate([cov.w_lo, cov.w_hi]))
    for a, b in zip(ends[:-1], ends[1:]):
        on = np.flatnonzero((cov.w_lo <= a) & (cov.w_hi >= b))
        if vol[on].sum() != 1.0:
            return f"the sub-boxes over {a:.6g}..{b:.6g} rad/s have volume {vol[on].sum():.12g}"
        lo, hi = cov.frac_lo[on], cov.frac_hi[on]
        overlap = (np.minimum(hi[:, None], hi[None]) > np.maximum(lo[:, None], lo[None])).all(axis=2)
        np.fill_diagonal(overlap, False)
        if overlap.any():
            return f"overlapping sub-boxes over {a:.6g}..{b:.6g} rad/s"
    return ""


# -- finding -------------------------------------------------------------------------

def find_certificate(ctrl, box, scale: float, delay: int | None = None,
                     budget: int = 20000) -> tuple[BoxCertificate | None, dict]:
    """A certificate of ``box.scaled(scale)``, or ``(None, info)`` with the reason.

    Parameters
    ----------
    ctrl : DiscreteController
    box : UncertaintyBox
    scale : float
    delay : int, optional
        Measurement delay in samples (default: the definition's).
    budget : int
        Items evaluated per gear segment before giving up.

    Raises
    ------
    CertificateError
        The controller or the scaled box is outside what the test handles.
    """
    t0 = time.perf_counter()
    bench = box.bench
    delay = bench.control.delay_samples if delay is None else int(delay)
    qf = zx.ControllerFactor(ctrl, delay)
    w_end = math.pi / bench.h * (1 + NYQUIST_RTOL)
    if not _nominal_radius(ctrl, box, delay) < 1 - zx.LAPACK_TOL:
        return None, {"reason": "the nominal loop is unstable", "items": 0}
    covers, crit, items = [], (math.inf, math.nan), 0
    for seg, slope in enumerate(bench.gear.slopes):
        cb = zx.chain_box(bench, box, scale, slope)
        cov, info = zx.cover_segment(qf, cb, w_end, budget=budget)
        items += info["items"]
        if cov is None:
            return None, {"reason": f"segment {seg}: {info['reason']}", "items": items,
                          "critical_omega": info["critical_omega"]}
        covers.append(cov)
        if info["relative_margin"] < crit[0]:
            crit = (info["relative_margin"], info["critical_omega"])
    cert = BoxCertificate(ctrl.name, box.name, controller_digest(ctrl), plant_digest(bench, delay),
                          {p.name: (p.lower, p.upper, p.nominal) for p in box.parameters},
                          float(scale), delay, tuple(float(s) for s in bench.gear.slopes),
                          tuple(covers), float(crit[1]), time.perf_counter() - t0)
    return cert, {"items": items, "critical_omega": crit[1]}


def certified_margin(ctrl, box, k_max: float, delay: int | None = None, steps: int = 4,
                     budget: int = 20000, first: float = 0.8):
    """The largest scale certified in ``steps`` attempts, and its certificate.

    Tries ``first * k_max``, then bisects: up towards ``k_max`` after a
    success, down towards 0 after a failure.  Every value returned was
    certified (the proof does not depend on the search).

    Returns
    -------
    (float or None, BoxCertificate or None, dict)
        The scale, the certificate, and ``attempts``: ``[(scale, ok), ...]``.
    """
    k_max = min(float(k_max), box.max_scale * (1 - MAX_SCALE_INSET))
    lo, hi = 0.0, k_max
    k = first * k_max
    best, attempts = None, []
    for _ in range(steps):
        try:
            cert, info = find_certificate(ctrl, box, k, delay, budget)
        except zx.CertificateError as exc:
            attempts.append((k, False, str(exc)))
            cert = None
        else:
            attempts.append((k, cert is not None, info.get("reason", "")))
        if cert is not None:
            best, lo = cert, k
        else:
            hi = k
        k = 0.5 * (lo + hi)
    return (best.scale if best else None), best, {"attempts": attempts}
