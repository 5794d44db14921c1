#!/usr/bin/env bash
# Writes OpenSim 4.6's pennated reference trajectories (sine_pennated, all three muscles) into
# crates/myolab-core/tests/reference/opensim/ with the shared generator's harness. By hand,
# not by CI: it needs the peers' virtual environment (network on first use). ~5 minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/peers-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q opensim==4.6 numpy
gen="${SHARED_GENERATOR:-../shared/reference/generator}"
out=crates/myolab-core/tests/reference/opensim
"$venv/bin/python" bench/peers/pennated_reference.py "$out" "$gen"
rm -rf "$out/.scratch"
