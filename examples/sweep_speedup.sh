#!/bin/bash
# The --jobs speed-up of BENCHMARKS.md ("Sweeps"): the same four-case sweep
# with --jobs 1 and then --jobs 2, back to back, wall and user time of each,
# with the load average before and after (the machine may be shared).
#
#   examples/sweep_speedup.sh [SWEEP.toml] [JOBS]
#
# Environment: RAILKEC (default target/release/railkec).
set -euo pipefail
RAILKEC=${RAILKEC:-target/release/railkec}
sweep=${1:-scenarios/sweeps/bogie_friction.toml}
jobs=${2:-2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for j in 1 "$jobs"; do
    /usr/bin/time -f "jobs $j: %e s wall, %U s user, %M KB max RSS" \
        "$RAILKEC" sweep "$sweep" --out "$tmp/jobs$j" --jobs "$j" --no-plots 2>&1 | grep "^jobs $j:"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
