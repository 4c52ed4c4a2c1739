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

from ._tolerances import DT_RTOL

__all__ = ["COEF_MAX", "DT_RTOL", "ControllerError", "DiscreteController", "NonlinearController", "printable",
           "reference_pid", "REFERENCE_NAME", "load_controller"]

#: The name :func:`reference_pid` gives the benchmark's reference controller.
REFERENCE_NAME = "reference PID"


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


#: Largest coefficient magnitude accepted: the closed loop multiplies the
#: controller's coefficients by the plant's and by the gain test's factor, and
#: 1e150 keeps every such product far from the float overflow at 1.8e308.
COEF_MAX = 1e150

# DT_RTOL (1e-12, from robustdesign._tolerances): the relative tolerance of
# DiscreteController.check_sample_time, shared by every sample-time comparison.

#: ``dc_gain``: ``I - A`` is singular (a pole at ``z = 1``, an integrator) when
#: ``|det(I - A)|`` is below this times ``max(1, max|I - A|^n)``.
DC_SINGULAR_RTOL = 1e-14

#: ``unstable_poles``: a pole is outside the unit circle when its modulus exceeds
#: 1 by more than this (an integrator's computed pole lies within about 1e-8 of 1).
UNIT_CIRCLE_RTOL = 1e-6


def _leaf(x: Any, name: str, where: str) -> float:
    """One matrix entry: an int or float (not a bool, not text), as a float."""
    if isinstance(x, (bool, np.bool_)):
        raise ControllerError(f"{where}: {name} has a boolean entry ({x!r}); "
                              "give numbers")
    if isinstance(x, (str, bytes)):
        raise ControllerError(f"{where}: {name} has a text entry ({str(x)[:20]!r}); "
                              "give numbers, not strings")
    if isinstance(x, (complex, np.complexfloating)):
        raise ControllerError(f"{where}: {name} has a complex entry; a controller has "
                              "real coefficients")
    if not isinstance(x, (int, float, np.integer, np.floating)):
        raise ControllerError(f"{where}: {name} is not a numeric matrix")
    try:
        return float(x)
    except OverflowError:
        raise ControllerError(f"{where}: {name} has an integer of {len(str(abs(int(x))))} "
                              f"digits, too large for a float") from None


def _nested(value: Any, name: str, where: str, depth: int) -> np.ndarray:
    """A number, a list of numbers or (``depth`` 2) a list of lists, as floats."""
    if not isinstance(value, (list, tuple)):
        return np.array(_leaf(value, name, where))
    if depth == 1:
        if any(isinstance(v, (list, tuple)) for v in value):
            raise ControllerError(f"{where}: {name} must be a list of numbers (SISO: one "
                                  "polynomial)")
        return np.array([_leaf(v, name, where) for v in value], dtype=float)
    rows = []
    for v in value:
        if isinstance(v, (list, tuple)):
            if any(isinstance(x, (list, tuple)) for x in v):
                raise ControllerError(f"{where}: {name} must be a 2-D matrix, nested deeper")
            rows.append([_leaf(x, name, where) for x in v])
        else:
            rows.append(_leaf(v, name, where))
    if all(isinstance(r, list) for r in rows):
        if len({len(r) for r in rows}) > 1:
            raise ControllerError(f"{where}: {name} is not a numeric matrix (rows of "
                                  "different lengths)")
        return np.array(rows, dtype=float).reshape(len(rows), len(rows[0]) if rows else 0)
    if any(isinstance(r, list) for r in rows):
        raise ControllerError(f"{where}: {name} is not a numeric matrix (numbers and rows mixed)")
    return np.array(rows, dtype=float)


def _numeric(value: Any, name: str, where: str, depth: int) -> np.ndarray:
    """The one set of rules for matrices from JSON, .mat and Python (module doc).

    Accepted: numbers (int, float; not bool, not text, not complex), lists of
    them up to ``depth`` levels, and real numeric numpy arrays; finite, with
    magnitudes at most :data:`COEF_MAX`.
    """
    if isinstance(value, np.ndarray):
        kind = value.dtype.kind
        if kind == "b":
            raise ControllerError(f"{where}: {name} is boolean; give numbers")
        if kind == "c":
            raise ControllerError(f"{where}: {name} has complex entries; a controller has "
                                  "real coefficients")
        if kind == "O" and value.size:
            arr = np.array([_leaf(x, name, where) for x in value.ravel()],
                           dtype=float).reshape(value.shape)
        elif kind == "O" or kind in "iuf":
            arr = value.astype(float)
        else:
            raise ControllerError(f"{where}: {name} is not numeric (got {value.dtype} data)")
        if arr.ndim > depth:
            raise ControllerError(f"{where}: {name} must be a {depth}-D array at most, "
                                  f"got {arr.ndim}-D")
    else:
        arr = _nested(value, name, where, depth)
    if not np.all(np.isfinite(arr)):
        raise ControllerError(f"{where}: {name} has NaN or infinite entries")
    if arr.size and np.abs(arr).max() > COEF_MAX:
        raise ControllerError(f"{where}: {name} has a coefficient of magnitude "
                              f"{np.abs(arr).max():.3g}, above the limit {COEF_MAX:g}")
    return arr


