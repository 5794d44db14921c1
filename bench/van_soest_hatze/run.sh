#!/usr/bin/env bash
# The van Soest-Hatze model against its authors' own integration, side by side in one run:
# the authors' scipy Radau (rtol 1e-6) on a 5-cycle SSC of rat 1, then myolab's criterion
# bench of the same recording (with its baseline), then the ratio. Needs ../shared/ beside
# the repository and a Python with numpy, scipy and pandas (PYTHON=…; installed into a
# temporary venv when not given).
set -euo pipefail
cd "$(dirname "$0")/../.."
shared="$(cd ../shared/data/reuvers-2025-rat-gm && pwd)"
rec="$shared/recordings/SSC/GMe1_SSC_PA01_1_OR.csv"
if [ -z "${PYTHON:-}" ]; then
    venv="$(mktemp -d)/venv"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet numpy scipy pandas
    PYTHON="$venv/bin/python"
fi
cargo build --release --locked -q
tmp="$(mktemp -d)"
printf '[model]\nkind = "van_soest_hatze"\n[model.parameters]\n' > "$tmp/m.toml"
"$PYTHON" -c "import json,sys; [print(f'{k} = {json.dumps(v)}') for k,v in json.load(open(sys.argv[1])).items()]" \
    "$shared/authors-model/parameters_IM.json" >> "$tmp/m.toml"
./target/release/myolab predict "$tmp/m.toml" "$rec" --column "force=fGM [N]" --out "$tmp/pred" > /dev/null
"$PYTHON" bench/van_soest_hatze/authors_radau.py "$shared" "$rec" "${REPEATS:-3}" "$tmp/pred/GMe1_SSC_PA01_1_OR.csv" | tee "$tmp/radau.txt"
cargo bench -p myolab-core --bench van_soest_hatze 2>&1 | tee "$tmp/bench.txt" | grep -E "steps|time:|^van|skipped"
radau=$(awk '/authors_radau_s/ {print $2}' "$tmp/radau.txt")
"$PYTHON" - "$tmp/bench.txt" "$radau" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
def median(name):
    m = re.search(name + r"\s+time:\s+\[\S+ \S+ (\S+) (\S+)", text)
    v, unit = float(m.group(1)), m.group(2)
    return v * {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}[unit]
base, vsh, radau = median("baseline_rk4_decay_1000_steps"), median("van_soest_hatze_rodas3_ssc_5_cycles"), float(sys.argv[2])
print(f"baseline {base*1e6:.2f} µs; myolab {vsh*1e3:.2f} ms = {vsh/base:.0f} baselines; authors' Radau {radau:.2f} s = {radau/base:.0f} baselines; Radau ÷ myolab = {radau/vsh:.0f}×")
PY
