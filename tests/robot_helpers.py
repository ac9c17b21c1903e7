"""Shared helpers of the robot tests: an independent kinematic positioner and checks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linesim.motion import p2p_duration

X_LIMITS = (1.0, 7.898, 394.9)
Y_LIMITS = (0.5, 2.896, 144.8)


@dataclass
class Result:
    duration: float
    error_x: float = 0.0
    error_y: float = 0.0
    updates: int = 0


def kinematic_positioner(mode, start, target, *, panel_mass, panel_length, fidelity, rng):
    """Trajectory time of the slower axis plus 0.5 s settling (kinematic)."""
    tx = p2p_duration(target[0] - start[0], *X_LIMITS)
    ty = p2p_duration(target[1] - start[1], *Y_LIMITS)
    return Result(max(tx, ty) + 0.5)


def noisy_positioner(mode, start, target, *, panel_mass, panel_length, fidelity, rng):
    """Like the kinematic one, with seeded sub-millimetre final errors."""
    res = kinematic_positioner(mode, start, target, panel_mass=panel_mass,
                               panel_length=panel_length, fidelity=fidelity, rng=rng)
    ex, ey = rng.uniform(-9e-4, 9e-4, 2)
    return Result(res.duration + rng.uniform(0, 0.2), float(ex), float(ey), int(rng.integers(3)))


def sample_times(end: float, dt: float = 0.01) -> np.ndarray:
    return np.arange(0.0, end + dt, dt)
