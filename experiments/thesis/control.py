"""Regenerate the chapter-6 figures of the positioning sub-simulation (linesim.control).

Run from the repository root:  PYTHONPATH=$PWD python experiments/thesis/control.py
Writes fig6_1, fig6_2, fig6_3, fig6_6, fig6_7, fig6_8 (PNG) next to this script.
"""

from pathlib import Path

from linesim.figures import generate

NAMES = ["fig6_1", "fig6_2", "fig6_3", "fig6_6", "fig6_7", "fig6_8"]

if __name__ == "__main__":
    for path in generate(Path(__file__).parent, NAMES, progress=True):
        print(path)
