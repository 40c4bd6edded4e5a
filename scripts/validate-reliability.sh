#!/usr/bin/env bash
# Repeats the reliability checks over many seeds and writes reports/reliability/README.md.
# Debug build: the checks are limit-state functions, not simulations (about a minute).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --quiet --example reliability_validation -- reports/reliability/README.md
