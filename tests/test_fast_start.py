"""What makes a command-line evaluation start fast, and that it changes no number.

The batch kernel compiled ahead of time (``simulate.aot``) must compute what the
JIT kernel computes, bit for bit; the segment maps stored on disk
(``simulate.mapstore``) must be the maps computed; an evaluation that has both
must not import numba or scipy.linalg; ``one_blas_thread`` must still limit a
BLAS library loaded inside a block.  (How fast it starts is a figure of
``make bench``, not a test.)
"""
import json
import os
import subprocess
import sys
from pathlib import Path
from unittest import mock

import numpy as np
import pytest

from robustdesign import Plant, Run, Simulator, load_controller
from robustdesign.simulate import _kernel, aot, mapstore, segments

DESIGNS = Path(__file__).resolve().parents[1] / "designs" / "controllers"


@pytest.fixture(scope="module")
def compiled():
    """The ahead-of-time kernel (built here if ``make setup`` has not)."""
    fn = aot.load()
    if fn is None:
        try:
            aot.build()
        except Exception as exc:  # pragma: no cover - no C compiler on this machine
            pytest.skip(f"cannot compile the kernel ahead of time: {exc}")
        fn = aot.load()
    return fn


def _cli(args, **env):
    """``robustdesign ARGS`` in a fresh process: (stdout, the modules it imported)."""
    code = ("import sys, io, json, contextlib\n"
            "from robustdesign.cli import main\n"
            "out = io.StringIO()\n"
            "with contextlib.redirect_stdout(out):\n"
            f"    main({list(args)!r})\n"
            "print(json.dumps([out.getvalue(), sorted(sys.modules)]))\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, **env})
    text, modules = json.loads(run.stdout.splitlines()[-1])
    return text, set(modules)


# -- the ahead-of-time kernel -------------------------------------------------------
@pytest.mark.parametrize("integrator", ["exact", "rk4"])
def test_the_compiled_kernel_is_the_jit_kernel_bit_for_bit(bench, pid, flipped_pid, compiled,
                                                           integrator):
    hinf = load_controller(DESIGNS / "hinf_C2.json")
    runs = [Run("nom", pid), Run("M2:1", pid), Run("M1:3", hinf, gain=2.5),
            Run("nom", hinf, delay=4), Run("nom", flipped_pid), Run("M1:1", hinf, delay=0)]
    sim = Simulator(bench, integrator=integrator)
    out = {}
    for name, kernel in (("aot", compiled), ("jit", _kernel.simulate_batch)):
        batch = sim._batch(runs)
        batch.kernel = kernel
        out[name] = batch.run(0, len(runs))
    assert out["aot"][4].diverged and not out["aot"][0].diverged    # a divergence is there
    for a, j in zip(out["aot"], out["jit"]):
        assert a.diverged_at == j.diverged_at
        assert a.z.tobytes() == j.z.tobytes() and a.u.tobytes() == j.u.tobytes()


def test_an_evaluation_is_the_same_document_with_either_kernel(compiled):
    for args in (["evaluate", "pid", "--json"],
                 ["evaluate", str(DESIGNS / "tuned_C1.json"), "--c2",
                  str(DESIGNS / "tuned_C2.json"), "--json", "--integrator", "rk4"]):
        fast, loaded = _cli(args)
        slow, loaded_jit = _cli(args, ROBUSTDESIGN_AOT="0")
        assert fast == slow and json.loads(fast)["V"] > 0
        assert "numba" not in loaded and "numba" in loaded_jit


def test_an_evaluation_imports_neither_numba_nor_scipy_linalg(compiled):
    _cli(["evaluate", "pid", "--quick"])             # stores the maps if not yet there
    text, loaded = _cli(["evaluate", "pid", "--quick"])
    assert "V_set" in text
    assert any(m.startswith("robustdesign.simulate._kernel_aot_") for m in loaded)
    heavy = ("numba", "llvmlite", "scipy.linalg", "control", "cvxpy", "matplotlib")
    assert not [m for m in loaded if any(m == h or m.startswith(h + ".") for h in heavy)]


def test_the_compiled_kernel_refuses_arrays_it_would_misread(bench, pid, compiled):
    batch = Simulator(bench)._batch([Run("nom", pid)])
    F, offset, order = batch.ctrl
    seq = batch.sim.sequence
    z = np.empty((1, seq.n_samples))
    args = [batch.P, batch.maps, batch.bp, True, F, offset, order, batch.model, batch.which,
            batch.gain, batch.delay, seq.w, seq.v, seq.noise, 20.0, bench.h, 2, 1.0, 1e12,
            z, z.copy(), np.zeros(1, np.int64)]
    strided = list(args)
    strided[11] = np.repeat(seq.w, 2)[::2]                    # right values, not contiguous
    as_ints = list(args)
    as_ints[5] = offset.astype(np.float64)                    # same itemsize, other type
    for bad in (strided, as_ints):
        with pytest.raises(TypeError, match="C-contiguous"):
            compiled(*bad)
    compiled(*args)
    assert np.isfinite(args[19]).all()


def test_a_build_for_another_kernel_is_not_loaded(compiled, monkeypatch):
    assert callable(aot.load())
    monkeypatch.setattr(aot, "_digest", lambda: "0" * 64)     # as after an edit of _kernel.py
    assert aot.load() is None
    monkeypatch.undo()
    with mock.patch.dict(os.environ, {"ROBUSTDESIGN_AOT": "0"}):
        assert aot.load() is None


def test_the_compiled_kernel_releases_the_gil(compiled):
    # the simulator's threads run in parallel only if the call lets go of the GIL
    # (nogil=True for the JIT kernel); the module calls PyEval_SaveThread to do so
    built = list(mapstore.folder().glob(aot.module_name() + "*"))
    assert len(built) == 1 and b"PyEval_SaveThread" in built[0].read_bytes()


# -- the stored segment maps --------------------------------------------------------
@pytest.fixture
def store(tmp_path, monkeypatch):
    """An empty map store, and no maps remembered by this process."""
    monkeypatch.setenv("ROBUSTDESIGN_CACHE_DIR", str(tmp_path))
    segments._maps.cache_clear()
    segments._SAVED.clear()
    yield tmp_path
    segments._maps.cache_clear()
    segments._SAVED.clear()


def test_stored_maps_are_the_computed_ones(bench, store):
    plant = Plant.from_benchmark(bench, "M2:1")
    computed = segments._compute(segments._generators(plant), bench.h)
    first = segments.segment_maps(plant, bench.h, store=True)
    assert first.maps.tobytes() == computed.tobytes()
    assert len(list(store.iterdir())) == 1
    segments._maps.cache_clear()                       # a later process
    with mock.patch.object(segments, "_compute", side_effect=AssertionError("computed")):
        again = segments.segment_maps(plant, bench.h)
    assert again.maps.tobytes() == computed.tobytes() and not again.maps.flags.writeable
    assert again.maps.flags.c_contiguous and again.maps.flags.aligned


def test_a_foreign_or_damaged_file_is_recomputed_and_replaced(bench, store):
    plant = Plant.from_benchmark(bench, "nom")
    good = segments.segment_maps(plant, bench.h, store=True).maps.tobytes()
    (path,) = store.iterdir()
    for damage in (lambda b: b[:-8], lambda b: bytes(32) + b[32:]):   # cut; another digest
        path.write_bytes(damage(path.read_bytes()))
        segments._maps.cache_clear()
        segments._SAVED.clear()
        assert segments.segment_maps(plant, bench.h, store=True).maps.tobytes() == good
        assert path.read_bytes()[32:] == good


def test_only_the_definitions_models_are_stored(bench, pid, store):
    sim = Simulator(bench)
    point = Plant.from_factors(bench, "box:1", {**bench.factors("nom"), "Jm": 1.07})
    sim.register(point)
    sim.run_many([Run("box:1", pid), Run("M1:2", pid)])
    names = list(store.iterdir())
    assert len(names) == 1                             # M1:2, not the box point
    assert names[0].read_bytes()[32:] == segments.segment_maps(
        sim.plant("M1:2"), bench.h).maps.tobytes()


def test_an_unwritable_store_only_costs_the_computation(bench, store):
    blocker = store / "file"
    blocker.write_text("not a folder")
    with mock.patch.dict(os.environ, {"ROBUSTDESIGN_CACHE_DIR": str(blocker / "maps")}):
        seg = segments.segment_maps(Plant.from_benchmark(bench, "M1:1"), bench.h, store=True)
    assert seg.maps.shape == (5, segments.FRACTIONS, 8, 11)


# -- one BLAS thread ------------------------------------------------------------------
def test_a_blas_loaded_inside_a_block_is_limited_until_the_outer_block_ends():
    code = ("import numpy, threadpoolctl, json\n"
            "from robustdesign.threads import one_blas_thread\n"
            "def blas():\n"
            "    return sorted((i['filepath'], i['num_threads']) for i in\n"
            "                  threadpoolctl.threadpool_info() if i['user_api'] == 'blas')\n"
            "before = blas()\n"
            "with one_blas_thread():\n"
            "    import scipy.linalg\n"
            "    loaded = blas()\n"
            "    with one_blas_thread():\n"
            "        inner = blas()\n"
            "    after_inner = blas()\n"
            "print(json.dumps([before, loaded, inner, after_inner, blas()]))\n")
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env).stdout
    before, loaded, inner, after_inner, end = json.loads(out.splitlines()[-1])
    assert len(loaded) == len(before) + 1                     # scipy brought its own BLAS
    assert all(n == 1 for _, n in inner + after_inner)
    original = dict(before) | {p: n for p, n in loaded if p not in dict(before)}
    assert dict(end) == original                              # every limit undone
