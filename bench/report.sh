#!/usr/bin/env bash
# Print the latest criterion estimates of the `simulate` bench as a markdown table:
# median time per simulated second, times faster than real time, and ratio to the baseline
# measured in the same run. Run `cargo bench -p myolab-core --bench simulate` first.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 - <<'PY'
import json, glob, os
rows = {}
for f in glob.glob("target/criterion/one_simulated_second/*/new/estimates.json"):
    name = f.split("/")[3]
    rows[name] = json.load(open(f))["median"]["point_estimate"]  # ns
base = rows.get("baseline_rk4_decay_1000_steps")
print("| benchmark (1 simulated s, 1 kHz output) | median | × real time | ÷ baseline |")
print("|---|---|---|---|")
for name in sorted(rows, key=lambda n: (n != "baseline_rk4_decay_1000_steps", n)):
    ns = rows[name]
    us = ns / 1e3
    print(f"| `{name}` | {us:,.1f} µs | {1e9/ns:,.0f} | {ns/base:.1f} |")
PY
