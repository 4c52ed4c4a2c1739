"""The simulator against an independent tight-tolerance integration.

The reference here shares nothing with the package but the input arrays: the
plant right-hand side is written from the equations of BENCHMARK.md
("Plant"), with parameters read from the raw TOML and CSV files, the gear
torque integrated from its slopes, the PID run as its difference equation
``den(z) y = num(z) e``, and the plant integrated sample by sample with
Hairer's DOP853 (``scipy.integrate.ode("dop853")``, the Fortran code; rtol
1e-10, atol 1e-12) with the input held over the sample (ZOH).  The loop is BENCHMARK.md's "Control
loop": ``m_j = qm(t_j) + nu_j``, ``e_k = -m_{k-d}`` (0 before the first
measurement), ``u_k = sat(g C(z) e_k)``.

Each case is a 2 s stretch (4000 samples) holding a step into the gear's
stiff segment; every metric computed on it must agree to 0.1 %
(BENCHMARK.md: "integrate it ... accurately enough that every metric matches
a tight-tolerance reference integration to 0.1 %").
"""
from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.integrate

from conftest import shipped_data_dir, tomllib
from robustdesign import Sequence, Simulator, build_sequence
from robustdesign.evaluation.metrics import (max_torque, peak_to_peak, rms_torque,
                                           settling_time, torque_noise)

FINAL = 500           # settling: z_final over the last 0.25 s of each (1-1.5 s) window
BANDS = (1e-4, 3e-4, 1e-3)   # m: the benchmark's two bands, and one the PID settles into


# -- the independent reference -------------------------------------------------

def _definition():
    with open(shipped_data_dir() / "benchmark.toml", "rb") as fh:
        raw = tomllib.load(fh)
    with open(shipped_data_dir() / "model_sets.csv", newline="") as fh:
        rows = {f"{r['set']}:{r['model']}": r for r in csv.DictReader(fh)}
    return raw, rows


RAW, ROWS = _definition()


def reference_parameters(model: str) -> dict:
    """Plant parameters of ``model``: the TOML's [plant] times the CSV factors."""
    p = {k: v for k, v in RAW["plant"].items() if k != "gear"}
    gear = RAW["plant"]["gear"]
    slopes = np.array(gear["slopes"], dtype=float)
    if model != "nom":
        f = {k: float(v) for k, v in ROWS[model].items() if k not in ("set", "model")}
        for key in ("Jm", "Ja1", "Ja2", "Ja3", "k2", "k3", "d1", "d2", "d3", "fm"):
            p[key] *= f[key]
        for key in ("fa1", "fa2", "fa3"):
            p[key] *= f["fa"]
        slopes = slopes * f["k1"]
    p["slopes"] = slopes
    p["breakpoints"] = np.array(gear["breakpoints"], dtype=float)
    # plain floats: the right-hand side runs on Python scalars
    p = {k: float(v) if np.isscalar(v) else v for k, v in p.items()}
    ends = [*p["breakpoints"][1:], np.inf]
    p["segments"] = tuple(zip(p["breakpoints"].tolist(), ends, slopes.tolist()))
    return p


def gear_torque(p: dict, delta: float) -> float:
    """Odd, continuous, piecewise-linear g(delta) summed segment by segment: slope
    ``k_i`` times the part of ``|delta|`` between breakpoints ``i`` and ``i + 1``."""
    a, t = abs(delta), 0.0
    for start, end, slope in p["segments"]:
        if a <= start:
            break
        t += slope * (min(a, end) - start)
    return t if delta >= 0 else -t


def plant_rhs(t, x, p, u, w, v):
    """BENCHMARK.md, "Plant": four inertias, gear spring + damper, two shaft springs."""
    qm, qa1, qa2, qa3, dqm, dqa1, dqa2, dqa3 = x.tolist()
    tg = gear_torque(p, qm - qa1) + p["d1"] * (dqm - dqa1)
    t2 = p["k2"] * (qa1 - qa2) + p["d2"] * (dqa1 - dqa2)
    t3 = p["k3"] * (qa2 - qa3) + p["d3"] * (dqa2 - dqa3)
    return [dqm, dqa1, dqa2, dqa3,
            (u + w - p["fm"] * dqm - tg) / p["Jm"],
            (tg - p["fa1"] * dqa1 - t2) / p["Ja1"],
            (t2 - p["fa2"] * dqa2 - t3) / p["Ja2"],
            (t3 - p["fa3"] * dqa3 + v) / p["Ja3"]]


