"""Regenerate Figures 5.3 and 5.4 of the robot's process logic control (linesim.plant.robot).

Run from the repository root:  PYTHONPATH=$PWD python experiments/thesis/robot.py
Writes fig5_3_robot_positions.png and fig5_4_robot_signals.png next to this script, from the
shipped scenario linesim/layouts/fig5_3.yaml (configs/fig5_3.yaml).
"""

from pathlib import Path

from linesim.figures import generate

NAMES = ["fig5_3", "fig5_4"]

if __name__ == "__main__":
    for path in generate(Path(__file__).parent, NAMES, progress=True):
        print(path)
