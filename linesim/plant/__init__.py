"""SimPy processes of the plant: source, scanner, knowledge repository, buffer,
fingerprinter, patching robots (5.1), turners, storages."""

from linesim.plant.jobs import job_from_patches, job_from_program, zone_of
from linesim.plant.robot import (
    DeadlockError,
    Robot,
    RobotJob,
    RobotRun,
    RobotStep,
    Table1State,
    Table2State,
    simulate_robot,
    validate_steps,
)
from linesim.plant.scenario import run_robot_scenario, scenario_jobs
from linesim.plant.trace import panel_positions, sensor_signals

__all__ = [
    "DeadlockError", "Robot", "RobotJob", "RobotRun", "RobotStep", "Table1State",
    "Table2State", "job_from_patches", "job_from_program", "panel_positions", "run_robot_scenario",
    "scenario_jobs", "sensor_signals", "simulate_robot", "validate_steps", "zone_of",
]
