"""Sine-square trajectory generator (thesis A.1): C3 motion with ``sin^2`` acceleration ramps.

The jerk of each transient phase is the half sine ``j_i sin(pi t / T_i)`` (A.1), so the
acceleration ramps are ``sin^2``-shaped and the position is three times continuously
differentiable (given zero initial jerk).  Everything else is the bang-bang construction of
3.3.2: the A_t (A.2, A.3), V_t (A.4-A.9) and X_t sub-problems, with the mean jerk
``2 j_max / pi`` of a half-sine phase in place of ``j_max``.  The result is not time optimal
(it is slower than :func:`linesim.motion.plan` with the same limits), but smoother.

From a state with non-zero acceleration, a phase that reverses it (``a0`` to the opposite
sign) is a single half-sine, as in the thesis; its jerk builds up slowly, so the
acceleration crosses zero later than the mean-jerk V_t calculation assumes and the velocity
can pass ``v_max`` slightly (by at most ``|a0|`` times that phase's length).  From rest, or
any state with ``a0 = 0``, all limits hold exactly.

* :func:`sine_square_p2p_phases`, :func:`sine_square_p2p_duration`,
  :func:`sine_square_p2p`: rest-to-rest closed form (A.10)-(A.13);
* :func:`sine_square_plan`: from an arbitrary state ``(x0, v0, a0)`` with zero jerk
  (compiled core :func:`linesim.motion.kernel.sine_plan_kernel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from linesim.motion import kernel as _k
from linesim.motion.trajectory import _STATUS_MESSAGES, check_limits, check_state

__all__ = [
    "SineSquareTrajectory",
    "sine_square_p2p",
    "sine_square_p2p_duration",
    "sine_square_p2p_phases",
    "sine_square_plan",
]


@dataclass(frozen=True, eq=False)
class SineSquareTrajectory:
    """Phases of half-sine (or zero) jerk, evaluated exactly; the same interface as
    :class:`linesim.motion.Trajectory`.

    Attributes
    ----------
    x0, v0, a0 : float
        Initial position [m], velocity [m/s], acceleration [m/s^2] (initial jerk is 0).
    jerks : ndarray, shape (8,)
        *Peak* jerk of each phase [m/s^3] (read-only); the phase's jerk is
        ``jerks[k] sin(pi tau / durations[k])``.
    durations : ndarray, shape (8,)
        Duration of each phase [s] (read-only; zero-length phases allowed).
    duration : float
        Total duration [s].
    """

    x0: float
    v0: float
    a0: float
    jerks: NDArray[np.float64]
    durations: NDArray[np.float64]
    duration: float = field(init=False)

    def __post_init__(self) -> None:
        n = _k.N_PHASES_SINE
        jerks = np.zeros(n)
        durations = np.zeros(n)
        j_in = np.asarray(self.jerks, dtype=np.float64)
        d_in = np.asarray(self.durations, dtype=np.float64)
        if j_in.ndim != 1 or j_in.shape != d_in.shape or j_in.size > n:
            raise ValueError(
                f"jerks and durations must be 1-D of equal length <= {n}, got {j_in.shape} "
                f"and {d_in.shape}"
            )
        if np.any(d_in < 0) or not np.all(np.isfinite(d_in)):
            raise ValueError(f"durations must be finite and >= 0 s, got {d_in}")
        jerks[: j_in.size] = j_in
        durations[: d_in.size] = d_in
        jerks.setflags(write=False)
        durations.setflags(write=False)
        object.__setattr__(self, "x0", float(self.x0))
        object.__setattr__(self, "v0", float(self.v0))
        object.__setattr__(self, "a0", float(self.a0))
        object.__setattr__(self, "jerks", jerks)
        object.__setattr__(self, "durations", durations)
        object.__setattr__(self, "duration", sum(durations.tolist()))

    @property
    def boundaries(self) -> NDArray[np.float64]:
        """Start times of the phases plus the end time [s]."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    def sample(self, t: ArrayLike) -> tuple:
        """Position [m], velocity [m/s], acceleration [m/s^2], jerk [m/s^3] at ``t`` [s]
        (scalar or any array shape), holding the initial/final state outside [0, duration]."""
        tt = np.asarray(t, dtype=np.float64)
        flat = np.ascontiguousarray(tt).reshape(-1)
        out = np.empty((flat.size, 4))
        _k.sample_many_shape(_k.SHAPE_SINE, self.x0, self.v0, self.a0, self.jerks,
                             self.durations, flat, out)
        if tt.ndim == 0:
            return tuple(float(c) for c in out[0])
        return tuple(out[:, i].reshape(tt.shape) for i in range(4))


