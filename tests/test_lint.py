"""The workspace is ruff clean (lint and format), as the engineering standards ask."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

WORKSPACE = Path(__file__).resolve().parents[1]
PYTHON_DIRS = [d for d in ("src", "tests", "scripts", "bench") if (WORKSPACE / d).is_dir()]


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]], ids=["lint", "format"])
def test_ruff_clean(command: list[str]) -> None:
    ruff = shutil.which("ruff")
    assert ruff, "ruff is pinned in requirements.lock and must be on PATH"
    result = subprocess.run([ruff, *command, *PYTHON_DIRS], cwd=WORKSPACE, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
