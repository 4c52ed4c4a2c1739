"""Discrete SISO controllers: construction, validation, JSON and MATLAB files.

Sign convention of the benchmark: ``u = C(z) e`` with ``e = -y`` (the
controller sees the negated, delayed measurement).  A controller is stored as
a state-space realization ``x+ = A x + B e``, ``u = C x + D e`` at the
benchmark's sample time.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["ControllerError", "DiscreteController", "NonlinearController",
           "reference_pid", "load_controller"]


class ControllerError(ValueError):
    """A controller (or controller file) is not a valid SISO discrete controller."""


@runtime_checkable
class NonlinearController(Protocol):
    """Any controller object: the simulator calls ``reset()`` then ``step(e)``.

    ``step`` receives the error sample ``e_k`` and returns the (unsaturated)
    torque ``u_k``; the benchmark's saturation is applied after it.
    """

    def reset(self) -> None: ...

    def step(self, e: float) -> float: ...


def _matrix(value: Any, name: str, where: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ControllerError(f"{where}: {name} is not a numeric matrix") from None
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ControllerError(f"{where}: {name} must be a 2-D matrix, got {arr.ndim}-D")
    if not np.all(np.isfinite(arr)):
        raise ControllerError(f"{where}: {name} has NaN or infinite entries")
    return arr


def _vector(value: Any, name: str, where: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ControllerError(f"{where}: {name} is not a list of numbers") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ControllerError(f"{where}: {name} must be a non-empty list of numbers "
                              "(SISO: one polynomial)")
    if not np.all(np.isfinite(arr)):
        raise ControllerError(f"{where}: {name} has NaN or infinite coefficients")
    return arr


@dataclass(frozen=True, eq=False)
class DiscreteController:
    """A linear SISO discrete-time controller in state-space form.

    Parameters
    ----------
    A, B, C, D : array_like
        ``x+ = A x + B e``, ``u = C x + D e``; shapes (n, n), (n, 1), (1, n), (1, 1).
    dt : float
        Sample time in s; must equal the benchmark's ``h`` (checked by
        :meth:`check_sample_time` where it matters).
    name : str
        A label for tables and plots.

    Examples
    --------
    >>> c = DiscreteController.from_tf([2.0, -1.0], [1.0, -0.5], dt=0.0005, name="lead")
    >>> c.order, round(c.dc_gain(), 6)
    (1, 2.0)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    name: str = "controller"

    def __post_init__(self):
        where = f"controller {self.name!r}"
        A, B, C, D = (_matrix(getattr(self, k), k, where) for k in "ABCD")
        n = A.shape[0]
        if A.shape[0] != A.shape[1]:
            raise ControllerError(f"{where}: A must be square, got shape {A.shape}")
        if n == 0:
            B, C = B.reshape(0, B.shape[1] if B.size else 1), C.reshape(C.shape[0] if C.size else 1, 0)
        if B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
            raise ControllerError(
                f"{where}: shapes do not match: A {A.shape}, B {B.shape}, C {C.shape}, "
                f"D {D.shape} (want (n,n), (n,1), (1,n), (1,1))")
        if B.shape[1] != 1 or C.shape[0] != 1:
            raise ControllerError(
                f"{where}: a SISO controller is needed, got {B.shape[1]} input(s) and "
                f"{C.shape[0]} output(s)")
        if not (isinstance(self.dt, (int, float)) and math.isfinite(self.dt) and self.dt > 0):
            raise ControllerError(f"{where}: dt must be a positive sample time, got {self.dt!r}")
        for k, v in zip("ABCD", (A, B, C, D)):
            v.setflags(write=False)
            object.__setattr__(self, k, v)
        object.__setattr__(self, "dt", float(self.dt))

    # -- constructors --------------------------------------------------------
    @classmethod
    def from_tf(cls, num, den, dt: float, name: str = "controller") -> "DiscreteController":
        """Build from ``C(z) = num(z) / den(z)``, coefficients in descending powers of z.

        Raises
        ------
        ControllerError
            For an improper transfer function (numerator degree above the
            denominator's), a leading zero denominator coefficient, or
            non-finite coefficients.
        """
        where = f"controller {name!r}"
        num, den = _vector(num, "num", where), _vector(den, "den", where)
        if den[0] == 0.0:
            raise ControllerError(f"{where}: the leading denominator coefficient is zero; "
                                  "give den in descending powers of z starting with a "
                                  "non-zero coefficient")
        num = np.trim_zeros(num, "f")
        if num.size == 0:
            num = np.zeros(1)
        if num.size > den.size:
            raise ControllerError(f"{where}: improper transfer function (numerator degree "
                                  f"{num.size - 1} > denominator degree {den.size - 1}); "
                                  "a causal controller needs deg num <= deg den")
        A, B, C, D = _tf_to_ss(num / den[0], den / den[0])
        return cls(A, B, C, D, dt, name)

    @classmethod
    def from_ss(cls, A, B, C, D, dt: float, name: str = "controller") -> "DiscreteController":
        """Build from state-space matrices."""
        return cls(A, B, C, D, dt, name)

    @classmethod
    def from_control(cls, sys, name: str | None = None) -> "DiscreteController":
        """Build from a python-control ``StateSpace`` or ``TransferFunction`` with dt > 0."""
        import control

        label = name or getattr(sys, "name", None) or "controller"
        if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
            raise ControllerError(f"controller {label!r}: expected a python-control "
                                  f"StateSpace or TransferFunction, got {type(sys).__name__}")
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ControllerError(f"controller {label!r}: a SISO controller is needed, got "
                                  f"{sys.ninputs} input(s) and {sys.noutputs} output(s)")
        if sys.dt is None or sys.dt is True or not sys.dt:
            raise ControllerError(f"controller {label!r}: a discrete-time system with a "
                                  f"numeric dt is needed, got dt={sys.dt!r}")
        if isinstance(sys, control.TransferFunction):
            return cls.from_tf(sys.num[0][0], sys.den[0][0], sys.dt, label)
        return cls(sys.A, sys.B, sys.C, sys.D, sys.dt, label)

    # -- properties ----------------------------------------------------------
    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of A."""
        return np.linalg.eigvals(self.A) if self.order else np.zeros(0, complex)

    def freqresp(self, omega) -> np.ndarray:
        """Complex response ``C(e^{j omega dt})`` at angular frequencies ``omega`` (rad/s)."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.dt)
        n = self.order
        out = np.empty(z.shape, dtype=complex)
        for i, zi in np.ndenumerate(z):
            x = np.linalg.solve(zi * np.eye(n) - self.A, self.B) if n else np.zeros((0, 1))
            out[i] = (self.C @ x + self.D)[0, 0]
        return out

    def dc_gain(self) -> float:
        """Gain at z = 1 (``inf`` with an integrator)."""
        n = self.order
        M = np.eye(n) - self.A
        if n and abs(np.linalg.det(M)) < 1e-14 * max(1.0, np.abs(M).max() ** n):
            return math.inf
        x = np.linalg.solve(M, self.B) if n else np.zeros((0, 1))
        return float((self.C @ x + self.D)[0, 0])

    def to_control(self):
        """The python-control ``StateSpace`` (a copy).

        python-control forbids "." in system names, so its name has "_" for ".".
        """
        import control

        return control.ss(np.array(self.A), np.array(self.B), np.array(self.C),
                          np.array(self.D), self.dt, name=self.name.replace(".", "_"))

    def check_sample_time(self, h: float) -> None:
        """Raise :class:`ControllerError` unless ``dt`` equals ``h``."""
        if abs(self.dt - h) > 1e-12 * h:
            raise ControllerError(f"controller {self.name!r}: wrong sample time dt = "
                                  f"{self.dt:g} s; the benchmark samples at h = {h:g} s")

    def with_name(self, name: str) -> "DiscreteController":
        """The same controller under another name."""
        return DiscreteController(self.A, self.B, self.C, self.D, self.dt, name)

    def __repr__(self) -> str:
        return f"DiscreteController({self.name!r}, order={self.order}, dt={self.dt:g})"

    # -- files ---------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready dictionary (state-space form)."""
        return {"name": self.name, "dt": self.dt, "A": self.A.tolist(), "B": self.B.tolist(),
                "C": self.C.tolist(), "D": self.D.tolist()}

    def save(self, path: str | Path) -> None:
        """Write JSON (``.json``) or MATLAB (``.mat``: A, B, C, D, Ts)."""
        path = Path(path)
        if path.suffix == ".mat":
            import scipy.io

            scipy.io.savemat(path, {"A": np.atleast_2d(self.A), "B": self.B, "C": self.C,
                                    "D": self.D, "Ts": self.dt, "name": self.name})
        else:
            path.write_text(json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def from_dict(cls, data: Any, where: str = "controller") -> "DiscreteController":
        """Build from the JSON forms ``{dt, A, B, C, D}`` or ``{dt, num, den}``."""
        if not isinstance(data, dict):
            raise ControllerError(f"{where}: expected a JSON object, got {type(data).__name__}")
        name = data.get("name", Path(where).stem if where != "controller" else "controller")
        if not isinstance(name, str):
            raise ControllerError(f"{where}: 'name' must be a string")
        if "dt" not in data:
            raise ControllerError(f"{where}: missing 'dt' (the sample time, 0.0005)")
        dt = data["dt"]
        if isinstance(dt, bool) or not isinstance(dt, (int, float)):
            raise ControllerError(f"{where}: 'dt' must be a number, got {dt!r}")
        has_ss = all(k in data for k in "ABCD")
        has_tf = "num" in data and "den" in data
        if has_ss == has_tf:
            raise ControllerError(f"{where}: give either A, B, C, D or num, den (and dt)"
                                  + (" , not both" if has_ss else ""))
        try:
            if has_tf:
                return cls.from_tf(data["num"], data["den"], dt, name)
            return cls(data["A"], data["B"], data["C"], data["D"], dt, name)
        except ControllerError as exc:
            raise ControllerError(f"{where}: {exc}") from None


def load_controller(path: str | Path) -> DiscreteController:
    """Read a controller from JSON (``.json``) or MATLAB (``.mat``) file.

    Raises
    ------
    ControllerError
        Naming the file and the problem (malformed JSON, NaN, shapes, ...).
    """
    path = Path(path)
    if not path.is_file():
        raise ControllerError(f"{path}: no such controller file")
    if path.suffix == ".mat":
        import scipy.io

        try:
            data = scipy.io.loadmat(path)
        except Exception as exc:  # scipy raises several types for bad files
            raise ControllerError(f"{path}: not a readable MATLAB file ({exc})") from None
        missing = [k for k in ("A", "B", "C", "D", "Ts") if k not in data]
        if missing:
            raise ControllerError(f"{path}: missing variable(s) {', '.join(missing)}")
        name = str(data["name"][0]) if "name" in data and data["name"].size else path.stem
        try:
            return DiscreteController(data["A"], data["B"], data["C"], data["D"],
                                      float(np.squeeze(data["Ts"])), name)
        except ControllerError as exc:
            raise ControllerError(f"{path}: {exc}") from None
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ControllerError(f"{path}: malformed JSON ({exc})") from None
    return DiscreteController.from_dict(data, str(path))


def reference_pid(bench=None) -> DiscreteController:
    """The benchmark's reference PID (Tustin form of the definition).

    Examples
    --------
    >>> pid = reference_pid()
    >>> pid.name, pid.order
    ('reference PID', 2)
    """
    if bench is None:
        from .benchmark import load_benchmark

        bench = load_benchmark()
    ref = bench.reference_controller
    return DiscreteController.from_tf(ref.num_z, ref.den_z, bench.control.h, "reference PID")


def _tf_to_ss(num: np.ndarray, den: np.ndarray):
    """Controllable canonical form of a proper ``num/den`` with monic ``den``."""
    n = den.size - 1
    num = np.concatenate([np.zeros(den.size - num.size), num])
    d = num[0]
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[d]])
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = (num[1:] - d * den[1:]).reshape(1, n)
    return A, B, C, np.array([[d]])
