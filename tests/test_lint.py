"""The code is ruff-clean under the rules of ``pyproject.toml`` ([tool.ruff]): unused
imports, undefined names, shadowed loop variables and the like fail the test run, not a
reader's review."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_is_clean():
    ruff = shutil.which("ruff")
    cmd = [ruff] if ruff else [sys.executable, "-m", "ruff"]
    if not ruff and subprocess.run(cmd + ["--version"], capture_output=True).returncode:
        pytest.fail("ruff is not installed: pip install -e '.[test]'")
    done = subprocess.run(cmd + ["check", "--no-cache", "linesim", "tests", "benchmarks",
                                 "experiments"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
