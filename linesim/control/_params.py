"""The compiled positioning loop's inputs and outputs as numpy records (numba ``Record``).

The kernel (:mod:`._kernel`) reads its parameters by name, ``s.camera.delay``,
``s.limits.x.v_max``, from one record whose layout is *generated from the pydantic
models* of :mod:`linesim.config.control` (Ruckig's ``InputParameter`` as a struct): every
field of :class:`~linesim.config.control.ControlParams` and of its sections (table,
friction, actuator, slip, camera, controller, action, lateral coupling, limits) becomes a
field of :data:`SETTINGS` of the same name and nesting, so a parameter added to a model
reaches the kernel with no index to number by hand.  Field types map as:

=================================  ===========================================
model field                        record field
=================================  ===========================================
``float``                          ``float64``
``int``                            ``int64``
``bool``                           ``bool``
``Literal["a", "b", ...]``         ``int8``: the index of the value in the
                                   Literal (:func:`literal_code`)
``tuple[float, ...]`` of length n  ``float64`` subarray of shape ``(n,)``
a nested model                     a nested record
=================================  ===========================================

Any other type is an error at import (naming the model and the field), so a new kind of
field cannot be left out silently.  Beside the model fields, :data:`SETTINGS` holds the
section ``derived``: quantities the kernel needs that follow from several fields by the
formulas of 5.2.1 and 6.1 (the friction coefficients in translational units, the inertia
seen at the belt, the limits of the commands, the encoder steps), computed once in
:func:`pack_settings`.

Per action, :data:`ACTION` holds the inputs of one call (mode, start and goal, the panel,
the draws of the caller's generator: breakaway level, slip gains and noise per table in
:data:`TABLE`, the camera clock phase and the lost-sample stream), :data:`RESULT` the
outcome and :data:`TRACE` one row of the optional 1 ms trace.
"""

from __future__ import annotations

from functools import cache, lru_cache
from typing import Annotated, Any, Literal, get_args, get_origin

import numpy as np
from numba import njit
from pydantic import BaseModel

from linesim.config.control import ControlParams
from linesim.control.friction import belt_coefficients, slide_coefficients

__all__ = [
    "ACTION",
    "DERIVED",
    "RESULT",
    "SETTINGS",
    "TABLE",
    "TRACE",
    "TRACE_COLUMNS",
    "literal_code",
    "model_dtype",
    "pack_action",
    "pack_model",
    "pack_settings",
]


def _unwrap(annotation: Any) -> Any:
    """The type under ``Annotated[...]`` (bounds live in the metadata, not the type)."""
    while get_origin(annotation) is Annotated:
        annotation = get_args(annotation)[0]
    return annotation


def _field_dtype(owner: type[BaseModel], name: str, annotation: Any) -> Any:
    """The record field type of one model field (see the module's table)."""
    ann = _unwrap(annotation)
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return model_dtype(ann)
    if ann is bool:
        return np.bool_
    if ann is int:
        return np.int64
    if ann is float:
        return np.float64
    origin = get_origin(ann)
    if origin is Literal:
        values = get_args(ann)
        if len(values) <= 127 and all(isinstance(v, str) for v in values):
            return np.int8
    if origin is tuple:
        items = [_unwrap(a) for a in get_args(ann)]
        if items and Ellipsis not in items and all(a is float for a in items):
            return (np.float64, (len(items),))
    raise TypeError(
        f"{owner.__name__}.{name}: a field of type {annotation!r} has no record "
        "representation (float, int, bool, a Literal of strings, a tuple of floats or a "
        "nested model); extend linesim.control._params to pass it to the kernel"
    )


def _model_fields(model: type[BaseModel]) -> list[tuple[str, Any]]:
    return [(name, _field_dtype(model, name, info.annotation))
            for name, info in model.model_fields.items()]


@cache
def model_dtype(model: type[BaseModel]) -> np.dtype:
    """The record type of ``model``: one field per model field, by name, in declaration
    order (nested models as nested records)."""
    return np.dtype(_model_fields(model), align=True)


def literal_code(model: type[BaseModel], name: str, value: str) -> int:
    """The record code of the Literal ``value`` of ``model.name``: its index among the
    Literal's values (``literal_code(BeltFriction, "model", "viscous") == 1``)."""
    values = get_args(_unwrap(model.model_fields[name].annotation))
    return values.index(value)


def pack_model(model: BaseModel, rec: Any) -> None:
    """Write every field of ``model`` into the record ``rec`` of :func:`model_dtype`."""
    cls = type(model)
    for name, info in cls.model_fields.items():
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            pack_model(value, rec[name])
        elif get_origin(_unwrap(info.annotation)) is Literal:
            rec[name] = literal_code(cls, name, value)
        else:
            rec[name] = value


