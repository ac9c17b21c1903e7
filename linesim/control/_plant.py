"""The plant of one positioning action over one integration step: actuators, slip, friction
and the mechanics of the tables and the panel (5.1-5.4, 6.1; compiled helpers of
:mod:`._kernel`, whose docstring states the model).

Actuators: first-order lag ``T M_dot = M_cmd - M`` (Symbols chapter), integrated exactly
over a step (:func:`actuator_lag`).  Slip: the assumed C2 law of
:class:`~linesim.config.control.SlipParams` (:func:`slip_blend`, :func:`slip_rate_law`,
:func:`slip_step`).
Friction: the kinetic characteristic of :mod:`.friction` with stiction after Karnopp
(:func:`karnopp`).  Mechanics: (5.4a)-(5.4c) in x (:func:`longitudinal_step`) and y
(:func:`lateral_rigid_step`), or the optional lateral spring-damper
(:func:`lateral_compliant_step`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from linesim.control.friction import kinetic_friction


@njit(cache=True)
def actuator_lag(actual: float, command: float, alpha: float) -> float:
    """The actuator's output after one step of ``T M_dot = M_cmd - M`` with ``alpha = 1 -
    exp(-dt / T)`` (exact for a command held over the step)."""
    return actual + (command - actual) * alpha


@njit(cache=True)
def karnopp(v: float, f_ext: float, f_kin: float, f_cap: float, mass: float,
            dt: float) -> tuple[float, float]:
    """One semi-implicit step of a body with stiction; returns ``(v_new, acceleration)``.

    At rest (``v == 0``) the body sticks while ``|f_ext| <= f_cap`` and breaks away against
    the breakaway force otherwise; sliding, the kinetic friction ``f_kin`` (evaluated at
    ``v``) opposes and a zero crossing of the velocity ends in rest (unless there is no
    static friction, ``f_cap == 0``: purely viscous).
    """
    if v == 0.0:
        if abs(f_ext) <= f_cap:
            return 0.0, 0.0
        a = (f_ext - np.copysign(f_cap, f_ext)) / mass
        return a * dt, a
    a = (f_ext - f_kin) / mass
    vn = v + a * dt
    if vn * v < 0.0 and f_cap > 0.0:
        return 0.0, -v / dt
    return vn, a


#: A per-table bound ``noise_ratio sum_k |w_k|`` below which ``1 + noise_ratio noise`` is
#: positive whatever the phases (with a margin far above round-off); see
#: :func:`slip_rate_law`.
NOISE_POSITIVE = 1.0 - 1e-6


@njit(cache=True)
def slip_blend(a_t: float, v_t: float, blend: float) -> float:
    """The weight ``w = (1 + tanh(a_t v_t / blend)) / 2`` of the accelerating slip gain: 1
    accelerating, 0 braking (:class:`~linesim.config.control.SlipParams`); the same for
    every belt of one step.  ``a_t v_t = 0`` gives ``w = 1/2`` exactly (``tanh(±0) = ±0``)
    without evaluating tanh."""
    x = a_t * v_t / blend
    if x == 0.0:
        return 0.5
    return 0.5 * (1.0 + np.tanh(x))


@njit(cache=True)
def slip_rate_law(gain_accel: float, gain_brake: float, noise_weight, noise_omega,
                  noise_phase, w: float, load: float, noise_ratio: float,
                  noise_bound: float, t: float, a_t: float) -> float:
    """Commanded slip rate u [m/s] of one belt at ``t`` under the reference acceleration
    ``a_t`` with the blend ``w`` (:func:`slip_blend`; the assumed law of
    :class:`~linesim.config.control.SlipParams`).

    ``u = -c a_t load (1 + noise_ratio noise)``.  While ``a_t = 0`` (cruise, rest: half
    the steps of an action) u is a zero whose sign is that of ``-c a_t load`` as long as
    ``1 + noise_ratio noise > 0``, which ``noise_bound = noise_ratio sum |w_k| <
    NOISE_POSITIVE`` guarantees; the three sines are then not evaluated (the same value,
    bit for bit).
    """
    gain = gain_accel * w + gain_brake * (1.0 - w)
    if a_t == 0.0 and noise_bound < NOISE_POSITIVE:
        return -gain * a_t * load * 1.0
    noise = 0.0
    for k in range(3):
        noise += noise_weight[k] * np.sin(noise_omega[k] * t + noise_phase[k])
    return -gain * a_t * load * (1.0 + noise_ratio * noise)


@njit(cache=True)
def slip_step(s: float, sd: float, u: float, filter_time: float, cap: float,
              dt: float) -> tuple[float, float, float, float, float, float]:
    """One step of the slip state (5.3, :class:`~linesim.config.control.SlipParams`):
    ``T_f s_ddot = u - s_dot``, ``eps = cap tanh(s / cap)``.  Returns ``(s, s_dot,
    s_ddot, eps, eps_dot, eps_ddot)``."""
    sdd = (u - sd) / filter_time
    sd += sdd * dt
    s += sd * dt
    th = np.tanh(s / cap)
    sech2 = 1.0 - th * th
    eps = cap * th
    eps_d = sech2 * sd
    eps_dd = sech2 * sdd - 2.0 * th * sech2 * sd * sd / cap
    return s, sd, sdd, eps, eps_d, eps_dd


@njit(cache=True)
def longitudinal_step(q: float, vq: float, coupled: bool, torque_m: float, torque_o: float,
                      r: float, mp: float, jm: float, eps_d_m: float, eps_d_o: float,
                      eps_dd_m: float, eps_dd_o: float, tab_m, tab_o, v_stribeck: float,
                      mass: float, dt: float) -> tuple[float, float]:
    """The master belt's position and velocity ``(q, q_dot)`` after one step of (5.4a),
    (5.4b): the belt forces ``M_i / r`` against friction (stiction while at rest, the
    breakaway forces of the belts on the degree of freedom summed) and the slip
    accelerations; the other belt (``_o``) only while ``coupled``.  ``tab_m``, ``tab_o``
    are the belts' friction (:data:`._params.TABLE`)."""
    f_ext = torque_m / r - mp * eps_dd_m
    f_kin = kinetic_friction(vq, tab_m.breakaway, tab_m.coulomb, v_stribeck, tab_m.viscous)
    f_cap = tab_m.breakaway
    if coupled:
        f_ext += torque_o / r - jm * (eps_dd_m - eps_dd_o)
        vo = vq + eps_d_m - eps_d_o
        f_kin += kinetic_friction(vo, tab_o.breakaway, tab_o.coulomb, v_stribeck,
                                  tab_o.viscous)
        f_cap += tab_o.breakaway
    vq_new, _ = karnopp(vq, f_ext, f_kin, f_cap, mass, dt)
    q += 0.5 * (vq + vq_new) * dt
    return q, vq_new


