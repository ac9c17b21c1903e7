"""Bang-bang trajectories (3.3.2): the immutable :class:`Trajectory` and its planners.

Calculation and evaluation are kept apart, as in Ruckig's ``calculate`` / ``at_time``:
:func:`plan` and :func:`p2p_trajectory` compute the seven phases of constant jerk (3.22);
:meth:`Trajectory.sample` evaluates the piecewise polynomials (3.24) at any times.
The compiled counterparts for numba callers are :func:`~linesim.motion.kernel.plan_kernel`
and :func:`~linesim.motion.kernel.sample_kernel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from linesim.motion import kernel as _k
from linesim.motion.p2p import p2p_phases

__all__ = ["Trajectory", "plan", "p2p_trajectory", "check_limits", "check_state"]


def check_limits(v_max: float, a_max: float, j_max: float) -> None:
    """Raise ``ValueError`` naming the limit unless all three are positive and finite."""
    for name, value, unit in (("v_max", v_max, "m/s"), ("a_max", a_max, "m/s^2"),
                              ("j_max", j_max, "m/s^3")):
        if not (isinstance(value, int | float | np.floating | np.integer)
                and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive finite number [{unit}], got {value!r}")


def check_state(x0: float, v0: float, a0: float, x_target: float, v_max: float,
                a_max: float) -> None:
    """Raise ``ValueError`` naming the quantity if the state is not finite or out of limits.

    ``|v0| <= v_max`` and ``|a0| <= a_max`` are required up to the relative tolerance
    :data:`linesim.motion.kernel.STATE_TOL`.
    """
    for name, value in (("x0", x0), ("v0", v0), ("a0", a0), ("x_target", x_target)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    if abs(v0) > v_max * (1.0 + _k.STATE_TOL):
        raise ValueError(
            f"initial velocity v0 = {v0!r} m/s exceeds the velocity limit v_max = {v_max!r} m/s"
        )
    if abs(a0) > a_max * (1.0 + _k.STATE_TOL):
        raise ValueError(
            f"initial acceleration a0 = {a0!r} m/s^2 exceeds the acceleration limit "
            f"a_max = {a_max!r} m/s^2"
        )


_STATUS_MESSAGES = {
    _k.ERR_LIMITS: "v_max, a_max and j_max must be positive finite numbers",
    _k.ERR_NOT_FINITE: "x0, v0, a0 and x_target must be finite",
    _k.ERR_VELOCITY: "initial velocity v0 exceeds v_max",
    _k.ERR_ACCELERATION: "initial acceleration a0 exceeds a_max",
    _k.ERR_BUFFER: "jerks and durations need 7 elements",
    _k.ERR_NO_CONVERGENCE: "the peak-velocity root solve did not converge",
    _k.ERR_PHASES: "more than seven phases",
}


def _readonly(a: ArrayLike) -> NDArray[np.float64]:
    arr = np.array(a, dtype=np.float64, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A motion of (up to) seven phases of constant jerk (3.22), evaluated exactly (3.24).

    Attributes
    ----------
    x0, v0, a0 : float
        Initial position [m], velocity [m/s], acceleration [m/s^2].
    jerks : ndarray, shape (7,)
        Jerk of each phase [m/s^3] (read-only).
    durations : ndarray, shape (7,)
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
        jerks, durations = _readonly(self.jerks), _readonly(self.durations)
        if jerks.shape != (_k.N_PHASES,) or durations.shape != (_k.N_PHASES,):
            raise ValueError(
                f"jerks and durations must have shape ({_k.N_PHASES},), got {jerks.shape} "
                f"and {durations.shape}"
            )
        if np.any(durations < 0) or not np.all(np.isfinite(durations)):
            raise ValueError(f"durations must be finite and >= 0 s, got {durations}")
        object.__setattr__(self, "x0", float(self.x0))
        object.__setattr__(self, "v0", float(self.v0))
        object.__setattr__(self, "a0", float(self.a0))
        object.__setattr__(self, "jerks", jerks)
        object.__setattr__(self, "durations", durations)
        object.__setattr__(self, "duration", sum(durations.tolist()))

    @classmethod
    def _from_kernel(cls, x0: float, v0: float, a0: float, jerks: NDArray[np.float64],
                     durations: NDArray[np.float64]) -> Trajectory:
        """Wrap arrays that :func:`plan_kernel` just filled (owned, valid) without the
        checks and copies of the public constructor (they cost ~15 us per plan)."""
        self = object.__new__(cls)
        jerks.setflags(write=False)
        durations.setflags(write=False)
        for name, value in (("x0", float(x0)), ("v0", float(v0)), ("a0", float(a0)),
                            ("jerks", jerks), ("durations", durations),
                            # sequential sum: the same end time as the sampling kernel's
                            ("duration", sum(durations.tolist()))):
            object.__setattr__(self, name, value)
        return self

    @property
    def boundaries(self) -> NDArray[np.float64]:
        """Start times of the phases plus the end time, shape (8,) [s]."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    @property
    def final_state(self) -> tuple[float, float, float]:
        """``(x, v, a)`` held after the end."""
        x, v, a, _ = self.sample(self.duration)
        return float(x), float(v), float(a)

    def sample(self, t: ArrayLike) -> tuple:
        """Position [m], velocity [m/s], acceleration [m/s^2] and jerk [m/s^3] at ``t`` [s].

        ``t`` may be a scalar (floats out) or an array of any shape (arrays of that shape
        out).  Before 0 the initial state is held, after :attr:`duration` the final one
        (with zero jerk).
        """
        tt = np.asarray(t, dtype=np.float64)
        flat = np.ascontiguousarray(tt).reshape(-1)
        out = np.empty((flat.size, 4))
        _k.sample_many(self.x0, self.v0, self.a0, self.jerks, self.durations, flat, out)
        if tt.ndim == 0:
            return tuple(float(c) for c in out[0])
        return tuple(out[:, i].reshape(tt.shape) for i in range(4))


