"""Regenerate Figures 6.4 and 6.5: the robot processing the 2 m panel of Figure 3.9 (6.3).

Writes fig6_4 and fig6_5 (PNG) next to this script.
Run: PYTHONPATH=$PWD python experiments/thesis/production.py
"""

from pathlib import Path

from linesim.figures import generate

NAMES = ["fig6_4", "fig6_5"]

if __name__ == "__main__":
    for path in generate(Path(__file__).parent, NAMES, progress=True):
        print(path)
