"""Time-optimal jerk-limited trajectories (thesis 3.3, A.1, A.2).

Pure functions and immutable trajectory objects; numpy and numba only.

* :func:`plan` / :class:`Trajectory`: the offline bang-bang generator from an arbitrary state
  (3.3.2); :func:`p2p_trajectory`, :func:`p2p_duration`: its rest-to-rest closed form
  (3.3.2.1, Algorithm 5).
* :func:`sine_square_plan`, :func:`sine_square_p2p`: the C3 sine-square generator (A.1).
* :func:`online_step`, :func:`online_run`: the discretised online bang-bang generator (A.2).
* :func:`plan_kernel`, :func:`sample_kernel` and the ``OK`` / ``ERR_*`` status codes: the
  compiled (numba) core, callable from compiled code such as the 1 ms control loop.
"""

from linesim import _numba_cache  # noqa: F401  (kernel cache keyed by the package; first)
from linesim.motion.kernel import (
    ERR_ACCELERATION,
    ERR_BUFFER,
    ERR_LIMITS,
    ERR_NO_CONVERGENCE,
    ERR_NOT_FINITE,
    ERR_PHASES,
    ERR_VELOCITY,
    N_PHASES,
    N_PHASES_SINE,
    OK,
    plan_kernel,
    sample_kernel,
    sine_plan_kernel,
)
from linesim.motion.online import OnlineResult, online_run, online_step
from linesim.motion.p2p import p2p_duration, p2p_duration_scalar, p2p_phases
from linesim.motion.sinesquare import (
    SineSquareTrajectory,
    sine_square_p2p,
    sine_square_p2p_duration,
    sine_square_p2p_phases,
    sine_square_plan,
)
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
    "N_PHASES_SINE",
    "OK",
    "OnlineResult",
    "SineSquareTrajectory",
    "Trajectory",
    "p2p_duration",
    "p2p_duration_scalar",
    "p2p_phases",
    "p2p_trajectory",
    "plan",
    "online_run",
    "online_step",
    "plan_kernel",
    "sample_kernel",
    "sine_plan_kernel",
    "sine_square_p2p",
    "sine_square_p2p_duration",
    "sine_square_p2p_phases",
    "sine_square_plan",
]
