"""The user's own plant as a family member: python-control models or plain matrices.

A SISO plant ``u -> y`` given as

* a python-control ``StateSpace`` or ``TransferFunction``, continuous (sampled
  here by a zero-order hold at the controller's sample time ``h``) or
  discrete (its ``dt`` must be ``h``; used as given), or
* plain matrices ``(A, B, C, D)`` of a continuous model, or a
  :class:`robustdesign.plant.LinearPlant`,

becomes a :class:`~robustdesign.analysis.family.FamilyMember` with ``delay``
samples of measurement delay, the structure the benchmark's members have
(module docstring of :mod:`robustdesign.analysis.family`): inputs ``(u, w,
v)`` with ``w`` a disturbance at the plant input (the ``u`` column again) and
``v`` none (a zero column), outputs ``(y, z)`` with ``z = y``.  So every layer
that takes a member or a family (margins, designs, verification) takes it.

A discrete model keeps its own sampled matrices; its continuous companion
(for the frequency grid's resonances and for ``poles()``) is the exact ZOH
inverse, ``[[Ac, Bc], [0, 0]] = logm([[Ad, Bd], [0, I]]) / h`` (Franklin,
Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed., sec. 4.3.3;
:func:`robustdesign.analysis.convert.d2c`), which exists when ``Ad`` has no
eigenvalue on the closed negative real axis.
"""
from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from .._tolerances import REAL_AXIS_TOL
from ..plant import LinearPlant
from ..sampled import delay_line, zoh
from .family import INPUTS, OUTPUTS, FamilyMember, PlantFamily, StateSpaceModel

__all__ = ["PlantError", "plant_member", "as_family", "PLANT_HELP"]

#: A discrete plant samples at the controller's dt when they agree to this (relative).
DT_RTOL = 1e-9

#: What to pass, named in every refusal.
PLANT_HELP = ("pass a PlantFamily, a FamilyMember, a SISO python-control StateSpace or "
              "TransferFunction (u -> y; continuous, or discrete at the controller's dt), "
              "a tuple (A, B, C, D) of a continuous model, or a list of these")


class PlantError(ValueError):
    """A plant the analysis cannot take, with what to pass instead."""


def _is_lti(obj) -> bool:
    try:
        import control
    except ImportError:  # pragma: no cover - python-control is a dependency
        return False
    return isinstance(obj, control.LTI)


def siso_matrices(obj):
    """``(A, B, C, D, dt)`` of a SISO model (``dt`` None when continuous)."""
    if isinstance(obj, LinearPlant):
        return (np.asarray(obj.A, float), np.asarray(obj.B, float)[:, :1],
                np.asarray(obj.C, float), np.zeros((1, 1)), None)
    if _is_lti(obj):
        import control

        if (obj.ninputs, obj.noutputs) != (1, 1):
            raise PlantError(f"the plant has {obj.ninputs} input(s) and {obj.noutputs} "
                             "output(s); the loop needs the SISO model from the control "
                             "input u to the measurement y: pass e.g. P[0, 0]")
        ss = control.ss(obj)
        dt = None if control.isctime(ss, strict=True) else ss.dt
        return (np.asarray(ss.A, float), np.asarray(ss.B, float), np.asarray(ss.C, float),
                np.asarray(ss.D, float), dt)
    if isinstance(obj, (tuple, list)) and len(obj) == 4:
        try:
            A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in obj)
        except (TypeError, ValueError):
            raise PlantError(f"(A, B, C, D) must be real matrices; {PLANT_HELP}") from None
        n = A.shape[0]
        if A.shape != (n, n) or B.shape != (n, 1) or C.shape != (1, n) or D.shape != (1, 1):
            raise PlantError(f"(A, B, C, D) must be n x n, n x 1, 1 x n and 1 x 1 (a SISO "
                             f"model); got {A.shape}, {B.shape}, {C.shape}, {D.shape}")
        return A, B, C, D, None
    raise PlantError(f"cannot use a {type(obj).__name__} as a plant; {PLANT_HELP}")


def _continuous_of(Ad: np.ndarray, Bd: np.ndarray, C: np.ndarray, h: float):
    """The ZOH inverse ``(Ac, Bc)`` of a sampled pair (module docstring; :func:`d2c`)."""
    from ..controller import DiscreteController
    from .convert import d2c

    ev = np.linalg.eigvals(Ad)
    if np.any((np.abs(ev.imag) < REAL_AXIS_TOL) & (ev.real <= 0)):
        raise PlantError("the discrete plant has a pole on the negative real axis or at 0, "
                         "so no continuous model samples to it; pass the continuous model "
                         "instead (it is sampled by ZOH at the controller's dt)")
    cont = d2c(DiscreteController(Ad, Bd, C, np.zeros((1, 1)), h, "plant"), "zoh")
    return np.asarray(cont.A, float), np.asarray(cont.B, float)


