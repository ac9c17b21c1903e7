"""Regenerate the patch-placement figures of the thesis (3.1): Figures 3.1, 3.2, 3.3.

Run from the repository root: ``PYTHONPATH=$PWD python experiments/thesis/placement.py``;
the PNGs land beside this script.
"""

from pathlib import Path

from linesim.figures import generate

if __name__ == "__main__":
    for p in generate(Path(__file__).parent, ["fig3_1", "fig3_2", "fig3_3"], progress=True):
        print(p)