@dataclass
class Reference:
    z: np.ndarray
    u: np.ndarray
    deflection: np.ndarray      # |qm - qa1| at the sample instants


def reference_loop(model: str, seq: Sequence, gain: float, delay: int) -> Reference:
    """The closed loop with the reference PID, integrated sample by sample."""
    p = reference_parameters(model)
    num = np.array(RAW["reference_controller"]["num_z"])
    den = np.array(RAW["reference_controller"]["den_z"])
    h, u_max = RAW["control"]["h"], RAW["control"]["u_max"]
    n = seq.n_samples
    z, u, defl, m = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    e_past = np.zeros(num.size)              # e_k, e_{k-1}, ...
    y_past = np.zeros(den.size - 1)          # y_{k-1}, y_{k-2}, ... (before saturation)
    x = np.zeros(8)
    ode = scipy.integrate.ode(plant_rhs).set_integrator("dop853", rtol=1e-10, atol=1e-12,
                                                        nsteps=10 ** 5)
    for k in range(n):
        z[k] = (p["l1"] * x[1] + p["l2"] * x[2] + p["l3"] * x[3]) / p["n"]
        defl[k] = abs(x[0] - x[1])
        m[k] = x[0] + seq.noise[k]
        e = -m[k - delay] if k >= delay else 0.0
        e_past = np.r_[e, e_past[:-1]]
        y = (num @ e_past - den[1:] @ y_past) / den[0]
        y_past = np.r_[y, y_past[:-1]]
        u[k] = min(max(gain * y, -u_max), u_max)
        ode.set_initial_value(x, 0.0).set_f_params(p, u[k], seq.w[k], seq.v[k])
        x = ode.integrate(h)
        assert ode.successful()
    return Reference(z, u, defl)


# -- the cases -------------------------------------------------------------------

def _constructed(bench) -> Sequence:
    """2 s: a 10 Nm motor step at 0.2 s and a 5 Nm tool step at 1 s, benchmark noise."""
    n = 4000
    w, v = np.zeros(n), np.zeros(n)
    w[400:], v[2000:] = 10.0, 5.0
    noise = build_sequence(bench).noise[:n].copy()
    return Sequence(w, v, noise, w + v, bench.h)


@dataclass
class Case:
    name: str
    model: str
    slice: tuple[int, int] | None     # samples of the benchmark sequence, or None: constructed
    windows: list[tuple[int, int]]     # event windows inside the 4000 samples
    rest: tuple[int, int]
    gain: float = 1.0
    delay: int = 1
    stiff: bool = True                 # the gear reaches |qm - qa1| > k1_pos


CASES = [
    # benchmark samples [1000, 5000): the 10 Nm w-step (e1) at 1 s of the sequence
    Case("w-step nom", "nom", (1000, 5000), [(1000, 4000)], (400, 1000), stiff=False),
    # [37000, 41000): the 5 Nm v-step (e5) at 19 s, into the stiff gear segment
    Case("v-step nom", "nom", (37000, 41000), [(1000, 4000)], (400, 1000)),
    Case("v-step M2:2", "M2:2", (37000, 41000), [(1000, 4000)], (400, 1000)),
    Case("w-step M1:1 delay 4", "M1:1", (1000, 5000), [(1000, 4000)], (400, 1000),
         delay=4, stiff=False),
    # [19000, 23000): the end of the w chirp (40 Hz at 10 s) and the w release at 11 s;
    # starts with the 10 Nm step held plus the chirp
    Case("w chirp + release", "nom", (19000, 23000), [(0, 3000), (3000, 4000)], (2000, 3000),
         stiff=False),
    # a w-step and a v-step in one 2 s sequence, loop gain x2.5: the torque saturates
    Case("w+v steps gain 2.5", "nom", None, [(400, 2000), (2000, 4000)], (100, 400),
         gain=2.5),
]


def _sequence(bench, case: Case) -> Sequence:
    return _constructed(bench) if case.slice is None else build_sequence(bench).slice(*case.slice)


