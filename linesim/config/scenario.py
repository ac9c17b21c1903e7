"""A single-robot scenario: panels with explicit patch lists on Conveyor 1 (5.2.2)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from linesim.config._base import Model
from linesim.config.robot import RobotConfig


class ScenarioPanel(Model):
    """A panel of a robot scenario: dimensions [m], mass [kg], patches in panel coordinates."""

    id: str = Field(min_length=1)
    length: float = Field(gt=0, description="L [m]")
    width: float = Field(0.515, gt=0, description="W [m] (2.1: 0.510 - 0.520)")
    mass: float = Field(10.0, gt=0, description="m_p [kg] (Symbols: nominal 10 kg)")
    side: Literal["top", "bottom"] = "top"
    # each patch (x, y) in panel coordinates, visited in the given order
    patches: list[tuple[float, float]] = Field(default_factory=list)


class RobotScenario(Model):
    """The thesis's simulation scenario of 5.2.2, or any like it."""

    kind: Literal["robot"] = "robot"
    description: str = ""
    x_ho: float = Field(0.375, gt=0, description="handover position [m] (Fig. 3.9: 0.375)")
    seed: int = Field(0, ge=0)
    robot: RobotConfig = Field(default_factory=RobotConfig)
    panels: list[ScenarioPanel] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_ids(self) -> RobotScenario:
        ids = [p.id for p in self.panels]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise ValueError(f"panel ids must be unique, repeated: {dup}")
        return self
