"""One positioning action as a fixed-step (T_s = 1 ms) sub-simulation (4.1, 4.2.2, 5.2.1).

:func:`simulate_positioning` is the entry point the plant calls for every positioning
action; the compiled loop is :func:`linesim.control._kernel.run_action`.

How an action runs (``fidelity="dynamic"``)
-------------------------------------------
1. The set point changes: the robot position is reset to the panel position and a
   point-to-point trajectory is planned in x and y (Algorithm 6, lines 2-4).
2. Every T_s the trajectory generator is sampled, the high-gain P position controller
   and the PI + feedforward velocity controller act (Figure 4.1); while coupled, table 1
   is position controlled and table 2's velocity controller gets table 1's velocity
   reference, sharing table 1's integral part and most of its velocity error so that the
   tables do not push against each other (6.2); in y both tables follow the same
   trajectory independently (4.1), with a velocity reference of ``k_v v_t - e_v``: the
   default ``k_v,y = 0`` gives the lateral lag of about 50 ms of 6.2/6.3 without
   overshoot (see :class:`linesim.config.control.ControllerParams`).
3. Every T_sv the camera takes the panel's absolute x position (if a camera sees the
   panel, 5.2.2), quantised; after T_dv the offset ``e_x = x_r(t - T_dv) - x_p(t - T_dv)``
   re-plans the trajectory from its current state ``(x_t, v_t, a_t)`` to the corrected
   end point (Algorithm 6, lines 6-10).  Sign: the thesis writes the corrected end point
   as ``x_d - e_x``; with ``e_x = x_r - x_p`` the belt must however travel *further* when
   the panel lags (Figure 6.8: "the panel is behind the rubber belts and, therefore, the
   trajectory is 1 mm longer"), so linesim uses ``x_d + e_x`` for the belt's end point,
   i.e. the panel ends at ``x_d``.  When a sample re-plans is
   ``ControllerParams.update_rule``: ``"correction"`` (default, an assumption) when it moves
   the end point by more than ``update_deadband`` (the camera resolution); ``"refresh"``,
   Algorithm 6 as stated (line 6, 4.2.2: "whenever there is a new absolute position for the
   panel available, a trajectory update is performed"), at every sample of a moving panel
   that does not confirm it on target (step 4), and at a sample of a panel at rest that
   moves the end point by more than the deadband.
4. The action is positioned once the trajectories are finished, a camera sample taken
   after that confirms the panel within ``tolerance`` of the target (6.4: "only after the
   third absolute position measurement ... the controller actually realizes that the
   panel is positioned correctly"; the band is narrowed by half the camera resolution so
   the true error is within ``tolerance``) and y is within ``tolerance``, both axes below
   ``rest_velocity``; it ends ``settling_time`` later (6.2), when the controllers are
   switched off for patching, provided the encoders still show both axes on target
   (otherwise settling restarts).  Where no camera sees the panel (or the camera is
   disabled, or the table is empty) the encoder is all the plant knows, and it confirms x
   instead (assumption).  A lost camera sample (``CameraParams.dropout``, a camera
   fault) delivers nothing: no update and no confirmation at that tick; if every
   sample is lost the action times out at ``max_duration`` and reports ``confirmed=False``.

``fidelity="kinematic"`` skips the integration: ``duration = max(T_x, T_y) +
settling_time`` with the time-optimal trajectory times, errors zero, no updates.  It has
no camera, so ``CameraParams.dropout`` has no effect there.

Coordinates: ``x`` is the panel's front end in robot coordinates (5.2.2: the camera sees
the panel while ``[x - L, x]`` overlaps its range), ``y`` its lateral position.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from linesim.config.control import FIDELITIES, ControlParams, Fidelity, Mode
from linesim.control import _kernel as K
from linesim.control._params import ACTION, RESULT, TRACE, TRACE_COLUMNS, pack_settings
from linesim.motion import p2p_duration_scalar

_MODES = {
    "table1": K.MODE_TABLE1,
    "table2": K.MODE_TABLE2,
    "coupled": K.MODE_COUPLED,
    "empty1": K.MODE_EMPTY1,
    "empty2": K.MODE_EMPTY2,
}

__all__ = ["PositioningResult", "simulate_positioning", "TRACE_COLUMNS"]


@dataclass(frozen=True)
class PositioningResult:
    """Outcome of one positioning action.

    Attributes
    ----------
    duration : float
        [s] from the set point change until the controllers are switched off (positioned
        plus settling), or ``max_duration`` if never confirmed.
    error_x, error_y : float
        [m] final true panel position minus target (belt position for an empty table).
    updates : int
        Trajectory updates made (re-plans after camera samples, Algorithm 6 line 9).
    peak_torque_ratio, peak_force_ratio : float
        Largest actual |M_r,i| / M_n and |F_r,i| / F_n over the action (NaN when
        kinematic).
    confirmed : bool
        Whether the action was confirmed positioned (False: timed out).
    trajectory_time : float
        [s] end of the last trajectory (x or y), i.e. the ideal time without settling
        and waiting for the camera when no update was needed.
    positioned_time : float
        [s] when the action was known positioned (NaN if never).
    steps : int
        Plant integration steps taken.
    trace : pandas.DataFrame or None
        With ``record=True``: one row per T_s, columns :data:`TRACE_COLUMNS` (time, the
        trajectory x/v/a and y/v/a, belt and panel positions and velocities, slide
        positions, torques, forces, slips, camera samples taken and used, updates, the
        current end points); NaN where a quantity does not exist (inactive table, no
        sample).
    """

    duration: float
    error_x: float
    error_y: float
    updates: int
    peak_torque_ratio: float
    peak_force_ratio: float
    confirmed: bool
    trajectory_time: float
    positioned_time: float
    steps: int
    trace: pd.DataFrame | None = None


def _check_point(name: str, value: Any) -> tuple[float, float]:
    # (scalar checks with math, not numpy: this runs twice per action, ~10^5 times a shift)
    try:
        vx, vy = value
        x, y = float(vx), float(vy)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (x, y) of numbers in m, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite, got {(x, y)!r}")
    return x, y


def _action_inputs(mode: Mode, x0: float, y0: float, x1: float, y1: float,
                   panel_mass: float, panel_length: float, params: ControlParams,
                   normal: tuple[float, ...], high: tuple[float, ...],
                   rng: np.random.Generator | None) -> np.ndarray:
    """The kernel's inputs of one action (a 1-element :data:`._params.ACTION` array), with
    the per-action draws from ``rng`` (nominal values without one)."""
    action = np.zeros(1, ACTION)
    a = action[0]
    a["mode"] = _MODES[mode]
    a["x_start"], a["y_start"], a["x_goal"], a["y_goal"] = x0, y0, x1, y1
    a["panel_mass"] = panel_mass
    a["panel_length"] = panel_length
    sl, fr, cam = params.slip, params.friction_x, params.camera
    n_belts = 2 if mode == "coupled" else 1
    a["slip_load"] = panel_mass / (sl.reference_mass * sl.clamping_pressure * n_belts)
    tab = a["tables"]
    scale = (1.0, fr.table2_scale)
    gains = np.ones((2, 2))
    if rng is not None:
        high_draw = rng.random(2) < fr.high_breakaway_probability
        gains = np.exp(sl.variation * rng.standard_normal((2, 2)))
        if mode == "coupled":
            # one panel clamped by both belts slips against both alike (the belts run at
            # the same speed, 6.2); only the band-limited noise differs between them
            gains[1] = gains[0]
        tab["noise_weight"] = rng.standard_normal((2, 3)) / np.sqrt(3.0)
        tab["noise_omega"] = rng.uniform(2 * np.pi * 0.5, 2 * np.pi * 5.0, (2, 3))
        tab["noise_phase"] = rng.uniform(0.0, 2 * np.pi, (2, 3))
        phase = rng.uniform(0.0, cam.sample_time) if cam.random_phase else 0.0
    else:
        high_draw = np.zeros(2, dtype=bool)
        phase = 0.0
    a["camera_phase"] = phase
    if cam.dropout > 0.0 and rng is not None:
        # drawn only when the fault is on, so fault-free runs keep their random streams
        a["camera_dropout"] = cam.dropout
        a["camera_seed"] = rng.integers(2**53)
    for i in range(2):
        f_s, f_c, _, d = high if high_draw[i] else normal
        tab[i]["breakaway"] = f_s * scale[i]
        tab[i]["coulomb"] = f_c * scale[i]
        tab[i]["viscous"] = d * scale[i]
        tab[i]["gain_accel"] = sl.gain_accel * gains[i, 0]
        tab[i]["gain_brake"] = sl.gain_brake * gains[i, 1]

    return action


def simulate_positioning(
    mode: Mode,
    start: tuple[float, float],
    target: tuple[float, float],
    *,
    panel_mass: float = 10.0,
    panel_length: float = 2.0,
    params: ControlParams | None = None,
    fidelity: Fidelity = "dynamic",
    rng: np.random.Generator | None = None,
    record: bool = False,
) -> PositioningResult:
    """Simulate one positioning action of the panel from ``start`` to ``target``.

    Parameters
    ----------
    mode : {"table1", "table2", "coupled", "empty1", "empty2"}
        Which table(s) move the panel (5.2.1: one table alone, both coupled through the
        panel); ``"empty1"``/``"empty2"`` move an empty table (the first mode of 5.2.1;
        then ``start``/``target`` are the belt position and slide position).
    start, target : (float, float)
        Panel front end x and lateral y [m] in robot coordinates; the panel starts at rest.
    panel_mass : float
        [kg], 4 to 20 kg in the plant (Symbols chapter), nominal 10 kg.
    panel_length : float
        [m], decides which camera sees the panel (5.2.2).
    params : ControlParams, optional
        Every model and controller parameter; thesis defaults if omitted.
    fidelity : {"dynamic", "kinematic"}
        Integrate the 1 ms loop, or return the ideal trajectory time plus settling.
    rng : numpy.random.Generator, optional
        Draws the per-action variation (breakaway level per table, slip gains and noise,
        camera clock phase).  Without one, the nominal values are used (deterministic).
    record : bool
        Return the 1 ms trace as a DataFrame (dynamic only).

    Returns
    -------
    PositioningResult
    """
    if mode not in _MODES:
        raise ValueError(f"mode must be one of {sorted(_MODES)}, got {mode!r}")
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fidelity!r}")
    x0, y0 = _check_point("start", start)
    x1, y1 = _check_point("target", target)
    if not (math.isfinite(panel_mass) and panel_mass > 0):
        raise ValueError(f"panel_mass must be a positive finite mass in kg, got {panel_mass!r}")
    if not (math.isfinite(panel_length) and panel_length > 0):
        raise ValueError(
            f"panel_length must be a positive finite length in m, got {panel_length!r}"
        )
    params = params or _DEFAULT
    if not isinstance(params, ControlParams):
        raise ValueError(f"params must be a ControlParams, got {type(params).__name__}")
    act = params.action

    if fidelity == "kinematic":
        tx = p2p_duration_scalar(x1 - x0, *params.limits.x.as_tuple())
        ty = p2p_duration_scalar(y1 - y0, *params.limits.y.as_tuple())
        t_traj = max(tx, ty)
        return PositioningResult(
            duration=t_traj + act.settling_time, error_x=0.0, error_y=0.0, updates=0,
            peak_torque_ratio=float("nan"), peak_force_ratio=float("nan"), confirmed=True,
            trajectory_time=t_traj, positioned_time=t_traj, steps=0,
        )

    settings, normal, high = pack_settings(params)
    action = _action_inputs(mode, x0, y0, x1, y1, panel_mass, panel_length, params, normal,
                            high, rng)
    ts = params.controller.sample_time
    n_rows = int(np.floor(act.max_duration / ts + 0.5)) + 2 if record else 1
    trace = np.empty(n_rows, TRACE)
    result = np.zeros(1, RESULT)
    status = K.run_action(settings, action, record, trace, result)
    if status < 0:
        raise ValueError(
            f"trajectory planning failed (status {status}) for the move from {start!r} to "
            f"{target!r} with limits x={params.limits.x.as_tuple()}, "
            f"y={params.limits.y.as_tuple()}"
        )
    out = result[0]
    df = None
    if record:
        df = pd.DataFrame(trace[: int(out["rows"])])
        df["updated"] = df["updated"] > 0.5
    return PositioningResult(
        duration=float(out["duration"]),
        error_x=float(out["error_x"]),
        error_y=float(out["error_y"]),
        updates=int(out["updates"]),
        peak_torque_ratio=float(out["peak_torque_ratio"]),
        peak_force_ratio=float(out["peak_force_ratio"]),
        confirmed=bool(out["confirmed"]),
        trajectory_time=float(out["trajectory_time"]),
        positioned_time=float(out["positioned_time"]),
        steps=int(out["steps"]),
        trace=df,
    )


_DEFAULT = ControlParams()
