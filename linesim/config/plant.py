"""The YAML layout of a whole patching plant (thesis 2.3, Figure 2.4) and its parameters.

A layout names the stations in the order panels pass them: an inbound storage / panel
source (IS), the defect scanner (DS) with panel analysis, the wood knowledge repository
(KR) with the optimisation stack, the buffer storage (BS) that schedules panels to lines,
and one or more patching lines.  A line is a fingerprinter (FP + IP) followed by a sequence
of robots and turners (the envisaged plant: robot (top) - turner - robot (bottom)); finished
panels go to the outbound storage (OS), failures to rework or reject.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from linesim.config._base import Model
from linesim.config.motion import RobotLimits
from linesim.config.panels import PanelGeneratorConfig
from linesim.config.path import ProgramConfig
from linesim.config.robot import Fidelity, RobotConfig

# --- faults and bad days (issue #8) ---------------------------------------------------
# The thesis gives no failure data for the plant; every default below is an assumption,
# and every fault is off unless a layout switches it on.

Distribution = Literal["exponential", "lognormal", "constant"]


class BreakdownConfig(Model):
    """Breakdowns of one station: time to failure and time to repair (MTBF, MTTR).

    Times to failure run on the clock from the end of the previous repair (a failure
    that falls into a break is deferred to the break's end); a failure pre-empts the
    station at its next safe point (between actions, see :mod:`linesim.plant.faults`).
    Lognormal draws have the given mean and coefficient of variation.
    """

    # assumption: about one stop per shift of 15 minutes (the thesis gives no data)
    mtbf: float = Field(8.0, gt=0, description="[h] mean time between failures (assumption)")
    mttr: float = Field(0.25, gt=0, description="[h] mean time to repair (assumption)")
    ttf: Distribution = Field("exponential", description="time-to-failure distribution")
    ttr: Distribution = Field("exponential", description="time-to-repair distribution")
    ttf_cv: float = Field(1.0, gt=0, description="coefficient of variation (lognormal)")
    ttr_cv: float = Field(1.0, gt=0, description="coefficient of variation (lognormal)")


class BreakConfig(Model):
    """One break of the shift calendar, in hours from the start of the shift."""

    start: float = Field(ge=0, description="[h] from shift start")
    duration: float = Field(gt=0, description="[h]")


class CalendarConfig(Model):
    """A shift calendar: breaks repeating every ``shift_hours`` (none by default)."""

    shift_hours: float = Field(8.0, gt=0, description="[h] shift length (DESIGN: 8 h shift)")
    breaks: list[BreakConfig] = Field(default_factory=list)

    @model_validator(mode="after")
    def _inside(self) -> CalendarConfig:
        spans = sorted((b.start, b.start + b.duration) for b in self.breaks)
        for a, b in zip(spans, spans[1:], strict=False):
            if b[0] < a[1]:
                raise ValueError(f"breaks overlap: {a} h and {b} h (from shift start)")
        for a, b in spans:
            if b > self.shift_hours:
                raise ValueError(f"break ({a}, {b - a}) h ends at {b} h, after the shift of "
                                 f"shift_hours = {self.shift_hours} h")
        return self


class StationFaults(Model):
    """Faults of one station: breakdowns, and its own break calendar (None: the plant's)."""

    breakdowns: BreakdownConfig | None = None
    calendar: CalendarConfig | None = Field(
        None, description="breaks of this station; None uses the plant-wide calendar")


class SourceConfig(Model):
    """Inbound storage: where the raw panels come from."""

    kind: Literal["synthetic", "file"] = "synthetic"
    path: str | None = Field(None, description="JSON Lines / GeoJSON panel file (kind: file)")
    # "stock": every panel is in the inbound storage at t = 0 (the scanner pulls at its
    # cycle); "rate": panels arrive as a Poisson stream of ``rate`` panels per hour.
    arrival: Literal["stock", "rate"] = "stock"
    rate: float = Field(600.0, gt=0, description="arrivals per hour (arrival: rate)")
    # Synthetic panels to generate; None sizes the stock to the scanner's capacity over the
    # horizon (it never runs dry).  A panel file is used as it is.
    count: int | None = Field(None, ge=1)
    generator: PanelGeneratorConfig = Field(default_factory=PanelGeneratorConfig)
    # Share of panels whose scanner data is corrupt (a fault of issue #8; 0 by default).
    corrupt_share: float = Field(0.0, ge=0, le=1)

    @model_validator(mode="after")
    def _file_needs_path(self) -> SourceConfig:
        if self.kind == "file" and not self.path:
            raise ValueError("source.kind 'file' needs source.path")
        return self


class ScannerConfig(Model):
    """Defect scanner and panel analysis (2.3): one panel per cycle, both sides."""

    # 3: "The panels are scanned for defects at a rate of approximately 0.2 Hz".
    cycle: float = Field(5.0, gt=0, description="scan cycle [s] (3: 0.2 Hz)")
    faults: StationFaults = Field(default_factory=StationFaults)


class RepositoryConfig(Model):
    """Wood knowledge repository (2.3): a real SQLite database and the optimisation stack."""

    path: str | None = Field(None, description="SQLite file; None puts it in the run's folder")
    in_memory: bool = Field(False, description="keep the repository in memory only")
    # "modelled": deterministic compute time base + per_defect * defects + per_patch *
    # patches per side (assumption, fitted to the thesis's 0.07 s / 0.22 s placements, 3.1.3);
    # "measured": the wall time the stack took on this machine.
    compute: Literal["modelled", "measured"] = "modelled"
    base_time: float = Field(0.05, ge=0, description="[s] per side (modelled)")
    per_defect_time: float = Field(0.01, ge=0, description="[s] per defect (modelled)")
    per_patch_time: float = Field(0.02, ge=0, description="[s] per patch (modelled)")
    # 3: "there is a time slot of 5 s to execute all three algorithms twice".
    budget: float = Field(5.0, gt=0, description="[s] for both sides' programs (3)")
    workers: int = Field(0, ge=0, description="processes computing programs; 0 = cores")


SchedulingPolicy = Literal["fifo", "spt", "least_loaded", "balance"]


class BufferConfig(Model):
    """Buffer storage (2.3): capacity and the scheduling of panels to lines."""

    capacity: int = Field(40, ge=1, description="panels; a full buffer blocks the scanner")
    # 2.3: "the buffer storage provides the possibility for panel scheduling to maximize
    # capacity utilization of the robots".  fifo: oldest first; spt: shortest predicted
    # processing time first; least_loaded: the panel goes to the line with the least
    # predicted outstanding work; balance: a line that is ahead of the mean predicted load
    # takes short panels, one behind takes long ones (balancing predicted work).
    policy: SchedulingPolicy = "fifo"
    transfer_time: float = Field(4.0, ge=0, description="[s] scanner -> buffer (assumption)")


class FingerprinterConfig(Model):
    """Panel fingerprinter (camera FP + image processing IP, 2.3)."""

    t_identify: float = Field(2.0, gt=0, description="[s] per identification (assumption)")
    p_fail: float = Field(0.0, ge=0, le=1, description="probability an identification fails")
    on_fail: Literal["retry", "rework", "reject"] = "retry"
    retries: int = Field(1, ge=0, description="retries before the panel goes to rework")
    faults: StationFaults = Field(default_factory=StationFaults)


class RobotStation(Model):
    kind: Literal["robot"] = "robot"
    side: Literal["top", "bottom"] = "top"
    robot: RobotConfig | None = Field(None, description="overrides the line's robot config")
    faults: StationFaults = Field(default_factory=StationFaults)


class TurnerStation(Model):
    kind: Literal["turner"] = "turner"
    t_turn: float = Field(8.0, gt=0, description="[s] to turn a panel (assumption)")
    faults: StationFaults = Field(default_factory=StationFaults)


Station = Annotated[RobotStation | TurnerStation, Field(discriminator="kind")]


class LineConfig(Model):
    """One patching line: fingerprinter, then robots and turners in sequence."""

    name: str = Field("line", min_length=1)
    count: int = Field(1, ge=1, description="identical lines of this kind")
    fingerprinter: FingerprinterConfig = Field(default_factory=FingerprinterConfig)
    stations: list[Station] = Field(
        default_factory=lambda: [RobotStation(side="top")], min_length=1
    )
    robot: RobotConfig = Field(default_factory=RobotConfig)
    # transfer between consecutive stations of the line [s] (conveyors; assumption)
    transfer_time: float = Field(3.0, ge=0)

    @model_validator(mode="after")
    def _stations(self) -> LineConfig:
        if not any(isinstance(s, RobotStation) for s in self.stations):
            raise ValueError(f"line {self.name!r} has no robot")
        if isinstance(self.stations[0], TurnerStation):
            raise ValueError(f"line {self.name!r} starts with a turner; a robot must come first")
        sides = [s.side for s in self.stations if isinstance(s, RobotStation)]
        if len(set(sides)) != len(sides):
            raise ValueError(f"line {self.name!r} patches a side twice: {sides}")
        return self


#: The per-side optimisation stack (3): the program settings, which hold the placement
#: (3.1) and path-planning (3.2) settings.
OptimizerConfig = ProgramConfig


class HorizonConfig(Model):
    hours: float | None = Field(8.0, gt=0, description="simulated shift length [h]")
    panels: int | None = Field(None, ge=1, description="stop after this many panels")
    warmup: float = Field(0.5, ge=0, description="[h] excluded from the KPIs")


class PlantLayout(Model):
    """A whole plant: stations, parameters, horizon and seed."""

    kind: Literal["plant"] = "plant"
    name: str = Field("plant", min_length=1)
    description: str = ""
    seed: int = Field(0, ge=0)
    fidelity: Fidelity = "kinematic"
    horizon: HorizonConfig = Field(default_factory=HorizonConfig)
    source: SourceConfig = Field(default_factory=SourceConfig)
    scanner: ScannerConfig = Field(default_factory=ScannerConfig)
    repository: RepositoryConfig = Field(default_factory=RepositoryConfig)
    buffer: BufferConfig = Field(default_factory=BufferConfig)
    optimizer: ProgramConfig = Field(default_factory=ProgramConfig)
    limits: RobotLimits = Field(default_factory=RobotLimits)
    lines: list[LineConfig] = Field(default_factory=lambda: [LineConfig()], min_length=1)
    # plant-wide shift calendar (breaks) for every station without its own (issue #8)
    calendar: CalendarConfig = Field(default_factory=CalendarConfig)

    @model_validator(mode="before")
    @classmethod
    def _share_limits(cls, data: Any) -> Any:
        """``limits`` (the robots' axis limits, chapter 6) also drive the programs' predicted
        durations: copy them to ``optimizer.limits`` unless that is given explicitly."""
        if isinstance(data, dict) and "limits" in data:
            opt = data.get("optimizer")
            if opt is None or (isinstance(opt, dict) and "limits" not in opt):
                data = {**data, "optimizer": {**(opt or {}), "limits": data["limits"]}}
        return data

    @model_validator(mode="after")
    def _check(self) -> PlantLayout:
        if self.optimizer.limits != self.limits:
            raise ValueError("optimizer.limits differ from limits; the programs' predicted "
                             "durations must use the robots' axis limits: set limits only")
        names = [ln.name for ln in self.lines]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"line names must be unique, repeated: {dup}")
        for ln in self.lines:
            robots = [ln.robot] + [s.robot for s in ln.stations
                                   if isinstance(s, RobotStation) and s.robot is not None]
            for r in robots:
                o = self.optimizer
                if (r.y_cnv1, r.y_cnv2, r.x_lb21) != (o.y_cnv1, o.y_cnv2, o.x_lb21):
                    raise ValueError(
                        f"line {ln.name!r}: robot y_cnv1/y_cnv2/x_lb21 = "
                        f"{(r.y_cnv1, r.y_cnv2, r.x_lb21)} differ from the optimizer's "
                        f"{(o.y_cnv1, o.y_cnv2, o.x_lb21)}; programs are computed once per "
                        "panel, so all robots must share this geometry")
        if self.horizon.hours is None and self.horizon.panels is None:
            raise ValueError("horizon needs hours or panels")
        return self