def plant_member(model, h: float, delay: int = 0, name: str = "P") -> FamilyMember:
    """A SISO plant as a :class:`FamilyMember` sampled at ``h`` (module docstring).

    Parameters
    ----------
    model : control.StateSpace, control.TransferFunction, LinearPlant or (A, B, C, D)
        The plant from the control input to the measurement.
    h : float
        The controller's sample time (s).
    delay : int
        Measurement delay in samples, added to the sampled model.
    name : str
        The member's name.

    Returns
    -------
    FamilyMember

    Raises
    ------
    PlantError
        Naming what to pass instead (MIMO models, a discrete model at another
        sample time, direct feedthrough, an unknown object).

    Examples
    --------
    A double integrator ``1 / s^2`` sampled by ZOH at 0.1 s: ``h^2 (z + 1) /
    (2 (z - 1)^2)`` (Franklin, Powell & Workman, Table 4.1):

    >>> import control
    >>> m = plant_member(control.tf([1], [1, 0, 0]), 0.1)
    >>> g = m.freqresp([1.0])[0]
    >>> z = np.exp(0.1j)
    >>> bool(abs(g - 0.01 * (z + 1) / (2 * (z - 1) ** 2)) < 1e-9)
    True
    """
    if not (isinstance(delay, (int, np.integer)) and not isinstance(delay, bool)
            and delay >= 0):
        raise PlantError(f"delay must be a whole number of samples >= 0, got {delay!r}")
    if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
        raise PlantError(f"sample time h must be positive, got {h!r}")
    A, B, C, D, dt = siso_matrices(model)
    if np.any(D != 0):
        raise PlantError("the plant has direct feedthrough (D != 0); the sampled loop needs "
                         "a strictly proper plant u -> y: pass the model without D (or with "
                         "a fast pole in place of the feedthrough)")
    if dt is None:
        Ad, Bd = zoh(A, B, h)
        Ac, Bc = A, B
    else:
        if dt is not True and abs(dt - h) > DT_RTOL * h:
            raise PlantError(f"the discrete plant samples at dt = {dt:g} s, the controller "
                             f"at {h:g} s: pass the continuous model (sampled here by ZOH) "
                             f"or one sampled at {h:g} s")
        Ad, Bd = A, B
        Ac, Bc = _continuous_of(Ad, Bd, C, h)
    return _member(name, Ac, Bc, C, Ad, Bd, h, int(delay))


def _member(name, Ac, Bc, C, Ad, Bd, h, delay) -> FamilyMember:
    """The member's continuous and sampled models, inputs (u, w, v), outputs (y, z)."""
    n = Ac.shape[0]
    B3 = np.hstack([Bc, Bc, np.zeros((n, 1))])
    plant = LinearPlant(name, math.nan, Ac, B3, C, C.copy())
    Ad_, c = delay_line(Ad, C, delay)
    Bd_ = np.zeros((Ad_.shape[0], 3))
    Bd_[:n, 0] = Bd_[:n, 1] = Bd[:, 0]
    Cd = np.zeros((2, Ad_.shape[0]))
    Cd[0], Cd[1, :n] = c[0], C[0]
    safe = name.replace(".", "_")
    cont = StateSpaceModel(Ac, B3, np.vstack([C, C]), np.zeros((2, 3)), None, safe)
    disc = StateSpaceModel(Ad_, Bd_, Cd, np.zeros((2, 3)), h, safe)
    return FamilyMember(name, name, "own", math.nan, 0, plant, float(h), delay, (cont, disc), 1)


def as_family(plant, h: float, delay: int | None = None) -> PlantFamily:
    """Anything :func:`plant_member` takes, a member, a family, or a list of them.

    ``delay`` (samples) applies to the models built here (default 0); members
    and families keep their own.

    Examples
    --------
    >>> import control
    >>> fam = as_family([control.tf([1], [1, 0]), control.tf([2], [1, 0])], 0.01, delay=1)
    >>> fam.names, fam[0].delay
    (['P1', 'P2'], 1)
    """
    if isinstance(plant, PlantFamily):
        return plant
    if isinstance(plant, FamilyMember):
        return PlantFamily([plant])
    d = 0 if delay is None else delay
    items: Iterable
    if isinstance(plant, list) or (isinstance(plant, tuple) and len(plant) != 4):
        items = plant
    else:
        return PlantFamily([plant_member(plant, h, d)])
    out = []
    for i, p in enumerate(items, start=1):
        out.append(p if isinstance(p, FamilyMember) else plant_member(p, h, d, f"P{i}"))
    if not out:
        raise PlantError(f"the list of plants is empty; {PLANT_HELP}")
    return PlantFamily(out)
