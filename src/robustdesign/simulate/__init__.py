"""Closed-loop simulation of the benchmark (fast kernel + the class around it)."""
from .sequence import Sequence, build_sequence
from .simulator import U_DIVERGED, Z_DIVERGED, Run, RunResult, Simulator

__all__ = ["Sequence", "build_sequence", "Run", "RunResult", "Simulator",
           "Z_DIVERGED", "U_DIVERGED"]
