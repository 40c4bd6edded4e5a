#!/usr/bin/env bash
# Reproduces the paper's Figs. 4a-f and 5a-f and the table of every figure it states into
# reports/paper/ (PNG figures and README.md), from the two nominal scenarios: `tethermc paper`.
#
# The debug profile is the default: the two nominal runs and the twelve figures take about a
# second even unoptimised, while a release build of tethermc (polars) takes about 20 minutes.
# Both profiles give the same numbers. Pass --release to use a release build anyway.
#
#   scripts/reproduce-paper.sh [--release]
#
# `cargo test --test paper` fails when reports/paper/README.md differs from what the code
# computes: run this script and commit reports/paper/ after changing the physics.
set -euo pipefail
cd "$(dirname "$0")/.."

profile=()
case "${1:-}" in
    "") ;;
    --release) profile=(--release) ;;
    *) echo "usage: $0 [--release]" >&2; exit 2 ;;
esac

# Generated, every file: start from an empty directory so no stale figure survives.
rm -rf reports/paper
cargo run --quiet ${profile[@]+"${profile[@]}"} -- paper --out reports/paper
