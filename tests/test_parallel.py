"""The parallel backends: ordered results, identical numbers on every backend."""
import time

import numpy as np
import pytest

from robustdesign.design.structures import pid_structure
from robustdesign.design.tune import TuningObjective, tune
from robustdesign.parallel import (DaskBackend, ProcessBackend, SerialBackend,
                                   get_backend)


def slow_square(x):
    """Finishes later for earlier items, so completion order reverses input order."""
    time.sleep(0.05 * (3 - x))
    return x * x


def _reversed_squares(xs):
    """A batch function whose batches finish in reverse order."""
    time.sleep(0.05 * (5 - xs[0]))
    return [x * x for x in xs]


def _wrong_length(xs):
    return xs[:-1]


@pytest.fixture(scope="module")
def candidates():
    """Three C1 candidates around the reference PID: one rejected by the linear
    screen (Kd x100), two simulated."""
    obj = TuningObjective(pid_structure(), "C1")
    x0 = obj.structure.x0
    return obj, [x0, x0 + np.array([0.1, -0.2, 0.05, 0.1]), x0 + np.array([0, 0, 2.0, 0])]


@pytest.fixture(scope="module")
def serial_scores(candidates):
    obj, xs = candidates
    return SerialBackend().map(obj, xs)


def test_serial_scores_are_the_objective(candidates, serial_scores):
    obj, xs = candidates
    assert [s.stage for s in serial_scores] == ["simulated", "simulated", "linear"]
    assert serial_scores[0] == obj(xs[0])


def test_process_pool_keeps_order_and_numbers(candidates, serial_scores):
    obj, xs = candidates
    with ProcessBackend(workers=2) as pool:
        assert pool.workers == 2
        assert pool.map(slow_square, [0, 1, 2]) == [0, 1, 4]
        assert pool.map(obj, xs) == serial_scores
        # batches: contiguous chunks to the workers, joined in order, the same numbers
        assert pool.map_batches(obj.batch, xs) == serial_scores
        assert pool.map_batches(obj.batch, xs, size=2) == serial_scores
        assert pool.map_batches(_reversed_squares, [0, 1, 2, 3, 4], size=2) == [0, 1, 4, 9, 16]
        # workers survive between calls
        assert pool.map(obj, xs[:1]) == serial_scores[:1]


def test_dask_local_cluster_same_numbers(candidates, serial_scores):
    distributed = pytest.importorskip("distributed")
    obj, xs = candidates
    with distributed.LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                                  dashboard_address=":0") as cluster:
        with DaskBackend(cluster) as dask:
            assert dask.workers == 2
            assert dask.map(slow_square, [0, 1, 2]) == [0, 1, 4]
            assert dask.map(obj, xs) == serial_scores
            assert dask.map_batches(obj.batch, xs, size=1) == serial_scores
            # a whole (tiny) tuning run: the same search on Dask as in-process
            runs = [tune(pid_structure(), budget=9, popsize=4, seed=5, backend=b,
                         callback=None) for b in (dask, "serial")]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    assert runs[0].score == runs[1].score and runs[0].backend == "dask"


def _start_state(_):
    """In a worker: its parent's pid, and whether it started with the kernels loaded
    (inherited from a preloading fork server, before its initializer ran)."""
    import os
    import sys

    return os.getppid(), "robustdesign._pool_start" in sys.modules


def test_pools_fork_from_one_preloaded_server(candidates, serial_scores):
    """The default start: every worker of every pool forked by one fork server that
    loaded the kernels, not by this process; "spawn" starts fresh interpreters.
    Both give the serial numbers."""
    import os

    from robustdesign.parallel import DEFAULT_CONTEXT

    assert DEFAULT_CONTEXT == "forkserver"                  # Linux has it
    obj, xs = candidates
    parents = set()
    for _ in range(2):
        with ProcessBackend(workers=2) as pool:
            states = pool.map(_start_state, range(4))
            assert pool.map(obj, xs) == serial_scores
        parents |= {p for p, _ in states}
        assert all(loaded for _, loaded in states)
    assert len(parents) == 1 and os.getpid() not in parents
    with ProcessBackend(workers=1, context="spawn") as pool:
        (parent, loaded), = pool.map(_start_state, [0])
        assert pool.map(obj, xs[:1]) == serial_scores[:1]
    assert parent == os.getpid() and not loaded


@pytest.mark.parametrize("context", ["forkserver", "spawn"])
def test_a_function_the_workers_cannot_receive_is_named(context):
    with ProcessBackend(workers=1, context=context) as pool:
        with pytest.raises(TypeError, match="<lambda>.*cannot be sent to the pool"):
            pool.map(lambda x: x, [1, 2])
        assert pool.map(abs, [-2]) == [2]              # the pool still works


def test_bad_backend_arguments():
    with pytest.raises(ValueError, match="unknown backend"):
        get_backend("threads")
    with pytest.raises(ValueError, match="fork"):
        ProcessBackend(1, context="fork")
    with pytest.raises(ValueError, match="positive integer"):
        ProcessBackend(0)
    with pytest.raises(RuntimeError, match="closed"):
        pool = ProcessBackend(1)
        pool.close()
        pool.map(abs, [1])
    s = SerialBackend()
    assert get_backend(s) is s
    with pytest.raises(ValueError, match="returned 1 results for 2 items"):
        s.map_batches(_wrong_length, [1, 2, 3, 4], size=2)
    assert s.map_batches(_wrong_length, []) == []


def test_the_fork_servers_workers_count_as_the_processs_children(tmp_path):
    """A script's pool workers are the fork server's children; at exit the server is
    waited for, so their CPU time reaches the script's parent (``time``, getrusage) as
    a spawned worker's does: two workers each spending about 0.5 s of CPU are seen."""
    import resource
    import subprocess
    import sys

    script = tmp_path / "burn.py"
    script.write_text(
        "import time\n"
        "from robustdesign.parallel import ProcessBackend\n"
        "def burn(seconds):\n"
        "    end = time.process_time() + seconds\n"
        "    while time.process_time() < end:\n"
        "        pass\n"
        "if __name__ == '__main__':\n"
        "    with ProcessBackend(2, import_main=True) as pool:\n"
        "        pool.map(burn, [0.5, 0.5])\n")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, str(script)], check=True, cwd=tmp_path)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime >= 0.9
