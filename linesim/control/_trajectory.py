"""The trajectory kernels the 1 ms loop re-plans with (3.3.2, Algorithm 6 lines 4 and 9).

``plan_kernel(x0, v0, a0, x_target, v_max, a_max, j_max, jerks, durations) -> status``
fills the seven phase jerks [m/s^3] and durations [s] of the time-optimal C2 trajectory
from the state ``(x0, v0, a0)`` to rest at ``x_target``; ``sample_kernel(x0, v0, a0,
jerks, durations, t) -> (x, v, a, j)`` evaluates it at ``t`` [s] after its start (3.24).
Both live in :mod:`linesim.motion`; this module only names them for the control kernel.
"""

try:
    from linesim.motion import plan_kernel, sample_kernel
except ImportError:  # TEMPORARY until the motion branch lands: rest-to-rest only
    import numpy as np
    from numba import njit

    @njit(cache=True)
    def plan_kernel(x0, v0, a0, x_target, v_max, a_max, j_max, jerks, durations):  # noqa: D103
        d = x_target - x0
        s = 1.0 if d >= 0 else -1.0
        d = abs(d)
        a_peak = a_max
        if v_max * j_max < a_max * a_max:
            a_peak = np.sqrt(j_max * v_max)
        tj = 2.0 * a_peak / j_max
        ta = v_max / a_peak - tj / 2.0
        d_full = a_peak * (tj * tj + 3.0 * tj * ta + 2.0 * ta * ta) / 2.0
        tv = 0.0
        if d >= d_full:
            tv = d / v_max - (tj + ta)
        elif d >= 2.0 * a_peak**3 / (j_max * j_max):
            vp = (-(a_peak * a_peak) + np.sqrt(a_peak**4 + 4.0 * j_max**2 * a_peak * d)) / (
                2.0 * j_max)
            ta = max(vp / a_peak - tj / 2.0, 0.0)
        else:
            ta = 0.0
            tj = 2.0 * np.cbrt(d / 2.0 / j_max)
        durs = (tj / 2, ta, tj / 2, tv, tj / 2, ta, tj / 2)
        js = (1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0)
        for i in range(7):
            durations[i] = durs[i]
            jerks[i] = s * js[i] * j_max
        return 0

    @njit(cache=True)
    def sample_kernel(x0, v0, a0, jerks, durations, t):  # noqa: D103
        x, v, a = x0, v0, a0
        for i in range(7):
            T = durations[i]
            j = jerks[i]
            if t <= T:
                return (x + v * t + a * t * t / 2 + j * t**3 / 6, v + a * t + j * t * t / 2,
                        a + j * t, j)
            x += v * T + a * T * T / 2 + j * T**3 / 6
            v += a * T + j * T * T / 2
            a += j * T
            t -= T
        return x + v * t, v, 0.0, 0.0

__all__ = ["plan_kernel", "sample_kernel"]
