"""Friction characteristics of the belt drivetrains and the slides (6.1, Figure 6.1, 5.1).

The measured characteristic (default) is a Stribeck curve with stiction; the plain
viscous term of (5.1) is the option.  Everything here is in translational units at the
belt (force [N] = sprocket torque / r_r, velocity [m/s] = r_r * sprocket rate), which is
how the compiled loop uses it; :func:`belt_friction_torque` gives the sprocket torque of
Figure 6.1.

The stick logic itself (Karnopp: a body at rest stays at rest while the other forces do
not exceed the breakaway force) lives in the integration step of :mod:`._kernel`.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from linesim.config.control import ActuatorParams, BeltFriction, SlideFriction, TableParams


@njit(cache=True)
def kinetic_friction(v: float, f_break: float, f_coulomb: float, v_stribeck: float,
                     damping: float) -> float:
    """Friction force [N] opposing a sliding velocity ``v`` [m/s] (``v != 0``).

    ``sign(v) (F_c + (F_s - F_c) exp(-(v / v_s)^2)) + d v``: the Stribeck curve, equal
    to the breakaway force ``F_s`` as ``v -> 0`` and to ``F_c + d v`` at speed.
    """
    if v == 0.0:
        return 0.0
    av = abs(v)
    q = av / v_stribeck
    f = f_coulomb + (f_break - f_coulomb) * np.exp(-q * q)
    if v < 0.0:
        f = -f
    return f + damping * v


def belt_coefficients(
    friction: BeltFriction, table: TableParams, actuator: ActuatorParams, breakaway_ratio: float
) -> tuple[float, float, float, float]:
    """``(F_s, F_c, v_s, d)`` of one belt drivetrain in translational units [N, N, m/s, N s/m].

    ``"measured"``: ``F_s = breakaway_ratio M_n / r``, ``F_c = coulomb_ratio M_n / r`` and
    ``d`` such that ``M_f(v_ref) = ratio_at_reference M_n`` (6.1: 100 % at 1 m/s; the
    Stribeck term has decayed there).  ``"viscous"``: ``d = d_phi / r^2`` only ((5.1),
    ``M_f = d_phi phi_dot`` with ``phi_dot = v / r``).
    """
    r = table.belt_radius
    mn = actuator.nominal_torque
    if friction.model == "viscous":
        return 0.0, 0.0, friction.stribeck_velocity, friction.viscous / r**2
    f_s = breakaway_ratio * mn / r
    f_c = friction.coulomb_ratio * mn / r
    v_ref = friction.reference_velocity
    stribeck = (f_s - f_c) * np.exp(-((v_ref / friction.stribeck_velocity) ** 2))
    damping = max((friction.ratio_at_reference * mn / r - f_c - stribeck) / v_ref, 0.0)
    return f_s, f_c, friction.stribeck_velocity, damping


def slide_coefficients(friction: SlideFriction) -> tuple[float, float, float, float]:
    """``(F_s, F_c, v_s, d)`` of one slide [N, N, m/s, N s/m]; see :class:`SlideFriction`."""
    if friction.model == "viscous":
        return 0.0, 0.0, friction.stribeck_velocity, friction.viscous
    return (friction.breakaway_force, friction.coulomb_force, friction.stribeck_velocity,
            friction.viscous)


def belt_friction_torque(
    velocity: ArrayLike,
    friction: BeltFriction | None = None,
    table: TableParams | None = None,
    actuator: ActuatorParams | None = None,
    *,
    breakaway_ratio: float | None = None,
) -> NDArray[np.float64]:
    """Stationary friction torque [N m] at the sprocket versus belt velocity [m/s] (Fig 6.1).

    At ``v = 0`` the value is the breakaway torque (the torque needed to start moving),
    signed like ``+0.0`` / ``-0.0``.  Vectorised over ``velocity``.
    """
    friction = friction or BeltFriction()
    table = table or TableParams()
    actuator = actuator or ActuatorParams()
    ratio = friction.breakaway_ratio if breakaway_ratio is None else breakaway_ratio
    f_s, f_c, v_s, d = belt_coefficients(friction, table, actuator, ratio)
    v = np.asarray(velocity, dtype=np.float64)
    sign = np.where(np.signbit(v), -1.0, 1.0)
    force = sign * (f_c + (f_s - f_c) * np.exp(-((v / v_s) ** 2))) + d * v
    return force * table.belt_radius
