"""Time-optimal jerk-limited trajectories (thesis 3.3, A.1, A.2).

Pure functions and immutable trajectory objects; numpy and numba only.

* :func:`plan` / :class:`Trajectory`: the offline bang-bang generator from an arbitrary state
  (3.3.2); :func:`p2p_trajectory`, :func:`p2p_duration`: its rest-to-rest closed form
  (3.3.2.1, Algorithm 5).
* :func:`plan_kernel`, :func:`sample_kernel` and the ``OK`` / ``ERR_*`` status codes: the
  compiled (numba) core, callable from compiled code such as the 1 ms control loop.
"""

from linesim.motion.kernel import (
    ERR_ACCELERATION,
    ERR_BUFFER,
    ERR_LIMITS,
    ERR_NO_CONVERGENCE,
    ERR_NOT_FINITE,
    ERR_PHASES,
    ERR_VELOCITY,
    N_PHASES,
    OK,
    plan_kernel,
    sample_kernel,
)
from linesim.motion.p2p import p2p_duration, p2p_duration_scalar, p2p_phases
from linesim.motion.trajectory import Trajectory, p2p_trajectory, plan

__all__ = [
    "ERR_ACCELERATION",
    "ERR_BUFFER",
    "ERR_LIMITS",
    "ERR_NOT_FINITE",
    "ERR_NO_CONVERGENCE",
    "ERR_PHASES",
    "ERR_VELOCITY",
    "N_PHASES",
    "OK",
    "Trajectory",
    "p2p_duration",
    "p2p_duration_scalar",
    "p2p_phases",
    "p2p_trajectory",
    "plan",
    "plan_kernel",
    "sample_kernel",
]
