"""H-infinity mixed-sensitivity design on the disturbance-to-tool problem.

The generalized plant (one family member, its sampled model)::

       d --[Wd]--+                      v --[Wv]--+
                 |                                |
    u0 --[WI]--+-(+)-> u_p --> +-------------------v--+ --- z (tool, mm) --[Wp]--> e_z
               |               |  plant (u_p, v) ->   |
               +--[Wu]--> e_u  |  (y delayed, z)      | --- y --(+)--> y_m
                               +----------------------+       ^
                                                    n --[Wn]--+
    exogenous (d, v, n), errors (e_z, e_u), measurement y_m, control u0;
    u0 = K0 y_m, and the benchmark's controller is C = -WI K0 (u = C e, e = -y)

``d`` is the motor torque disturbance (the benchmark's w), ``v`` the tool
torque, ``n`` the measurement noise; ``Wp`` weighs the tool position (what the
cost measures), ``Wu`` the torque (it bounds the controller's gain from the
noise, i.e. TNOISE); ``WI = (s + wi)/s`` puts the integral action the 10 Nm
step needs into the controller by construction (a weight on S cannot hold a
pole at s = 0: the problem's rank conditions fail on the imaginary axis,
Skogestad & Postlethwaite, *Multivariable Feedback Control*, 2nd ed. 2005,
section 9.3.3), and ``Wv`` is a high-pass, because no controller acting on the
motor can undo the tool's static deflection under a constant ``v``.

The synthesis is the standard two-Riccati H-infinity solution (Glover & Doyle
1988; Doyle, Glover, Khargonekar & Francis 1989; S&P 2005 eq. 9.46-9.52) via
SLICOT SB10AD (python-control's ``hinfsyn`` calls the same routine; it is
called here directly to bisect on gamma from a finite start).  The result
bounds ``||F_l(P, K0)||_oo <= gamma`` (checked on a grid by the tests).

Discrete or continuous?  Sampled, through the bilinear transform.  The plant
is the ZOH model with the one-sample measurement delay as a state
(``FamilyMember.discrete``), mapped exactly to the w-plane by
``w = (2/h)(z - 1)/(z + 1)``; the weights are written in the w-plane; the
controller comes back by the inverse map (``convert.c2d``, Tustin).  The
bilinear map carries the unit circle onto the imaginary axis, so the
sampled loop's weighted H-infinity norm *is* gamma: the delay and the hold
are modelled exactly, with none of the phase error of a Pade approximation
of the 0.75 ms (hold + delay) lag, which at the 5 Nm noise budget's
bandwidth (a few hundred rad/s) is not small.  Weight frequencies are
warped ones, ``(2/h) tan(omega h / 2)``, within 1 % of ``omega`` below
350 rad/s.

Spring uncertainty channels.  With ``stiffness_radius = dk`` (and
``arm_stiffness`` for k2, k3) the plant gets, per spring, an input ``k_i``
(a torque pair on the two inertias the spring joins) and an output
``e_ki = dk_i (q_{i-1} - q_i)``: closing ``k_i = delta_i e_ki`` changes the
spring by ``delta_i dk_i``, the standard LFT model of a real parameter
(Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, section 10.2; S&P
2005 section 7.7).  The channels enter the same H-infinity norm, so they
weigh the design toward controllers that keep the loop well-behaved as the
modes move; with gamma > 1 they are a robustness weight rather than a
small-gain certificate (the family check is done by the evaluator).  Their
inputs pass the high-pass ``Wk``: a static change of stiffness moves the tool
under a constant load, which no motor-side controller can undo.

Prescribed degree of stability.  The mixed-sensitivity controller tends to
cancel the plant's lightly damped poles and zeros (the arm's modes); when the
gear slope moves them the loop turns unstable.  With ``shift = sigma`` the
problem is solved for ``P(s - sigma)`` and the controller shifted back, so
every closed-loop pole of the design model has ``Re < -sigma`` (Anderson &
Moore, *Optimal Control: Linear Quadratic Methods*, 1990, section 3.5) and
the modes are damped, not cancelled.  gamma is then the bound of the shifted
problem; the weighted norm of the unshifted loop (reported beside it) is
lower, because the shifted loop is the unshifted one seen along Re s = sigma.

===============  =========================================================================
``synthesis``    any plant: :func:`w_plane`, :func:`hinfsyn` (SB10AD, gamma bisection),
                 :func:`closed_loop`, :class:`HinfError`
``mixsyn``       one member of a family: :class:`MixedSensitivitySpec`,
                 :func:`generalized_plant`, :func:`hinf_mixsyn` -> :class:`HinfResult`
``method``       the registered method ``hinf`` (:class:`HinfDesign`, :func:`design_hinf`,
                 the box rounds, the shipped designs' weights)
===============  =========================================================================
"""
from .method import (METHOD, WEIGHT_PARAMETERS, BoxRound, HinfDesign, design_hinf,
                     weights_from)
from .mixsyn import (HinfResult, MixedSensitivitySpec, checked_weights, generalized_plant,
                     hinf_mixsyn, weight_blocks)
from .synthesis import HinfError, closed_loop, hinfsyn, shift_poles, sigma_max, w_plane

__all__ = ["HinfError", "MixedSensitivitySpec", "HinfResult", "hinf_mixsyn",
           "generalized_plant", "hinfsyn", "closed_loop", "w_plane", "shift_poles", "sigma_max",
           "HinfDesign", "BoxRound", "design_hinf", "WEIGHT_PARAMETERS", "weights_from",
           "checked_weights", "weight_blocks", "METHOD"]


def __getattr__(name):
    if name == "BOX_PARAMS":            # deprecated alias (hinf.method.__getattr__)
        from . import method

        return method.BOX_PARAMS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
