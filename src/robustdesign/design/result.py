"""The common result of every design method.

Each method's entry point returns a :class:`DesignResult` (or a subclass with
the method's own fields): the discrete controller, the figures the method
promises (a gamma, an epsilon, a certificate, ...) and a table of them.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..controller import DiscreteController

__all__ = ["DesignResult"]


@dataclass(frozen=True, eq=False)
class DesignResult:
    """A designed controller with what was computed on the way.

    Attributes
    ----------
    method : str
        The design method ("hinf", "loopshape", "qft", "sliding", "lmi", "tune").
    controller : DiscreteController
        The discrete controller at the benchmark's sample time.
    info : dict
        Scalar figures of the design (name -> value), printed by :meth:`table`.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> r = DesignResult("example", reference_pid(), {"gamma": 1.25})
    >>> print(r.table().splitlines()[0])
    example design: reference PID (order 2)
    """

    method: str
    controller: DiscreteController
    info: dict[str, Any] = field(default_factory=dict)

    def table(self) -> str:
        """The design's figures, one per line."""
        lines = [f"{self.method} design: {self.controller.name} (order {self.controller.order})"]
        width = max((len(k) for k in self.info), default=0)
        for k, v in self.info.items():
            text = f"{v:.6g}" if isinstance(v, float) else str(v)
            lines.append(f"  {k:<{width}}  {text}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def save(self, path) -> None:
        """Write the controller to ``path`` (JSON or .mat)."""
        self.controller.save(path)
