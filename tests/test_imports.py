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


def test_an_evaluation_imports_no_design_tools():
    code = ("import sys, io, contextlib, json\n"
            "from robustdesign.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    main(['evaluate', 'pid', '--quick', '--json'])\n"
            "print(json.dumps(sorted(sys.modules)))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    loaded = set(json.loads(out.splitlines()[-1]))
    # the kernel ran: the JIT one or the one compiled ahead of time (simulate.aot)
    assert any(m.startswith("robustdesign.simulate._kernel") for m in loaded)
    assert not [m for m in loaded if any(m == h or m.startswith(h + ".") for h in HEAVY)]
