"""Reproduce the trajectory-generator figures of the thesis (3.10, 3.11, A.1) as PNG here.

    PYTHONPATH=. python experiments/thesis/motion.py
"""

from pathlib import Path

from linesim.figures import generate

if __name__ == "__main__":
    for path in generate(Path(__file__).parent, ["fig3_10", "fig3_11", "figA_1"], progress=True):
        print(path)