#: Positioning modes (``ACTION.mode``): a table alone, both coupled through the panel, an
#: empty table's lateral move (5.2.1).
MODE_TABLE1 = 0
MODE_TABLE2 = 1
MODE_COUPLED = 2
MODE_EMPTY1 = 3
MODE_EMPTY2 = 4

#: Quantities of the kernel that follow from several model fields (5.2.1, 6.1, ch. 6).
DERIVED = np.dtype([
    ("inertia_at_belt", np.float64),  # J / r_r^2 [kg], one drivetrain seen at the belt
    ("torque_limit", np.float64),  # torque_limit_ratio M_n [N m]
    ("force_limit", np.float64),  # force_limit_ratio F_n [N]
    ("encoder_step_x", np.float64),  # 1 / rho_xr [m]
    ("encoder_step_y", np.float64),  # 1 / rho_yr [m]
    ("slip_cap", np.float64),  # eps cap max_slip / p [m] (SlipParams)
    # (F_s, F_c, v_s, d) [N, N, m/s, N s/m] of a belt drivetrain (friction.belt_coefficients)
    ("belt_normal", np.float64, (4,)),  # at breakaway_ratio
    ("belt_high", np.float64, (4,)),  # at breakaway_ratio_high
    ("slide", np.float64, (4,)),  # of a slide (friction.slide_coefficients)
], align=True)

#: Every parameter of the kernel that is the same for all actions of one ControlParams.
SETTINGS = np.dtype(_model_fields(ControlParams) + [("derived", DERIVED)], align=True)

#: Per-table inputs of one action, drawn from the caller's generator (rows: table 1, 2).
TABLE = np.dtype([
    ("breakaway", np.float64),  # breakaway force F_s [N]
    ("coulomb", np.float64),  # Coulomb force F_c [N]
    ("viscous", np.float64),  # viscous coefficient d [N s/m]
    ("gain_accel", np.float64),  # slip gain while accelerating [s]
    ("gain_brake", np.float64),  # slip gain while braking [s]
    ("noise_weight", np.float64, (3,)),  # band-limited slip noise: weights [1]
    ("noise_omega", np.float64, (3,)),  # angular frequencies [rad/s]
    ("noise_phase", np.float64, (3,)),  # phases [rad]
], align=True)

#: The inputs of one action.
ACTION = np.dtype([
    ("mode", np.int64),  # MODE_*
    ("x_start", np.float64),  # [m] panel front end (belt position for an empty table)
    ("y_start", np.float64),  # [m]
    ("x_goal", np.float64),  # [m]
    ("y_goal", np.float64),  # [m]
    ("panel_mass", np.float64),  # m_p [kg]
    ("panel_length", np.float64),  # L [m]
    ("slip_load", np.float64),  # m_p / (m_ref p n_belts) [1] (SlipParams)
    ("camera_phase", np.float64),  # first camera sample instant [s]
    ("camera_dropout", np.float64),  # probability that a sample is lost (0: none)
    ("camera_seed", np.uint64),  # seed of the lost-sample draws
    ("tables", TABLE, (2,)),
], align=True)

#: The outcome of one action (see :class:`linesim.control.PositioningResult`).
RESULT = np.dtype([
    ("duration", np.float64),
    ("error_x", np.float64),
    ("error_y", np.float64),
    ("updates", np.int64),
    ("peak_torque_ratio", np.float64),
    ("peak_force_ratio", np.float64),
    ("steps", np.int64),
    ("confirmed", np.bool_),
    ("trajectory_time", np.float64),  # end of the initial trajectories, max(T_x, T_y) [s]
    ("positioned_time", np.float64),  # when the action was known positioned [s]
    ("rows", np.int64),  # trace rows written
], align=True)

#: The columns of the 1 ms trace, in order.
TRACE_COLUMNS = (
    "t", "x_t", "v_t", "a_t", "y_t", "vy_t", "ay_t",
    "x_r1", "x_r2", "v_r1", "v_r2", "x_p", "v_p",
    "y_r1", "y_r2", "vy_r1", "vy_r2", "y_p",
    "M_r1", "M_r2", "F_r1", "F_r2", "eps_x1", "eps_x2",
    "camera_sample", "camera_used", "updated", "x_target", "y_target",
)
#: One row of the trace (all float64; ``updated`` is 1.0 at a trajectory update).
TRACE = np.dtype([(c, np.float64) for c in TRACE_COLUMNS])


@lru_cache(maxsize=64)
def pack_settings(params: ControlParams) -> np.ndarray:
    """``params`` as the kernel's settings: a read-only 1-element :data:`SETTINGS` array."""
    arr = np.zeros(1, SETTINGS)
    rec = arr[0]
    pack_model(params, rec)
    tb, fr, ac, sl, c = params.table, params.friction_x, params.actuator, params.slip, (
        params.controller)
    d = rec["derived"]
    d["inertia_at_belt"] = tb.inertia_x / tb.belt_radius**2
    d["torque_limit"] = ac.torque_limit_ratio * ac.nominal_torque
    d["force_limit"] = ac.force_limit_ratio * ac.nominal_force
    d["encoder_step_x"] = 1.0 / c.encoder_resolution_x
    d["encoder_step_y"] = 1.0 / c.encoder_resolution_y
    d["slip_cap"] = sl.max_slip / sl.clamping_pressure
    d["belt_normal"] = belt_coefficients(fr, tb, ac, fr.breakaway_ratio)
    d["belt_high"] = belt_coefficients(fr, tb, ac, fr.breakaway_ratio_high)
    d["slide"] = slide_coefficients(params.friction_y)
    arr.flags.writeable = False
    return arr