def sine_square_p2p_phases(distance: ArrayLike, v_max: float, a_max: float,
                           j_max: float) -> tuple[NDArray, NDArray, NDArray]:
    """Reduced parameter vector ``(T_j, T_a, T_v)`` of the rest-to-rest sine-square move.

    (A.10) with the three cases: Case 1 ``T_a < 0`` -> ``a_M0`` (A.11); Case 2 ``T_v < 0``
    -> ``v_M0`` (A.12); Case 3 both -> ``a_M00`` (A.13a).  ``T_j / 2`` is the length of each
    transient phase (3.36).  Vectorised over ``distance``; its sign is ignored.
    """
    check_limits(v_max, a_max, j_max)
    d = np.abs(np.asarray(distance, dtype=np.float64))
    a_m = a_max
    tj = math.pi * a_m / j_max  # (A.10a)
    ta = v_max / a_m - tj / 2.0  # (A.10b)
    if ta < 0:  # Case 1 (A.11)
        a_m = math.sqrt(2.0 * j_max * v_max / math.pi)
        tj = math.pi * a_m / j_max
        ta = 0.0
    tj_a = np.full_like(d, tj)
    ta_a = np.full_like(d, ta)
    tv = (2.0 * d / a_m - tj**2 - 3.0 * tj * ta - 2.0 * ta**2) / (tj + 2.0 * ta)  # (A.10c)
    short = tv < 0
    if np.any(short):  # Case 2 (A.12)
        ds = d[short]
        v_m0 = (-math.pi * a_m**2 + np.sqrt(math.pi**2 * a_m**4 + 16.0 * j_max**2 * a_m * ds)) / (
            4.0 * j_max
        )
        ta_a[short] = v_m0 / a_m - tj / 2.0
    tv = np.maximum(tv, 0.0)
    tiny = ta_a < 0
    if np.any(tiny):  # Case 3 (A.13a)
        a_m00 = np.cbrt(2.0 * d[tiny]) * (j_max / math.pi) ** (2.0 / 3.0)
        tj_a[tiny] = math.pi * a_m00 / j_max
        ta_a[tiny] = 0.0
    return tj_a, ta_a, tv


def sine_square_p2p_duration(distance: ArrayLike, v_max: float, a_max: float,
                             j_max: float) -> NDArray | float:
    """Duration [s] ``2 T_j + 2 T_a + T_v`` (3.38) of the rest-to-rest sine-square move."""
    tj, ta, tv = sine_square_p2p_phases(distance, v_max, a_max, j_max)
    out = 2.0 * tj + 2.0 * ta + tv
    return float(out) if np.ndim(distance) == 0 else out


def sine_square_p2p(x0: float, x_target: float, v_max: float, a_max: float,
                    j_max: float) -> SineSquareTrajectory:
    """Rest-to-rest sine-square trajectory from the closed form (A.10)-(A.13), (3.36), (3.37)."""
    check_state(x0, 0.0, 0.0, x_target, v_max, a_max)
    d = x_target - x0
    tj, ta, tv = (float(q) for q in sine_square_p2p_phases(d, v_max, a_max, j_max))
    s = 1.0 if d >= 0 else -1.0
    jerks = s * j_max * np.array([1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])
    durations = np.array([tj / 2, ta, tj / 2, tv, tj / 2, ta, tj / 2])
    if d == 0:
        durations[:] = 0.0
    return SineSquareTrajectory(x0, 0.0, 0.0, jerks, durations)


def sine_square_plan(x0: float, v0: float, a0: float, x_target: float, v_max: float,
                     a_max: float, j_max: float) -> SineSquareTrajectory:
    """Sine-square (C3) motion from ``(x0, v0, a0)``, zero initial jerk, to rest at
    ``x_target`` (A.1; the X_t construction of 3.3.2 with half-sine jerk phases).

    Raises ``ValueError`` naming the limit for a state outside the limits, like
    :func:`linesim.motion.plan`.
    """
    check_limits(v_max, a_max, j_max)
    check_state(x0, v0, a0, x_target, v_max, a_max)
    jerks = np.zeros(_k.N_PHASES_SINE)
    durations = np.zeros(_k.N_PHASES_SINE)
    status = _k.sine_plan_kernel(float(x0), float(v0), float(a0), float(x_target),
                                 float(v_max), float(a_max), float(j_max), jerks, durations)
    if status != _k.OK:
        raise ValueError(
            f"sine_square_plan({x0!r}, {v0!r}, {a0!r}, {x_target!r}, v_max={v_max!r}, "
            f"a_max={a_max!r}, j_max={j_max!r}) failed with status {status}: "
            f"{_STATUS_MESSAGES.get(status)}"
        )
    return SineSquareTrajectory(x0, v0, a0, jerks, durations)