def plan(x0: float, v0: float, a0: float, x_target: float, v_max: float, a_max: float,
         j_max: float) -> Trajectory:
    """Time-optimal C2 jerk-limited motion from ``(x0, v0, a0)`` to rest at ``x_target``.

    The X_t generator of 3.3.2 built from the A_t and V_t sub-problems, with the final
    phase solved to full precision (see :mod:`linesim.motion.kernel` for the algorithm,
    including the velocity brake used when ``a0`` will push the velocity past ``v_max``).

    Parameters
    ----------
    x0, v0, a0 : float
        Initial position [m], velocity [m/s] with ``|v0| <= v_max``, acceleration [m/s^2]
        with ``|a0| <= a_max``.
    x_target : float
        Target position [m].
    v_max, a_max, j_max : float
        Limits of velocity [m/s], acceleration [m/s^2] and jerk [m/s^3].

    Raises
    ------
    ValueError
        If a limit is not positive and finite, a state value not finite, or the initial
        state outside the limits (the message names the limit).

    >>> tr = plan(0.0, 0.0, 0.0, 1.0, v_max=1.0, a_max=7.898, j_max=394.9)
    >>> round(tr.duration, 6), round(tr.sample(tr.duration)[0], 12)
    (1.146614, 1.0)
    """
    check_limits(v_max, a_max, j_max)
    check_state(x0, v0, a0, x_target, v_max, a_max)
    jerks = np.zeros(_k.N_PHASES)
    durations = np.zeros(_k.N_PHASES)
    status = _k.plan_kernel(float(x0), float(v0), float(a0), float(x_target), float(v_max),
                            float(a_max), float(j_max), jerks, durations)
    if status != _k.OK:
        raise ValueError(
            f"plan({x0!r}, {v0!r}, {a0!r}, {x_target!r}, v_max={v_max!r}, a_max={a_max!r}, "
            f"j_max={j_max!r}) failed with status {status}: {_STATUS_MESSAGES.get(status)}"
        )
    return Trajectory._from_kernel(x0, v0, a0, jerks, durations)


def p2p_trajectory(x0: float, x_target: float, v_max: float, a_max: float,
                   j_max: float) -> Trajectory:
    """Rest-to-rest time-optimal trajectory from the closed form (3.36)-(3.44), Algorithm 5.

    The jerk sequence is (3.37) (mirrored for a negative move) and the phase durations
    ``T_j / 2, T_a, T_j / 2, T_v, T_j / 2, T_a, T_j / 2`` (3.36).
    """
    check_limits(v_max, a_max, j_max)
    check_state(x0, 0.0, 0.0, x_target, v_max, a_max)
    d = x_target - x0
    tj, ta, tv = (float(q) for q in p2p_phases(d, v_max, a_max, j_max))
    s = 1.0 if d >= 0 else -1.0
    jerks = s * j_max * np.array([1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])
    durations = np.array([tj / 2, ta, tj / 2, tv, tj / 2, ta, tj / 2])
    if d == 0:
        durations[:] = 0.0
    return Trajectory(x0, 0.0, 0.0, jerks, durations)
