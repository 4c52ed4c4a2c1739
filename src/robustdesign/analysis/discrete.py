"""The sampled loop's models under their earlier name: :mod:`robustdesign.sampled`.

The evaluator's stability check and the analysis share them, so they live outside this
package (an evaluation then imports nothing of it); the names here stay for a release.
"""
from ..sampled import closed_loop_matrices, closed_loop_matrix, delay_line, spectral_radius, zoh

__all__ = ["zoh", "delay_line", "closed_loop_matrix", "closed_loop_matrices", "spectral_radius"]
