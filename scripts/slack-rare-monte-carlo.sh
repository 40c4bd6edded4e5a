#!/usr/bin/env bash
# The tether's reliability check: campaigns/slack-rare.toml by subset simulation, and the same
# dispersions by plain Monte Carlo, 10^6 cases (release build: about an hour on 2 cores), for
# reports/reliability/slack-rare.md. Usage: scripts/slack-rare-monte-carlo.sh [TETHERMC] [OUT]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/tethermc}
out=${2:-/tmp/slack-rare-check}
mkdir -p "$out"
# The Monte Carlo twin: same dispersions and criteria, 10^6 independent cases, no series.
sed -e 's/^name = "slack-rare"/name = "slack-rare-mc"/' \
    -e 's/^cases = 1000 .*/cases = 1000000/' \
    -e 's/^sampling = "subset"/sampling = "monte_carlo"/' \
    -e '/^\[reliability\]/,/^max_levels/d' \
    -e 's/^worst = 0/worst = 0\nseries_interval_s = 0/' \
    campaigns/slack-rare.toml > "$out/slack-rare-mc.toml"
/usr/bin/time -v "$bin" run campaigns/slack-rare.toml --out "$out/subset" --quiet 2> "$out/subset.time" || true
"$bin" reliability "$out/subset" | tee "$out/subset.txt"
/usr/bin/time -v "$bin" run "$out/slack-rare-mc.toml" --out "$out/mc" --quiet 2> "$out/mc.time" || true
"$bin" reliability "$out/mc" | tee "$out/mc.txt"
grep -h 'Elapsed' "$out/subset.time" "$out/mc.time"
