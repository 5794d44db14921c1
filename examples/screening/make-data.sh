#!/usr/bin/env bash
# Regenerate the screening example's recordings from the experiment files (simulated with
# the cat-soleus preset; not real data). Run from anywhere: bash examples/screening/make-data.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
for e in "$here"/experiments/*.toml; do
  n="$(basename "$e" .toml)"
  case "$n" in ref-*) dest=references ;; *) dest=trials ;; esac
  cargo run --release --quiet -- simulate "$e" --out "$here/$dest/$n.csv"
done
