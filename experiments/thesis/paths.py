"""Regenerate the path-planning figures (thesis 3.5, 3.7, 3.8, 3.9) into this folder.

Run: ``PYTHONPATH=. python experiments/thesis/paths.py``
"""

from pathlib import Path

from linesim.figures import generate

if __name__ == "__main__":
    for p in generate(
        Path(__file__).parent, ["fig3_5", "fig3_7", "fig3_9", "fig3_8"], progress=True
    ):
        print(p)
