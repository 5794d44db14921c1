"""The package claims Python >= 3.9 (`requires-python`, and the extension is built for the
stable ABI from 3.9: `abi3-py39`). CI runs Python 3.11 only, so this is the check for the
older ones: vermin (pinned in requirements-test.txt) finds the oldest Python each source
needs, and must find none newer than 3.9 in the package, the examples, the benchmarks and
these tests. It is a static check: it reads the syntax and the standard-library names used,
it does not run them on 3.9."""

import os
import subprocess
import sys

from conftest import ROOT


def test_every_python_source_runs_on_3_9():
    vermin = os.path.join(os.path.dirname(sys.executable), "vermin")
    r = subprocess.run(
        [vermin, "-t=3.9-", "--violations", "--no-tips", "--eval-annotations",
         "python/myolab", "python/tests", "python/bench", "examples/python"],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Minimum required versions: 3.9" in r.stdout, r.stdout
