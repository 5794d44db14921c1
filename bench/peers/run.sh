#!/usr/bin/env bash
# Side-by-side timing of myolab against OpenSim 4.6 and MuJoCo 4.0.1 on the reference
# harness (shared/reference/README.md). Run by hand, not by CI: it makes a Python virtual
# environment in target/peers-venv, installs the peers from PyPI (network needed), times
# them and myolab in one run, and writes the table into BENCHMARKS.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/peers-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q opensim==4.6 mujoco==4.0.1 numpy
mkdir -p target/peers
ref=crates/myolab-core/tests/reference/opensim
cargo build --release -q -p myolab-core --example peers
"$venv/bin/python" bench/peers/peers.py "$ref" target/peers/peers.json
./target/release/examples/peers "$ref" target/peers/myolab.json
python3 bench/peers/table.py target/peers/peers.json target/peers/myolab.json BENCHMARKS.md
