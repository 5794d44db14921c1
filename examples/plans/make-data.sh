#!/usr/bin/env bash
# Regenerate the ready plans' simulated recordings from experiments/ (not real data).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
for e in "$here"/experiments/*.toml; do
  n="$(basename "$e" .toml)"
  cargo run --release --quiet -- simulate "$e" --out "$here/data/$n.csv" > /dev/null
done
