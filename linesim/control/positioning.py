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
   ``ControllerParams.update_rule``: ``"refresh"`` (the default), Algorithm 6 as stated
   (line 6, 4.2.2: "whenever there is a new absolute position for the panel available, a
   trajectory update is performed"), at every sample of a moving panel that does not
   confirm it on target (step 4), and at a sample of a panel at rest that moves the end
   point by more than the deadband; ``"correction"`` (an assumption of earlier linesim
   versions) only when a sample moves the end point by more than ``update_deadband`` (the
   camera resolution).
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
import queue
import struct
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from linesim.config.control import FIDELITIES, ControlParams, Fidelity, Mode
from linesim.control import _kernel as K
from linesim.control._params import (
    ACTION,
    N_NORMAL,
    N_UNIFORM,
    RESULT,
    TRACE,
    TRACE_COLUMNS,
    pack_action,
    pack_settings,
)
from linesim.motion import p2p_duration_scalar

_MODES = {
    "table1": K.MODE_TABLE1,
    "table2": K.MODE_TABLE2,
    "coupled": K.MODE_COUPLED,
    "empty1": K.MODE_EMPTY1,
    "empty2": K.MODE_EMPTY2,
}

__all__ = ["ActionOutcome", "ActionRunner", "PositioningResult", "TRACE_COLUMNS", "action_runner",
           "prompt_threads", "simulate_positioning"]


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


#: Placeholders of the draws of an action without a generator, and the trace of an action
#: that records none (never written).
_NO_DRAWS = np.zeros(N_UNIFORM + 1)
_NO_SEED = np.uint64(0)
_NO_TRACE = np.empty(1, TRACE)
_SEED_RANGE = 2**53


def _draws(params: ControlParams, rng: np.random.Generator | None
           ) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.uint64]:
    """The per-action draws from ``rng`` (see :func:`._params.pack_action`), in the
    generator's order: per table whether the breakaway is the high one (6.1), the lognormal
    slip gains (accelerating, braking; one pair for both belts while coupled) and the slip
    noise's weights, frequencies and phases (:class:`SlipParams`), the camera clock's phase
    (``CameraParams.random_phase``), the lost-sample stream's seed (only when
    ``CameraParams.dropout > 0``).  Three calls of the generator, ``random``,
    ``standard_normal``, ``random`` (numpy's ``uniform(lo, hi)`` is ``lo + (hi - lo)``
    times ``random()``): the stream of one call per quantity.  Without ``rng``, none."""
    if rng is None:
        return False, _NO_DRAWS, _NO_DRAWS, _NO_DRAWS, _NO_DRAWS, _NO_SEED
    cam = params.camera
    high_draw = rng.random(2)
    normals = rng.standard_normal(N_NORMAL)
    gains = np.exp(params.slip.variation * normals[:4])
    uniforms = rng.random(N_UNIFORM + 1 if cam.random_phase else N_UNIFORM)
    seed = np.uint64(rng.integers(_SEED_RANGE)) if cam.dropout > 0.0 else _NO_SEED
    return True, high_draw, gains, normals, uniforms, seed