def _matrix(value: Any, name: str, where: str) -> np.ndarray:
    arr = _numeric(value, name, where, 2)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim == 1 and arr.size == 0:  # [] as written for a pure gain's A and B
        arr = arr.reshape(0, 0)
    if arr.ndim != 2:
        raise ControllerError(f"{where}: {name} must be a 2-D matrix, got {arr.ndim}-D")
    return arr


def _vector(value: Any, name: str, where: str) -> np.ndarray:
    arr = _numeric(value, name, where, 1)
    if arr.ndim != 1 or arr.size == 0:
        raise ControllerError(f"{where}: {name} must be a non-empty list of numbers "
                              "(SISO: one polynomial)")
    return arr


def _sample_time(value: Any, where: str, name: str = "dt") -> float:
    """A positive finite number (a one-element real array from .mat)."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            raise ControllerError(f"{where}: {name} must be one number, got an array of "
                                  f"shape {value.shape}")
        if value.dtype.kind not in "iuf":
            raise ControllerError(f"{where}: {name} must be a number, got {value.dtype} data")
        value = value.reshape(()).item()
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ControllerError(f"{where}: {name!r} must be a number, got {value!r}"[:200])
    try:
        dt = float(value)
    except OverflowError:
        dt = math.inf
    if not (math.isfinite(dt) and dt > 0):
        raise ControllerError(f"{where}: dt must be a positive sample time, got {value!r}")
    return dt


def printable(text: str, limit: int = 80) -> str:
    """``text`` safe for a terminal: control characters escaped, at most ``limit`` long.

    Newlines, tabs and ANSI escape sequences in a controller's name would
    otherwise reach the terminal raw.

    Examples
    --------
    >>> printable("evil\\n\\x1b[31mred")
    'evil\\\\n\\\\x1b[31mred'
    """
    out = "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in str(text))
    return out if len(out) <= limit else out[:limit - 3] + "..."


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
        if not isinstance(self.name, str):
            raise ControllerError(f"controller: the name must be text, got {self.name!r}"[:200])
        where = f"controller {printable(self.name)!r}"
        A, B, C, D = (_matrix(getattr(self, k), k, where) for k in "ABCD")
        n = A.shape[0]
        if A.shape[0] != A.shape[1]:
            raise ControllerError(f"{where}: A must be square, got shape {A.shape}")
        if n == 0:  # a pure gain: B and C may be written [] or [[]]
            if B.size == 0:
                B = B.reshape(0, 1 if B.shape[1] == 0 else B.shape[1])
            if C.size == 0:
                C = C.reshape(1 if C.shape[0] == 0 else C.shape[0], 0)
        if B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
            raise ControllerError(
                f"{where}: shapes do not match: A {A.shape}, B {B.shape}, C {C.shape}, "
                f"D {D.shape} (want (n,n), (n,1), (1,n), (1,1))")
        if B.shape[1] != 1 or C.shape[0] != 1:
            raise ControllerError(
                f"{where}: a SISO controller is needed, got {B.shape[1]} input(s) and "
                f"{C.shape[0]} output(s)")
        dt = _sample_time(self.dt, where)
        for k, v in zip("ABCD", (A, B, C, D)):
            v.setflags(write=False)
            object.__setattr__(self, k, v)
        object.__setattr__(self, "dt", dt)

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
        where = f"controller {printable(str(name))!r}"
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
        with np.errstate(over="ignore"):
            num, den = num / den[0], den / den[0]
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise ControllerError(f"{where}: the coefficients overflow when divided by the "
                                  "leading denominator coefficient")
        A, B, C, D = _tf_to_ss(num, den)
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

    def unstable_poles(self) -> np.ndarray:
        """The poles outside the unit circle (modulus above 1 + :data:`UNIT_CIRCLE_RTOL`).

        Integrators (poles at z = 1, which a realization puts within about
        1e-8 of it) are not among them.  A controller with such poles is
        open-loop unstable: its closed loop may be stable, but not with the
        loop open or the output saturated for long.

        Examples
        --------
        >>> DiscreteController.from_tf([1.0, 0.0], [1.0, -1.0], dt=1e-3).unstable_poles().size
        0
        >>> DiscreteController.from_tf([1.0, 0.0], [1.0, -1.5], dt=1e-3).unstable_poles()
        array([1.5+0.j])
        """
        p = self.poles().astype(complex)
        return p[np.abs(p) > 1.0 + UNIT_CIRCLE_RTOL]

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
        if n and abs(np.linalg.det(M)) < DC_SINGULAR_RTOL * max(1.0, np.abs(M).max() ** n):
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
        """Raise :class:`ControllerError` unless ``dt`` equals ``h`` to :data:`DT_RTOL`.

        The tolerance is relative, 1e-12: a sample time stored in single
        precision (0.0005 becomes 5.0000002e-4, off by 5e-8) is refused, with
        the digits that show the difference.

        Examples
        --------
        >>> c = DiscreteController.from_tf([1.0], [1.0], dt=float(np.float32(5e-4)))
        >>> try:
        ...     c.check_sample_time(5e-4)
        ... except ControllerError as exc:
        ...     print(exc)
        controller 'controller': wrong sample time dt = 0.000500000023748726 s; the benchmark samples at h = 0.0005 s (they must agree to a relative 1e-12; single precision? store dt as a double)
        """
        if abs(self.dt - h) > DT_RTOL * h:
            hint = ("; single precision? store dt as a double"
                    if float(np.float32(self.dt)) == self.dt else "")
            raise ControllerError(f"controller {printable(self.name)!r}: wrong sample time dt = "
                                  f"{self.dt:.15g} s; the benchmark samples at h = {h:.15g} s "
                                  f"(they must agree to a relative {DT_RTOL:g}{hint})")

    def with_name(self, name: str) -> "DiscreteController":
        """The same controller under another name."""
        return DiscreteController(self.A, self.B, self.C, self.D, self.dt, name)

    def __repr__(self) -> str:
        return (f"DiscreteController({printable(self.name)!r}, order={self.order}, "
                f"dt={self.dt:g})")

    # -- files ---------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready dictionary (state-space form)."""
        return {"name": self.name, "dt": self.dt, "A": self.A.tolist(), "B": self.B.tolist(),
                "C": self.C.tolist(), "D": self.D.tolist()}

    def save(self, path: str | Path) -> None:
        """Write JSON (``.json``) or MATLAB (``.mat``: A, B, C, D, Ts, name).

        Every file written loads back with :func:`load_controller` to the bit
        (a pure gain too: its A is 0 x 0).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> gain = DiscreteController.from_tf([120.0], [1.0], dt=0.0005, name="P")
        >>> for suffix in (".json", ".mat"):
        ...     gain.save(folder / f"P{suffix}")
        ...     back = load_controller(folder / f"P{suffix}")
        ...     print(back.order, back.D[0, 0], back.name)
        0 120.0 P
        0 120.0 P
        """
        path = Path(path)
        if path.suffix == ".mat":
            import scipy.io

            scipy.io.savemat(path, {"A": np.array(self.A).reshape(self.order, self.order),
                                    "B": self.B, "C": self.C, "D": self.D, "Ts": self.dt,
                                    "name": self.name})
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
        dt = _sample_time(data["dt"], where)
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
        name = path.stem
        if "name" in data:
            raw = data["name"]
            if raw.dtype.kind != "U" or raw.size > 1:
                raise ControllerError(f"{path}: 'name' must be text (a char array), got "
                                      f"{raw.dtype} data")
            name = str(raw[0]) if raw.size else path.stem
        Ts = _sample_time(data["Ts"], str(path), "Ts")
        try:
            return DiscreteController(data["A"], data["B"], data["C"], data["D"], Ts, name)
        except ControllerError as exc:
            raise ControllerError(f"{path}: {exc}") from None
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ControllerError(f"{path}: malformed JSON ({exc})") from None
    except RecursionError:
        raise ControllerError(f"{path}: malformed JSON (nested too deeply; a controller "
                              "file nests two levels)") from None
    except ValueError as exc:  # e.g. an integer literal over Python's digit limit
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
    return DiscreteController.from_tf(ref.num_z, ref.den_z, bench.control.h, REFERENCE_NAME)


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
