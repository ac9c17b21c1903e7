"""The cascaded controllers of one table (4.1, Figure 4.1) and the master-slave coupling of
the belts (4.1, 6.2); compiled helpers of :mod:`._kernel`, one controller sample each.

Position: a high-gain P controller, ``v_ref = k_v v_t - K (x_r - x_t)``
(:func:`position_reference`; ``k_v = 1`` is Figure 4.1, ``k_v < 1`` gives the lag
``(1 - k_v) / K`` of 6.2/6.3, see :class:`~linesim.config.control.ControllerParams`).
Velocity: PI plus the feedforward of the numerically differentiated reference, per unit of
nominal mass, with the command limited and conditional integration against wind-up
(:func:`velocity_pi`).  While coupled in x, the slave (table 2) takes the master's
reference and a share of the master's integral part and velocity error
(:func:`slave_inputs`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def position_reference(k_v: float, v_t: float, gain: float, x_meas: float,
                       x_t: float) -> float:
    """Velocity reference of the P position controller (Figure 4.1): ``k_v v_t - e_v`` with
    ``e_v = K (x_r - x_t)`` from the measured ``x_meas`` and the reference ``(x_t, v_t)``."""
    return k_v * v_t - gain * (x_meas - x_t)


@njit(cache=True)
def reference_derivative(v_ref: float, v_ref_prev: float, ts: float) -> float:
    """The acceleration feedforward: the velocity reference differentiated numerically over
    one sample time ``ts`` (4.1)."""
    return (v_ref - v_ref_prev) / ts


@njit(cache=True)
def velocity_pi(m_nom: float, k_ff: float, a_ff: float, k_p: float, e_p: float,
                i_part: float, k_i: float, e: float, integral: float, ts: float,
                limit: float) -> tuple[float, float]:
    """One step of the PI + feedforward velocity controller (4.1); returns ``(command,
    integral)``.

    ``command = m_nom (k_ff a_ff + k_p e_p + i_part)`` [N], limited to ``±limit``; the
    integral gains ``k_i e ts`` unless the command saturates and the error ``e`` would drive
    it further into the limit (conditional integration).  ``e_p`` and ``i_part`` are the
    controller's own error and integral, or a slave's shares of the master's
    (:func:`slave_inputs`).
    """
    u = m_nom * (k_ff * a_ff + k_p * e_p + i_part)
    i_new = integral + k_i * e * ts
    if abs(u) > limit:
        u = np.copysign(limit, u)
        if e * u <= 0.0:  # conditional integration (anti-windup)
            integral = i_new
    else:
        integral = i_new
    return u, integral


@njit(cache=True)
def slave_inputs(e: float, integral: float, e_master: float, i_master: float,
                 share_i: float, share_p: float) -> tuple[float, float]:
    """Master-slave in x (4.1, 6.2): the slave's proportional error and integral part,
    ``(e + share_p (e_master - e), I + share_i (I_master - I))``, from its own velocity
    error ``e`` and integral ``I`` and the master's of the same step."""
    return e + share_p * (e_master - e), integral + share_i * (i_master - integral)
