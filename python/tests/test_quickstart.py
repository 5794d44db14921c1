"""The quick-start example runs."""

import subprocess
import sys

from conftest import ROOT


def test_quickstart_runs():
    r = subprocess.run(
        [sys.executable, "examples/python/quickstart.py"], cwd=ROOT, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert "percent RMS" in r.stdout and "F_max" in r.stdout
