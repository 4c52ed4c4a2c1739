"""Design specs on a family of the user's plant: a spec naming a member the
family lacks is refused with the valid names, before any design; a design whose own
``verify()`` fails raises ``DesignError`` (``design_pair``) and the CLI writes nothing.
The plant: a two-mass servo with stiffness 40 / 50 / 60 Nm/rad (not the benchmark).
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import control
import pytest

import robustdesign as rd
from robustdesign.design import DesignError, registry

ROOT = Path(__file__).resolve().parents[1]

J1, J2, C_DAMP = 1e-3, 2e-3, 0.01


def two_mass(k):
    s = control.tf("s")
    return (J2 * s ** 2 + C_DAMP * s + k) / (
        s * (J1 * J2 * s ** 3 + C_DAMP * (J1 + J2) * s ** 2 + k * (J1 + J2) * s))


@pytest.fixture(scope="module")
def servo_family():
    return rd.as_family([two_mass(k) for k in (40.0, 50.0, 60.0)], 5e-4, delay=1)


def _on(spec, member):
    """The spec with every member / model it names replaced by ``member``."""
    change = {}
    for f in dataclasses.fields(spec):
        v = getattr(spec, f.name)
        if f.name == "member":
            change["member"] = member
        elif f.name == "models":
            change["models"] = (member,)
        elif dataclasses.is_dataclass(v) and not isinstance(v, type):
            change[f.name] = _on(v, member)
    return dataclasses.replace(spec, **change)


@pytest.mark.parametrize("method", ["hinf", "loopshape", "sliding", "lmi", "qft"])
def test_default_specs_naming_benchmark_members_are_refused_with_the_valid_names(
        method, servo_family):
    t0 = time.perf_counter()
    with pytest.raises(DesignError) as info:
        registry.design_pair(method, family=servo_family)
    text = str(info.value)
    assert text.startswith(f"{method} C1: ") and "'P1', 'P2', 'P3'" in text
    assert "nom / k1=" in text                      # the member the spec names
    assert time.perf_counter() - t0 < 5             # refused before designing


@pytest.mark.parametrize("method", ["mu", "tuned", "polished"])
def test_methods_of_the_benchmark_model_only_say_so(method, servo_family):
    with pytest.raises(DesignError, match=f"^{method}: .*for a plant of your own use one of "
                                          "hinf, loopshape, qft, sliding, lmi"):
        registry.design_pair(method, family=servo_family)


def test_a_design_failing_its_own_verification_is_not_returned(servo_family):
    """Sliding mode with the arm's weights on the servo's middle member: its C1
    (promised, on a family of one's own, every member) leaves a member unstable, the
    one the error names, which the closed-loop poles of python-control confirm;
    design_pair raises."""
    import re

    import numpy as np

    specs = {k: _on(s, "P2") for k, s in registry.get("sliding").defaults().items()}
    with pytest.raises(DesignError, match="sliding C1: the design fails its own verification "
                                          r"\(.*FAIL closed-loop spectral radius on P[13]") as e:
        registry.design_pair("sliding", specs, family=servo_family)
    named = re.search(r"spectral radius on (P\d)", str(e.value))[1]
    res = registry.design_pair("sliding", specs, family=servo_family, verify=False)["C1"]
    c = res.controller
    K = control.ss(c.A, c.B, c.C, c.D, c.dt)
    G = servo_family[named].discrete[0, 0]
    assert np.abs(control.poles(control.feedback(K * G, 1))).max() > 1


def test_a_method_failing_on_the_family_is_a_design_error(servo_family):
    specs = {k: _on(s, "P2") for k, s in registry.get("hinf").defaults().items()}
    with pytest.raises(DesignError, match="hinf C1: the method failed on this family .*give "
                                          "a spec for your plant"):
        registry.design_pair("hinf", specs, family=servo_family)


def test_cli_design_failing_verification_writes_nothing(capsys, tmp_path, monkeypatch):
    """The CLI's design: a failed verification is exit 2, one error line, no files."""
    from robustdesign.cli import main
    from robustdesign.design.result import Check, Verification

    real = registry.design_pair

    def quick(*a, **k):
        out = real(*a, **k)
        bad = dataclasses.replace(out["C2"])
        object.__setattr__(bad, "verify", lambda family: Verification(
            "sliding", (Check("closed-loop spectral radius on nom", 1.01, 1.0, False),)))
        return {"C1": out["C1"], "C2": bad}
    monkeypatch.setattr(registry, "design_pair", quick)
    rc = main(["design", "sliding", "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert rc == 2 and list(tmp_path.iterdir()) == []
    assert err[-1] == (f"robustdesign: error: design sliding: verify() fails for C2 (see the "
                       f"verification tables above); nothing written to {tmp_path}")


def test_a_spec_file_of_the_wrong_type_names_every_accepted_type(tmp_path):
    """``tuned`` takes two spec types (the benchmark's stages, a cost of one's own): a
    spec file with neither is refused with both named."""
    f = tmp_path / "spec.py"
    f.write_text("SPECS = {'C1': 3}\n")
    with pytest.raises(ValueError, match=r"SPECS\['C1'\] must be a TunedDesign or "
                                         r"FamilyTuning, got int"):
        registry.load_specs(registry.get("tuned"), f)


@pytest.mark.parametrize("name", registry.names())
def test_shipped_specs_are_the_data_files_beside_the_controllers(name):
    """``defaults()`` are the SPECS of ``designs/specs/<method>.py``, read as ``design --spec``
    reads a file, and each file names the record of how its numbers were found."""
    from robustdesign.design.shipped import spec_file

    path = spec_file(name)
    assert path.parent == ROOT / "designs" / "specs"
    read = registry.load_specs(registry.get(name), path)      # control systems: by repr
    assert {k: repr(v) for k, v in read.items()} == \
        {k: repr(v) for k, v in registry.get(name).defaults().items()}
    text = path.read_text()
    assert f"designs/controllers/{name}_{{C1,C2}}.json" in text and "(the record)" in text


def test_missing_spec_folder_is_named(monkeypatch, tmp_path):
    from robustdesign.design import shipped

    monkeypatch.setenv(shipped.SPECS_ENV, str(tmp_path))
    with pytest.raises(FileNotFoundError, match=r"hinf\.py: no such spec file.*designs/specs"):
        shipped.shipped_specs("hinf")
