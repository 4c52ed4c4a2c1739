"""LMI designs: full-order H-infinity cross-check and fixed-order C1 / C2.

Run from the repository root::

    .venv/bin/python designs/lmi.py
    .venv/bin/robustdesign design lmi --out designs/controllers --force   # (b) alone

(a) Full-order H-infinity synthesis by the LMIs of Gahinet & Apkarian (1994)
    on the continuous generalized plant :func:`robustdesign.design.lmi.hinf_plant`
    of the nominal model at k1 = 58.35, against the Riccati route (SLICOT
    SB10AD through ``control.hinfsyn``, and ``design.hinf.hinfsyn`` when that
    module exists): the LMI optimum, the Riccati gamma, and the closed-loop
    norms their controllers reach (``control.norm``).

(b) Fixed-order controllers for all family members at once
    (:func:`robustdesign.design.lmi.fixed_order`): the closed-loop poles of
    every vertex in the disk ``|z| < RADIUS`` (0.9995 for C1, 0.9997 for C2)
    plus the smallest common H2 bound of ``(w, v, noise) -> (1e3 z, u)``, by
    convex steps on the dilated LMIs with the slack frozen at a certificate of
    the current loop (de Oliveira, Bernussou & Geromel 1999; de Oliveira,
    Geromel & Bernussou 2002).  Start: the registered sliding-mode designs
    (``registry.get("sliding")``) truncated to the design order.  Vertices: C1 - the nominal
    model at k1_low and k1_high; C2 - the nominal model and the corner models
    M1:1, M1:2, M2:1, M2:2 (soft/heavy/weakly damped and stiff/light/well
    damped) at k1_low and k1_high; both with the loop gain x2.5 and the 2 ms
    delay on the nominal model as stability-only vertices.  The region is
    then verified on every member (5 for C1, 105 for C2) and, for C2, screened
    on every corner of the M1 and M2 uncertainty boxes (2^12 extreme members
    each, at every gear slope): the worst violating corners become box
    vertices (the region, no H2 bound) and the problem is solved again.

The orders, radii, vertex models, iterations, screened boxes and rounds are
the registered method's default specs (``designs/specs/lmi.py``).

Writes ``designs/controllers/lmi_{C1,C2}.json`` and prints the convergence,
each design's verification (the certificates' smallest eigenvalues, the H2
norms, the region on every member), worst-case margins and the evaluation.
"""
from __future__ import annotations

import time

from _common import run  # designs/_common.py, beside this script

import robustdesign as rd
from robustdesign.analysis.family import PlantFamily
from robustdesign.design.lmi import hinf_lmi, hinf_plant


def cross_check(family):
    """(a): LMI gamma vs the Riccati gamma on the same generalized plant."""
    import control

    from robustdesign.design.hinf import hinfsyn

    P = hinf_plant(family["nom / k1=58.35"])
    r = hinf_lmi(P)
    print(r, "\n")
    t0 = time.perf_counter()
    K, _, g_ric, _ = control.hinfsyn(P.system, 1, 1)
    t_ric = time.perf_counter() - t0
    n_ric = float(control.norm(P.lft(K), p="inf", tol=1e-8))
    print(f"Riccati (control.hinfsyn, SB10AD): reported gamma {g_ric:.6g}, its controller's "
          f"closed-loop norm {n_ric:.6g} ({t_ric:.1f} s)")
    K2, g_opt, _ = hinfsyn(P)
    n2 = float(control.norm(P.lft(K2), p="inf", tol=1e-8))
    print(f"Riccati (design.hinf.hinfsyn bisection): gamma_opt {g_opt:.6g}, its "
          f"controller's closed-loop norm {n2:.6g}")
    print(f"LMI optimum / Riccati controller's norm - 1 = {r.gamma / n_ric - 1:+.2%}\n")


def main():
    cross_check(PlantFamily.from_benchmark(rd.load_benchmark()))
    run("lmi")


if __name__ == "__main__":
    main()
