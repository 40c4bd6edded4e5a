#!/usr/bin/env bash
# Regenerates one of the reference pages kept in reports/ from the code:
#   paper        reports/paper/: the paper's Figs. 4a-f and 5a-f and the table of every figure
#                it states, from the two nominal scenarios (`tethermc paper`), about 1 s;
#   environment  reports/environment/: the micro-g budget of the real environment and the
#                Station-to-lab transmissibility (`tethermc environment`), about 10 s;
#   variable-g   reports/variable-g/: the crawler's default profile under exact gravity and the
#                results of the shipped crawl campaigns, each run whole when its file is in
#                campaigns/ (`tethermc variable-g`), a second or so plus the campaigns' time.
#
# The debug profile is the default: the runs take seconds even unoptimised, while a release
# build of tethermc (polars) takes about 20 minutes. Both profiles give the same numbers. Pass
# --release to use a release build anyway.
#
#   scripts/reproduce-page.sh paper|environment|variable-g [--release]
#
# `cargo test --test paper` (`--test environment`, `--test variable_g`) fails when the committed
# README.md differs from what the code computes: run this script and commit the page after
# changing the physics (or a shipped crawl campaign).
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { echo "usage: $0 paper|environment|variable-g [--release]" >&2; exit 2; }
case "${1:-}" in
    paper|environment|variable-g) page=$1 ;;
    *) usage ;;
esac
profile=()
case "${2:-}" in
    "") ;;
    --release) profile=(--release) ;;
    *) usage ;;
esac

# Generated, every file: start from an empty directory so no stale figure survives.
rm -rf "reports/$page"
cargo run --quiet ${profile[@]+"${profile[@]}"} -- "$page" --out "reports/$page"
