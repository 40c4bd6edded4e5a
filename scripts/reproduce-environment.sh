#!/usr/bin/env bash
# Writes reports/environment/ (README.md and transmissibility.png): the micro-g budget of the
# nominal station-keeping case under each perturbation of the environment alone and all
# together, and the transmissibility from the Station to the lab against its closed form:
# `tethermc environment`. About 10 s in the debug profile; --release for a release build.
#
#   scripts/reproduce-environment.sh [--release]
#
# `cargo test --test environment` fails when reports/environment/README.md differs from what
# the code computes: run this script and commit reports/environment/ after changing the physics.
set -euo pipefail
cd "$(dirname "$0")/.."

profile=()
case "${1:-}" in
    "") ;;
    --release) profile=(--release) ;;
    *) echo "usage: $0 [--release]" >&2; exit 2 ;;
esac

rm -rf reports/environment
cargo run --quiet ${profile[@]+"${profile[@]}"} -- environment --out reports/environment