def _action_inputs(mode: Mode, x0: float, y0: float, x1: float, y1: float,
                   panel_mass: float, panel_length: float, params: ControlParams,
                   rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's settings and inputs of one action (1-element :data:`._params.SETTINGS`
    and :data:`._params.ACTION` arrays), with the per-action draws from ``rng`` (nominal
    values without one; :func:`_draws`)."""
    settings = _settings(params)
    action = np.empty(1, ACTION)
    pack_action(settings, action, _MODES[mode], x0, y0, x1, y1, panel_mass, panel_length,
                *_draws(params, rng))
    return settings, action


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

    if record:
        ts = params.controller.sample_time
        trace = np.empty(int(np.floor(act.max_duration / ts + 0.5)) + 2, TRACE)
    else:
        trace = _NO_TRACE
    result = np.empty(1, RESULT)
    status = K.run_drawn_action(_settings(params), _MODES[mode], x0, y0, x1, y1, panel_mass,
                                panel_length, *_draws(params, rng), record, trace, result)
    if status < 0:
        _plan_failed(status, start, target, params)
    (duration, error_x, error_y, updates, peak_m, peak_f, steps, confirmed, t_traj, t_pos,
     rows) = result.item()
    df = None
    if record:
        df = pd.DataFrame(trace[:rows])
        df["updated"] = df["updated"] > 0.5
    return PositioningResult(
        duration=duration, error_x=error_x, error_y=error_y, updates=updates,
        peak_torque_ratio=peak_m, peak_force_ratio=peak_f, confirmed=bool(confirmed),
        trajectory_time=t_traj, positioned_time=t_pos, steps=steps, trace=df,
    )


class ActionOutcome(NamedTuple):
    """What a plant reads of one dynamic positioning action (the fields of
    :class:`PositioningResult` of those names, the same values)."""

    duration: float
    error_x: float
    error_y: float
    updates: int
    confirmed: bool


def action_runner(params: ControlParams, *, ahead: bool = False) -> ActionRunner:
    """:func:`simulate_positioning` of the ``dynamic`` fidelity for a plant that runs many
    actions with one set of parameters: ``run(mode, start, target, *, panel_mass,
    panel_length, rng, **_)`` returns the :class:`ActionOutcome` of the action, the same
    floats from the same draws of ``rng`` and the same kernel call (a test compares them).

    The settings are packed once and the result record made once; the argument checks of
    :func:`simulate_positioning` are left to the caller (a plant's moves come from
    validated layouts and programs), and no trace is recorded.  The draws are made, as
    there, in the generator's order (:func:`_draws`).  ``ahead``: the runner can compute
    an action before it is asked for (:meth:`ActionRunner.ahead`)."""
    return ActionRunner(params, ahead=ahead)


class ActionRunner:
    """The runner of :func:`action_runner`.

    With ``ahead``, :meth:`ahead` starts the action that the caller expects to ask for next,
    on a thread of its own (the compiled loop releases the GIL, so it runs on another core
    while the caller's simulation goes on), with the draws of a copy of the generator: those
    the generator would give next.  The call that follows takes that outcome only if it asks
    for exactly that action (the same mode, start, target, panel mass and length, bit for
    bit) with the generator still in the state it was copied in, and then puts the
    generator in the state the copy's draws left: the outcome, the draws and what the
    generator gives afterwards are those of computing the action in place, which is what
    the call does otherwise, and also when the thread has not finished it yet (the caller
    never waits for the thread).  Where the thread seldom finishes in time (no core free:
    a busy machine), the runner computes ahead only now and then, to notice when it
    does again (:data:`AHEAD_READY`)."""

    def __init__(self, params: ControlParams, *, ahead: bool = False) -> None:
        self._params = params
        self._settings = _settings(params)
        self._result = np.empty(1, RESULT)
        self._ahead = ahead
        self._pending: _Ahead | None = None  # the action computed ahead
        self._copy: Any = None  # the bit generator its draws come from (reused)
        self._ready = 1.0  # moving share of the actions asked for that were ready
        self._skipped = 0  # actions not computed ahead since the last one
        self.taken = 0  # actions whose outcome was computed ahead (a run statistic)

    def __call__(self, mode: Mode, start: tuple[float, float], target: tuple[float, float],
                 *, panel_mass: float, panel_length: float, rng: np.random.Generator | None,
                 **ignored: Any) -> ActionOutcome:
        x0, y0 = start
        x1, y1 = target
        # (floats, as simulate_positioning's checks make them: one compiled signature)
        inputs = (_MODES[mode], float(x0), float(y0), float(x1), float(y1), panel_mass,
                  panel_length)
        pending, self._pending = self._pending, None
        if pending is not None and self._take(pending, inputs, rng):
            status, result = pending.status, pending.result
        else:
            result = self._result
            status = K.run_drawn_action(self._settings, *inputs, *_draws(self._params, rng),
                                        False, _NO_TRACE, result)
        if status < 0:
            _plan_failed(status, start, target, self._params)
        out = result.item()  # (the fields of RESULT in order)
        return ActionOutcome(out[0], out[1], out[2], out[3], bool(out[7]))

    def ahead(self, mode: Mode, start: tuple[float, float], target: tuple[float, float], *,
              panel_mass: float, panel_length: float, rng: np.random.Generator | None
              ) -> None:
        """Start computing the action the next call is expected to ask for (a runner made
        without ``ahead``, or without a generator, computes nothing ahead)."""
        if not self._ahead or rng is None:
            return
        if self._pending is not None:
            self._pending.args = None  # (dropped, if the thread has not started it)
            self._pending = None
        if self._ready < AHEAD_READY:
            self._skipped += 1
            if self._skipped < AHEAD_PROBE:
                return
        self._skipped = 0
        x0, y0 = start
        x1, y1 = target
        inputs = (_MODES[mode], float(x0), float(y0), float(x1), float(y1), panel_mass,
                  panel_length)
        bits = rng.bit_generator
        copy = self._copy
        if copy is None or type(copy) is not type(bits):
            copy = self._copy = type(bits)()
        before = copy.state = bits.state
        draws = _draws(self._params, np.random.Generator(copy))
        job = _Ahead(_exact(inputs), before, copy.state)
        job.args = (self._settings, *inputs, *draws, False, _NO_TRACE, job.result)
        self._pending = job
        _ahead_queue().put(job)

    def _take(self, job: _Ahead, inputs: tuple[Any, ...], rng: np.random.Generator | None
              ) -> bool:
        """Whether the action computed ahead is the one asked for and ready (then the
        generator is put where its draws left it; class docstring)."""
        if rng is None or job.key != _exact(inputs) or rng.bit_generator.state != job.before:
            job.args = None
            return False  # (not the action expected: says nothing of the thread)
        ready = job.done
        self._ready += AHEAD_WEIGHT * (ready - self._ready)
        if not ready:
            job.args = None
            return False
        if job.error is not None:
            raise job.error
        rng.bit_generator.state = job.after
        self.taken += 1
        return True


#: Python's switch interval [s] while a plant computes actions ahead (:func:`prompt_threads`).
AHEAD_SWITCH = 2e-4
#: The runner computes every expected action ahead while at least this moving share of
#: them was ready when asked for (weight :data:`AHEAD_WEIGHT` of the newest), and only one
#: in :data:`AHEAD_PROBE` otherwise.
AHEAD_READY = 0.5
AHEAD_WEIGHT = 1 / 16
AHEAD_PROBE = 16


class _Ahead:
    """An action computed ahead: its inputs as bytes (:func:`_exact`), the generator's
    state before and after its draws, the kernel's arguments (None once dropped), and, once
    ``done``, its status (or error) and result record."""

    __slots__ = ("key", "before", "after", "args", "done", "status", "error", "result")

    def __init__(self, key: bytes, before: Any, after: Any) -> None:
        self.key, self.before, self.after = key, before, after
        self.args: tuple[Any, ...] | None = None
        self.done = False
        self.status = 0
        self.error: BaseException | None = None
        self.result = np.empty(1, RESULT)


def _exact(inputs: tuple[Any, ...]) -> bytes:
    """``inputs`` (the mode and six floats) as bytes: equal only if equal bit for bit (0.0
    and -0.0 differ)."""
    return _INPUTS.pack(*inputs)


_INPUTS = struct.Struct("<q6d")
_AHEAD: queue.SimpleQueue | None = None


def _ahead_queue() -> queue.SimpleQueue:
    """The queue of the thread that computes actions ahead (one for the process: on a
    machine of two cores the simulation's own thread and it use both), started at first
    use."""
    global _AHEAD
    if _AHEAD is None:
        _AHEAD = queue.SimpleQueue()
        threading.Thread(target=_compute_ahead, args=(_AHEAD,), name="linesim-ahead",
                         daemon=True).start()
    return _AHEAD


def _compute_ahead(jobs: queue.SimpleQueue) -> None:
    kernel = K.run_drawn_action
    while True:
        job = jobs.get()
        args = job.args
        if args is None:
            continue  # dropped before it was started
        try:
            job.status = kernel(*args)
        except BaseException as exc:  # raised by the call that takes it
            job.error = exc
        job.done = True


@contextmanager
def prompt_threads(interval: float = AHEAD_SWITCH) -> Iterator[None]:
    """Let a thread that waits for the GIL have it within ``interval`` [s] (Python's switch
    interval, 5 ms by default: an action computed ahead has a millisecond or two to be
    ready); restored after."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(interval)
    try:
        yield
    finally:
        sys.setswitchinterval(old)


def _plan_failed(status: int, start: Any, target: Any, params: ControlParams) -> None:
    """Raise the error of a failed trajectory planning (kernel status ``status``)."""
    raise ValueError(
        f"trajectory planning failed (status {status}) for the move from {start!r} to "
        f"{target!r} with limits x={params.limits.x.as_tuple()}, "
        f"y={params.limits.y.as_tuple()}"
    )


#: The packed settings of the ControlParams seen last, by identity (a plant passes the same
#: few objects for every action; equal ones share :func:`pack_settings`'s cache).
_PACKED: dict[int, tuple[ControlParams, np.ndarray]] = {}


def _settings(params: ControlParams) -> np.ndarray:
    """:func:`pack_settings` of ``params``."""
    hit = _PACKED.get(id(params))
    if hit is not None and hit[0] is params:
        return hit[1]
    if len(_PACKED) >= 64:
        _PACKED.clear()
    packed = pack_settings(params)
    _PACKED[id(params)] = (params, packed)  # holds params: its id is not reused meanwhile
    return packed


_DEFAULT = ControlParams()