def _slice_metrics(z, u, holding, case: Case, band: float, h: float) -> dict[str, float]:
    out = {}
    for i, (a, b) in enumerate(case.windows):
        out[f"e{i}"] = 1e3 * peak_to_peak(z, a, b)
        out[f"Ts{i}"] = settling_time(z, a, b, band, FINAL, h)
    out["TNOISE"] = torque_noise(u, case.rest)
    out["TMAX"] = max_torque(u)
    out["TRMS"] = rms_torque(u, holding)
    return out


@pytest.fixture(scope="module", params=CASES, ids=[c.name for c in CASES])
def case_runs(request, bench, pid):
    case = request.param
    seq = _sequence(bench, case)
    ref = reference_loop(case.model, seq, case.gain, case.delay)
    runs = {s: Simulator(bench, sequence=seq, substeps=s, integrator="rk4").run(
        case.model, pid, case.gain, case.delay) for s in (2, 8)}
    runs["exact"] = Simulator(bench, sequence=seq).run(case.model, pid, case.gain, case.delay)
    return case, seq, ref, runs


@pytest.mark.parametrize("integrator", ["exact", 2])
def test_every_metric_agrees_to_a_tenth_of_a_percent(case_runs, integrator):
    """Both integrators: the exact per-segment maps (the default) and RK4 with 2 substeps."""
    case, seq, ref, runs = case_runs
    sim, h = runs[integrator], seq.h
    assert not sim.diverged
    interior = []
    for band in BANDS:
        want = _slice_metrics(ref.z, ref.u, seq.holding, case, band, h)
        got = _slice_metrics(sim.z, sim.u, seq.holding, case, band, h)
        for key in want:
            assert got[key] == pytest.approx(want[key], rel=1e-3, abs=1e-12), (key, band)
        interior += [0 < want[f"Ts{i}"] < (b - a - FINAL) * h
                     for i, (a, b) in enumerate(case.windows)]
    # at least one settling time is a real one, not the 0 / never-settled ends
    assert any(interior)


def test_trajectories_match_and_converge_with_substeps(case_runs):
    case, seq, ref, runs = case_runs
    err = {s: (np.abs(r.z - ref.z).max() / np.abs(ref.z).max(),
               np.abs(r.u - ref.u).max() / np.abs(ref.u).max()) for s, r in runs.items()}
    assert err[2][0] < 1e-5 and err[2][1] < 1e-4
    # the exact per-segment maps (breakpoint crossings split to h / 16) sit at the level
    # of RK4 with 8 substeps, below RK4 with 2 (tests/test_exact_kernel.py for more)
    assert err["exact"][0] < 3e-7 and err["exact"][1] < 1e-6
    assert err["exact"][0] < err[2][0] and err["exact"][1] < err[2][1]
    # more RK4 substeps close the gap: the difference is integration error, not loop
    # logic (4x the substeps gives 8x-40x here; the gear's kinks cost RK4 some order)
    assert err[8][0] < err[2][0] / 5 and err[8][1] < err[2][1] / 5


def test_the_case_exercises_what_it_claims(bench, case_runs):
    case, seq, ref, runs = case_runs
    k1_pos = RAW["plant"]["gear"]["k1_pos"]
    if case.stiff:
        assert ref.deflection.max() > k1_pos, "the gear never enters its stiff segment"
    if case.gain > 1:
        assert np.abs(ref.u).max() == RAW["control"]["u_max"], "no saturation"
        assert np.abs(runs[2].u).max() == bench.control.u_max
    assert np.all(seq.noise != 0)


@pytest.mark.parametrize("model", ["nom", "M2:1", "M2:2"])
def test_whole_sequence_metrics_converged_at_two_substeps(bench, pid, model):
    """All 15 metrics over the 47 s: 2 RK4 substeps agree with 16 to 0.1 % (M2:1 is
    the soft corner where the PID rings, M2:2 the stiff one)."""
    from robustdesign.evaluation.metrics import compute_metrics

    seq = build_sequence(bench)
    band = bench.requirements.band_M2 if model.startswith("M2") else bench.requirements.band_nom_M1
    got = {s: Simulator(bench, sequence=seq, substeps=s).run(model, pid) for s in (2, 16)}
    m2, m16 = (compute_metrics(r.z, r.u, seq.holding, bench, band) for r in got.values())
    for key in m2:
        assert m2[key] == pytest.approx(m16[key], rel=1e-3, abs=1e-12), key
