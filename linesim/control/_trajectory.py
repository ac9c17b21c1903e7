"""The trajectory kernels the 1 ms loop re-plans with (3.3.2, Algorithm 6 lines 4 and 9).

``plan_kernel(x0, v0, a0, x_target, v_max, a_max, j_max, jerks, durations) -> status``
fills the seven phase jerks [m/s^3] and durations [s] of the time-optimal C2 trajectory
from the state ``(x0, v0, a0)`` to rest at ``x_target``; ``sample_kernel(x0, v0, a0,
jerks, durations, t) -> (x, v, a, j)`` evaluates it at ``t`` [s] after its start (3.24).
Both live in :mod:`linesim.motion`; this module only names them for the control kernel.
"""

from linesim.motion import plan_kernel, sample_kernel

__all__ = ["plan_kernel", "sample_kernel"]
