"""Lazy imports: every public name resolves, and an evaluation loads no design tools."""
import json
import subprocess
import sys
import types

import robustdesign as rd

#: What ``robustdesign evaluate`` must not import (its start-up time counts).
HEAVY = ("control", "matplotlib", "cvxpy", "scipy.signal", "cma", "distributed",
         "robustdesign.design", "robustdesign.report", "robustdesign.plotting")


def test_every_public_name_resolves_to_what_it_names():
    for name in rd.__all__:
        value = getattr(rd, name)
        assert not isinstance(value, types.ModuleType), name
    import robustdesign.analysis.margins  # noqa: F401  (the submodule of the same name)

    assert callable(rd.margins) and callable(rd.analysis.margins)
    assert set(rd.__all__) <= set(dir(rd))


def _last_json_line(code: str):
    """Run ``code`` in a fresh interpreter; the JSON of its last printed line."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out.splitlines()[-1])


def test_an_evaluation_imports_no_design_tools():
    code = ("import sys, io, contextlib, json\n"
            "from robustdesign.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    main(['evaluate', 'pid', '--quick', '--json'])\n"
            "print(json.dumps(sorted(sys.modules)))\n")
    loaded = set(_last_json_line(code))
    # the kernel ran: the JIT one or the one compiled ahead of time (simulate.aot)
    assert any(m.startswith("robustdesign.simulate._kernel") for m in loaded)
    assert not [m for m in loaded if any(m == h or m.startswith(h + ".") for h in HEAVY)]
    # nor the analysis package: the loop matrix comes from robustdesign.sampled
    assert "robustdesign.sampled" in loaded
    assert not [m for m in loaded if m.startswith("robustdesign.analysis")]


def test_the_sampled_loop_keeps_its_earlier_name():
    """``analysis.discrete`` names the same functions as ``robustdesign.sampled``."""
    from robustdesign import sampled
    from robustdesign.analysis import discrete

    assert all(getattr(discrete, n) is getattr(sampled, n) for n in discrete.__all__)
    assert set(discrete.__all__) == set(sampled.__all__)


def test_a_box_analysis_imports_no_python_control():
    """``robust`` over a box (margins, their exact confirmation by ``loop_margins``, the
    transmission zeros) reads the members' matrices: python-control (and the matplotlib
    it imports) is not loaded, though a member still gives its ``StateSpace`` on request."""
    code = ("import sys, json\n"
            "from robustdesign import reference_pid\n"
            "from robustdesign.analysis import UncertaintyBox, robust_stability\n"
            "box = UncertaintyBox.from_ranges({'k1': 0.2, 'Jm': 0.1})\n"
            "res = robust_stability(reference_pid(), box, samples=4, starts=1, maxiter=2,\n"
            "                       certify=False)\n"
            "assert res.worst['disk'].confirmed is not None\n"
            "before = sorted(sys.modules)\n"
            "box.members(res.worst['radius'].point)[0].discrete.nstates\n"
            "print(json.dumps([before, 'control' in sys.modules]))\n")
    loaded, later = _last_json_line(code)
    assert not [m for m in loaded if m in ("control", "matplotlib") or
                m.startswith(("control.", "matplotlib."))]
    # nor scipy.stats (a second of start-up): the Sobol' samples are drawn without it
    assert not [m for m in loaded if m == "scipy.stats" or m.startswith("scipy.stats.")]
    assert later                      # the StateSpace is built when asked for