#: Bounds of the per-action draws of the slip noise (:class:`SlipParams`): angular
#: frequencies uniform in 0.5-5 Hz, phases uniform in [0, 2 pi) (assumption).
NOISE_OMEGA = (2 * np.pi * 0.5, 2 * np.pi * 5.0)
NOISE_PHASE = (0.0, 2 * np.pi)
#: Normal draws per action: the lognormal slip gains (2 tables x accelerating, braking)
#: and the noise weights (2 tables x 3).
N_NORMAL = 10
#: Uniform draws per action: the noise frequencies and phases (2 x 3 each), and the camera
#: clock's phase when it is random.
N_UNIFORM = 12


@njit(cache=True)
def pack_action(settings, action, mode: int, x_start: float, y_start: float, x_goal: float,
                y_goal: float, panel_mass: float, panel_length: float, drawn: bool, high_draw,
                gains, normals, uniforms, seed: np.uint64) -> None:
    """Fill the 1-element :data:`ACTION` array ``action`` from the inputs of one action, the
    settings (a 1-element :data:`SETTINGS` array) and the caller's draws (``drawn``;
    otherwise the nominal values: the normal breakaway, the nominal slip gains, no noise,
    the camera clock at phase 0, no lost samples).

    The draws, made by the caller in this order from its generator: ``high_draw`` (2
    uniforms: the high breakaway with ``friction_x.high_breakaway_probability`` per table,
    6.1), ``gains`` (the lognormal gain factors ``exp(variation N)`` of the first 4
    normals), ``normals`` (:data:`N_NORMAL`: the last 6, divided by sqrt(3), are the slip
    noise's weights), ``uniforms`` (:data:`N_UNIFORM`: its frequencies and phases, ``lo +
    (hi - lo) u`` as numpy's ``uniform(lo, hi)``; one more for a random camera phase in
    ``[0, camera.sample_time)``), ``seed`` of the lost-sample stream (used when
    ``camera.dropout > 0``).
    """
    s = settings[0]
    a = action[0]
    sl, fr, cam, der = s.slip, s.friction_x, s.camera, s.derived
    coupled = mode == MODE_COUPLED
    a.mode = mode
    a.x_start = x_start
    a.y_start = y_start
    a.x_goal = x_goal
    a.y_goal = y_goal
    a.panel_mass = panel_mass
    a.panel_length = panel_length
    a.slip_load = panel_mass / (sl.reference_mass * sl.clamping_pressure * (2 if coupled else 1))
    a.camera_phase = 0.0
    a.camera_dropout = 0.0
    a.camera_seed = 0
    w_lo, w_hi = NOISE_OMEGA
    p_lo, p_hi = NOISE_PHASE
    root3 = np.sqrt(3.0)
    for i in range(2):
        t = a.tables[i]
        high = drawn and high_draw[i] < fr.high_breakaway_probability
        f = der.belt_high if high else der.belt_normal
        scale = fr.table2_scale if i == 1 else 1.0
        t.breakaway = f[0] * scale
        t.coulomb = f[1] * scale
        t.viscous = f[3] * scale
        # one panel clamped by both belts slips against both alike (the belts run at the
        # same speed, 6.2); only the band-limited noise differs between them
        g = 0 if coupled else i
        t.gain_accel = sl.gain_accel * (gains[2 * g] if drawn else 1.0)
        t.gain_brake = sl.gain_brake * (gains[2 * g + 1] if drawn else 1.0)
        for k in range(3):
            if drawn:
                t.noise_weight[k] = normals[4 + 3 * i + k] / root3
                t.noise_omega[k] = w_lo + (w_hi - w_lo) * uniforms[3 * i + k]
                t.noise_phase[k] = p_lo + (p_hi - p_lo) * uniforms[6 + 3 * i + k]
            else:
                t.noise_weight[k] = 0.0
                t.noise_omega[k] = 0.0
                t.noise_phase[k] = 0.0
    if drawn:
        if uniforms.shape[0] > N_UNIFORM:
            a.camera_phase = 0.0 + (cam.sample_time - 0.0) * uniforms[N_UNIFORM]
        if cam.dropout > 0.0:
            # drawn only when the fault is on, so fault-free runs keep their random streams
            a.camera_dropout = cam.dropout
            a.camera_seed = seed
