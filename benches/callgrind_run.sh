#!/bin/sh
# Instructions of the simulation part of one `railkec run` (callgrind,
# independent of machine load), e.g. the bogie KEC figure of BENCHMARKS.md:
#   sh benches/callgrind_run.sh scenarios/bogie_r1000.toml
#   sh benches/callgrind_run.sh scenarios/bogie_r1000.toml --contact elastic-1
# Run from the workspace root; extra arguments go to `railkec run`. With
# CG_OUT=FILE the callgrind output is kept there (`callgrind_annotate FILE`
# gives the shares per function).
set -eu
cargo build --release -p railkec
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
    --toggle-collect='engine::sim::simulate_with_progress*' \
    target/release/railkec run "$@" --out "$tmp/run" --no-plots >/dev/null 2>"$tmp/log" || {
    cat "$tmp/log" >&2
    exit 1
}
if [ -n "${CG_OUT:-}" ]; then cp "$tmp/cg.out" "$CG_OUT"; fi
sed -n 's/^==[0-9]*== Collected : \([0-9]*\)$/instructions (simulation): \1/p' "$tmp/log"
