"""Measurements of the 1 ms loop: quantisation, the position-tracking camera and its delay
queue (4.2.2, 5.2.2, chapter 6; compiled helpers of :mod:`._kernel`).

The camera takes the panel's absolute x position every T_sv (when a camera sees the panel,
5.2.2), quantised to its resolution; the image processing delivers the sample T_dv later
(4.2.2).  Samples in flight wait in a first-in first-out queue of :data:`QUEUE` slots
(``T_dv <= 7 T_sv``, checked by :class:`~linesim.config.control.CameraParams`), held with the
camera's clock in one :data:`CAMERA` record.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Camera samples in flight at most (T_dv <= 7 T_sv, so 8 suffice).
QUEUE = 8

#: The camera's state within one action: its clock and the samples in flight.
CAMERA = np.dtype([
    ("next_sample", np.int64),  # controller step of the next image
    ("n_sample", np.int64),  # images so far (index of the lost-sample draws)
    ("head", np.int64),  # queue slot of the oldest sample in flight
    ("size", np.int64),  # samples in flight
    ("available", np.int64, (QUEUE,)),  # controller step from which each is delivered
    ("x_panel", np.float64, (QUEUE,)),  # measured panel position x_p [m] (quantised)
    ("x_belt", np.float64, (QUEUE,)),  # encoder position x_r at the capture [m]
    ("taken", np.float64, (QUEUE,)),  # capture time [s]
], align=True)


@njit(cache=True)
def quantise(x: float, step: float) -> float:
    """``x`` rounded to the nearest multiple of ``step`` (an encoder or the camera, ch. 6);
    ``step <= 0``: exact."""
    if step <= 0.0:
        return x
    return np.floor(x / step + 0.5) * step


@njit(cache=True)
def uniform_draw(seed: np.uint64, n: int) -> float:
    """A uniform [0, 1) draw for sample ``n`` of the stream ``seed`` (SplitMix64).

    A counter-based generator keeps the kernel pure: the draw depends only on the
    (seeded) parameters and the sample number, not on a global random state.
    """
    z = np.uint64(seed) + np.uint64(n + 1) * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def camera_sees(x_p: float, length: float, view_1, view_2) -> bool:
    """Whether a camera sees the panel of front end ``x_p`` and length ``length`` [m]: its
    extent ``[x_p - L, x_p]`` overlaps the x-range ``view_1`` or ``view_2`` (5.2.2)."""
    return ((x_p >= view_1[0] and x_p - length <= view_1[1])
            or (x_p >= view_2[0] and x_p - length <= view_2[1]))


@njit(cache=True)
def camera_start(cam, first_step: int) -> None:
    """Reset the camera state ``cam`` (:data:`CAMERA`): first image at ``first_step``."""
    cam.next_sample = first_step
    cam.n_sample = 0
    cam.head = 0
    cam.size = 0


@njit(cache=True)
def camera_take(cam, k: int, t: float, visible: bool, x_p: float, x_belt: float,
                resolution: float, dropout: float, seed: np.uint64, sample_steps: int,
                delay_steps: int) -> float:
    """The camera's tick at controller step ``k`` (time ``t``): on a sample instant, an
    image of the panel at ``x_p`` (quantised to ``resolution``) with the encoder's ``x_belt``
    is queued for delivery ``delay_steps`` later, unless no camera sees the panel, the
    sample is lost (probability ``dropout``, drawn from the stream ``seed``) or the queue is
    full.  Returns the measured position, NaN if no sample was queued."""
    if k != cam.next_sample:
        return np.nan
    cam.next_sample += sample_steps
    # a lost sample (a camera fault): the camera delivers nothing this tick
    lost = dropout > 0.0 and uniform_draw(seed, cam.n_sample) < dropout
    cam.n_sample += 1
    if visible and cam.size < QUEUE and not lost:
        slot = (cam.head + cam.size) % QUEUE
        cam.available[slot] = k + delay_steps
        cam.x_panel[slot] = quantise(x_p, resolution)
        cam.x_belt[slot] = x_belt
        cam.taken[slot] = t
        cam.size += 1
        return cam.x_panel[slot]
    return np.nan


@njit(cache=True)
def camera_ready(cam, k: int) -> bool:
    """Whether the oldest sample in flight is delivered at controller step ``k`` (T_dv)."""
    return cam.size > 0 and cam.available[cam.head] <= k


@njit(cache=True)
def camera_deliver(cam) -> tuple[float, float, float]:
    """Take the oldest sample out of the queue (:func:`camera_ready` first): ``(x_p
    measured, x_r at the capture, capture time)``."""
    h = cam.head
    out = (cam.x_panel[h], cam.x_belt[h], cam.taken[h])
    cam.head = (h + 1) % QUEUE
    cam.size -= 1
    return out