@njit(cache=True)
def lateral_rigid_step(y: float, vy: float, force: float, n_slides: int, slide,
                       mass: float, dt: float) -> tuple[float, float]:
    """The slides' (and panel's) common lateral position and velocity after one step of
    (5.4c): ``force`` is the sum of the linear motors' forces, friction that of
    ``n_slides`` slides (``slide`` = its ``(F_s, F_c, v_s, d)``)."""
    fy_kin = n_slides * kinetic_friction(vy, slide[0], slide[1], slide[2], slide[3])
    vy_new, _ = karnopp(vy, force, fy_kin, n_slides * slide[0], mass, dt)
    return y + 0.5 * (vy + vy_new) * dt, vy_new


@njit(cache=True)
def lateral_compliant_step(y: float, vy: float, y_p: float, vy_p: float, force: float,
                           stiffness: float, damping: float, slide, slide_mass: float,
                           dt: float) -> tuple[float, float, float]:
    """One slide on the lateral spring-damper to the panel
    (:class:`~linesim.config.control.LateralCoupling`): returns its ``(y, y_dot)`` after
    one step and the spring force on the panel."""
    fs = stiffness * (y - y_p) + damping * (vy - vy_p)
    fk = kinetic_friction(vy, slide[0], slide[1], slide[2], slide[3])
    vn, _ = karnopp(vy, force - fs, fk, slide[0], slide_mass, dt)
    return y + 0.5 * (vy + vn) * dt, vn, fs
