"""Shared helpers: the repository root and the CLI built by `cargo test --workspace
--release` (or `cargo build --release`), against which every function is compared."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cli_path() -> Path:
    p = Path(os.environ.get("MYOLAB_CLI", ROOT / "target" / "release" / "myolab"))
    if not p.is_file():
        pytest.fail(f"{p}: the myolab CLI is not built (cargo build --release, or set MYOLAB_CLI)")
    return p


def run_cli(*args, check=True):
    """Run the CLI from the repository root; returns the completed process."""
    r = subprocess.run(
        [str(cli_path()), *map(str, args)], cwd=ROOT, capture_output=True, text=True
    )
    if check and r.returncode != 0:
        raise AssertionError(f"myolab {' '.join(map(str, args))} failed: {r.stderr}")
    return r


def cli_json(*args):
    return json.loads(run_cli(*args, "--json").stdout)


@pytest.fixture(autouse=True)
def in_root(monkeypatch):
    """Relative paths in the tests are the repository's, as in the CLI runs."""
    monkeypatch.chdir(ROOT)


@pytest.fixture(scope="session")
def ray_cluster():
    """A 2-CPU local Ray cluster, started once for every test that needs it. CI installs Ray
    (requirements-test.txt) and sets MYOLAB_REQUIRE_RAY, so that these tests cannot be
    skipped there."""
    if os.environ.get("MYOLAB_REQUIRE_RAY"):
        import ray
    else:
        ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()
