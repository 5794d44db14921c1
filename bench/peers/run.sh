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
# MuJoCo's own C loop (mj_step, no Python), with the shared generator's benchmark program,
# compiled against the wheel's libmujoco (needs gcc; skipped without it)
gen="${SHARED_GENERATOR:-../shared/reference/generator}"
rm -f target/peers/mj_c_*.json
if command -v gcc >/dev/null && [ -f "$gen/mj_bench.c" ]; then
  mj=$("$venv/bin/python" -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))')
  gcc -O2 -o target/peers/mj_bench "$gen/mj_bench.c" -I"$mj/include" -L"$mj" \
      -l:libmujoco.so.4.0.1 -Wl,-rpath,"$mj" -lm
  for sc in isostep sine; do
    target/peers/mj_bench "$gen/one_muscle.xml" "$sc" 0.001 5 1000000 > "target/peers/mj_c_$sc.json"
  done
fi
./target/release/examples/peers "$ref" target/peers/myolab.json
python3 bench/peers/table.py target/peers/peers.json target/peers/myolab.json BENCHMARKS.md target/peers
