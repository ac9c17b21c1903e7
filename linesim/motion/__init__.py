"""Time-optimal jerk-limited trajectories (thesis 3.3, A.1, A.2).

Pure functions and immutable trajectory objects; numpy and numba only.
"""

from linesim.motion.p2p import p2p_duration, p2p_duration_scalar, p2p_phases

__all__ = ["p2p_duration", "p2p_duration_scalar", "p2p_phases"]
