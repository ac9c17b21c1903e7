"""From a panel side's patch list to the steps the robot executes (5.1, 2.4).

The zones of 5.1: a patch whose panel position ``x`` is below ``x_ho`` is done by XY-Table 1
alone, one above ``L - x_ho`` by XY-Table 2 alone, the rest coupled.  Handover Position 1 is
``(x_ho, y_{i-1})``, Handover Position 2 ``(L - x_ho, y_{i-1})`` and the Move-Out Position
``(L + x_lb21, y_cnv2)`` (5.1, Symbols chapter "Process logic control").
"""

from __future__ import annotations

from collections.abc import Sequence

from linesim.config import RobotConfig
from linesim.plant.robot import Mode, RobotJob, RobotStep


def zone_of(x: float, length: float, x_ho: float) -> Mode:
    """Which table(s) carry out a patch at panel position ``x`` (5.1)."""
    if x < x_ho:
        return "table1"
    if x > length - x_ho:
        return "table2"
    return "coupled"


def job_from_patches(
    panel: str,
    length: float,
    width: float,
    mass: float,
    patches: Sequence[tuple[float, float]],
    *,
    side: str = "top",
    x_ho: float = 0.375,
    cfg: RobotConfig | None = None,
) -> RobotJob:
    """A robot job that visits ``patches`` (panel coordinates [m]) in the given order.

    Raises ``ValueError`` naming the patch if the order leaves a zone and comes back
    (the state machines of 5.1 pass the zones once, table 1 - coupled - table 2).
    """
    cfg = cfg or RobotConfig()
    if not 2 * x_ho < length:
        raise ValueError(f"panel {panel}: x_ho = {x_ho} m leaves no coupled zone on a "
                         f"{length} m panel (needs 2 x_ho < L)")
    if not x_ho > cfg.x_lb21:
        raise ValueError(f"x_ho = {x_ho} m must exceed x_lb21 = {cfg.x_lb21} m so that "
                         "XY-Table 2 can clamp the panel at Handover Position 1")
    rank = {"table1": 0, "coupled": 1, "table2": 2}
    steps: list[RobotStep] = []
    y_prev = cfg.y_cnv1
    current = 0
    for k, (x_pi, y_pi) in enumerate(patches):
        if not (0.0 <= x_pi <= length and 0.0 <= y_pi <= width):
            raise ValueError(f"panel {panel}: patch {k} at ({x_pi}, {y_pi}) lies outside the "
                             f"{length} x {width} m panel")
        mode = zone_of(x_pi, length, x_ho)
        if rank[mode] < current:
            raise ValueError(f"panel {panel}: patch {k} at x = {x_pi} m belongs to {mode}, "
                             "but the order has already left that zone")
        while current < rank[mode]:
            steps.append(_handover(current, length, x_ho, y_prev))
            current += 1
        y_r = width - y_pi  # eq. (2.4) with rho-y = 0
        steps.append(RobotStep("patch", x_pi, y_r, mode, patch=k, panel_xy=(x_pi, y_pi)))
        y_prev = y_r
    while current < 2:
        steps.append(_handover(current, length, x_ho, y_prev))
        current += 1
    steps.append(RobotStep("move_out", length + cfg.x_lb21, cfg.y_cnv2, "table2"))
    return RobotJob(panel, side, length, width, mass, tuple(steps))


def _handover(zone: int, length: float, x_ho: float, y_prev: float) -> RobotStep:
    if zone == 0:
        return RobotStep("ho1", x_ho, y_prev, "table1")
    return RobotStep("ho2", length - x_ho, y_prev, "coupled")
