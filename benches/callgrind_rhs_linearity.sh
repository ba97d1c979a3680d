#!/bin/sh
# Instructions per engine RHS evaluation per vehicle for 1, 4 and 16 small
# vehicles (BENCHMARKS.md, "engine RHS cost linear in the number of
# vehicles"). Callgrind counts instructions, independent of machine load.
# The set-up cost is removed by differencing runs of K1 and K2 evaluations:
# per RHS = (Ir(K2) - Ir(K1)) / (K2 - K1).
# Usage: sh benches/callgrind_rhs_linearity.sh   (from the workspace root)
set -eu
cargo build --release -p railkec-benches --example rhs_fleet
bin=target/release/examples/rhs_fleet
k1=200
k2=1200
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
count() {
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bin" "$1" "$2" >/dev/null 2>"$tmp/log"
    sed -n 's/^==[0-9]*== Collected : \([0-9]*\)$/\1/p' "$tmp/log"
}
echo "vehicles  instructions/RHS  per vehicle"
for n in 1 4 16; do
    a=$(count "$n" "$k1")
    b=$(count "$n" "$k2")
    awk -v n="$n" -v a="$a" -v b="$b" -v k1="$k1" -v k2="$k2" \
        'BEGIN { r = (b - a) / (k2 - k1); printf "%8d  %16.0f  %11.0f\n", n, r, r / n }'
done
