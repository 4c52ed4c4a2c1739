"""What a result was computed with: library versions, the BLAS kernel, the CPU.

Numbers from this package agree bit for bit between two runs on one machine
with one set of libraries.  Across machines they agree only to a tolerance:
OpenBLAS picks its kernels by the CPU's vector units (``Haswell`` on AVX2,
``SkylakeX`` on AVX-512, ``Zen``, ``Neoverse``...), and a kernel sums in its
own order.  :func:`describe` records what decides those last digits, so that
a figure in ``make bench`` or in the report says where it was measured.

Examples
--------
>>> env = describe()
>>> sorted(env) == ["blas", "cpu", "packages", "platform", "python"]
True
>>> "numpy" in env["packages"]
True
"""
from __future__ import annotations

import os
import platform
from importlib import metadata

__all__ = ["PACKAGES", "CPU_FLAGS", "describe", "summary"]

#: The distributions whose versions are recorded: the numerical stack the
#: results depend on, in the order they are printed.
PACKAGES = ("robustdesign", "numpy", "scipy", "control", "slycot", "numba", "llvmlite",
            "cvxpy", "clarabel", "cma", "matplotlib", "threadpoolctl")

#: The CPU flags that select BLAS kernels and numba's vector code (x86-64 and
#: aarch64 names, as ``/proc/cpuinfo`` spells them); the others are not shown.
CPU_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl",
             "avx512_bf16", "amx_tile", "asimd", "sve", "sve2")


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def _cpuinfo() -> dict:
    """The CPU's model name and the kernel-selecting flags (Linux; ``unknown`` elsewhere)."""
    model, flags = platform.processor() or "unknown", set()
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                key = key.strip().lower()
                if key in ("model name", "cpu model") and model in ("unknown", "", "x86_64"):
                    model = value.strip()
                elif key in ("flags", "features"):
                    flags.update(value.split())
                    break
    except OSError:
        pass
    return {"model": model, "cores": os.cpu_count(),
            "flags": [f for f in CPU_FLAGS if f in flags]}


def _blas() -> list[dict]:
    """Every BLAS/LAPACK/OpenMP library loaded after numpy and scipy.linalg (threadpoolctl),
    in the order of their files (not of their loading, which varies from run to run)."""
    import numpy  # noqa: F401  (their BLAS must be loaded before threadpoolctl looks)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info

    keys = ("internal_api", "version", "architecture", "threading_layer", "num_threads",
            "filepath")
    found = [{k: info.get(k) for k in keys if k in info} for info in threadpool_info()]
    return sorted(found, key=lambda d: (str(d.get("filepath")), str(d.get("internal_api"))))


def describe() -> dict:
    """The environment of this process as a plain, JSON-ready dict.

    Returns
    -------
    dict
        ``python`` (version), ``platform`` (OS and machine), ``cpu`` (model,
        cores, the flags of :data:`CPU_FLAGS` present), ``blas`` (one entry per
        loaded library, with threadpoolctl's ``architecture``: the kernel in
        use) and ``packages`` (name -> version for :data:`PACKAGES`).
    """
    return {"python": platform.python_version(),
            "platform": f"{platform.system()} {platform.release()} {platform.machine()}",
            "cpu": _cpuinfo(), "blas": _blas(),
            "packages": {name: _version(name) for name in PACKAGES}}


def summary(env: dict | None = None) -> str:
    """:func:`describe` as three lines of text (packages; BLAS; CPU).

    Examples
    --------
    >>> text = summary()
    >>> text.splitlines()[0].startswith("Python ")
    True
    >>> len(text.splitlines())
    3
    """
    env = describe() if env is None else env
    pkgs = ", ".join(f"{k} {v}" for k, v in env["packages"].items() if v != "not installed")
    blas = "; ".join(f"{b.get('internal_api', '?')} {b.get('version', '?')} kernel "
                     f"{b.get('architecture', '?')}, {b.get('num_threads', '?')} threads"
                     for b in env["blas"]) or "none loaded"
    cpu = env["cpu"]
    return (f"Python {env['python']} on {env['platform']}: {pkgs}\n"
            f"BLAS: {blas}\n"
            f"CPU: {cpu['model']}, {cpu['cores']} cores, flags {' '.join(cpu['flags']) or '-'}")


if __name__ == "__main__":
    print(summary())
