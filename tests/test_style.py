"""The code's own rules: ruff lint and format, run as part of the suite."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("args", [["check"], ["format", "--check"]])
def test_ruff(args):
    if importlib.util.find_spec("ruff") is None:
        pytest.skip("ruff is not installed (pip install 'bodyexp[test]')")
    cmd = [sys.executable, "-m", "ruff", *args, "src", "tests", "benchmarks", "examples"]
    proc = subprocess.run(cmd, cwd=ROOT,
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
