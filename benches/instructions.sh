#!/usr/bin/env bash
# Instruction counts (callgrind) of `railkec run` on the shipped scenarios,
# split into the model build, the simulation, the output and the rest
# (issue 14). Instruction counts do not depend on the machine's load, unlike
# wall times; they are the figure to track.
#
# Usage: benches/instructions.sh [SCENARIO.toml ...]
#   With no argument: every scenarios/*.toml with its own contact model, then
#   scenarios/bogie_r1000.toml with --contact elastic-1.
# Environment:
#   ELASTIC_END_TIME  simulated seconds of the elastic-1 bogie run (default:
#                     the scenario's own end time, 8 s: about 4 min here)
#   ELASTIC_CONTACT   contact preset of that run (default elastic-1)
#   ELASTIC_RESCAN    if set, the elastic run's contact.rescan_interval
#                     (0: full scan at every evaluation, the default; N > 0:
#                     warm start from the last accepted step)
#   ELASTIC_ONLY=1    skip the scenarios' own-contact runs
#   KEEP=1            keep the callgrind output (printed at the end)
#   RAILKEC_BIN=PATH  measure this railkec binary instead of building one
#                     (e.g. a release build of an older commit)
#
# Needs valgrind (callgrind) and cargo. One callgrind run per case: the
# counters are dumped on entry to and exit from each function below, so every
# dump holds either one of them or the stretch between two; each dump is
# assigned to its function's part (or to "rest" between them).
#   model build: the built-in profiles, the placed wheel-rail pair, the CLT,
#                the KEC equivalent profiles and wheelset, the elastic
#                geometry and Hertz table;
#   simulation:  engine::sim::simulate_with_progress (integration, including
#                the initial static equilibrium inside it);
#   output:      the time-series columns, CSV and summary writers;
#   rest:        everything else (start-up, parsing, the track, static set-up).
set -euo pipefail

cd "$(dirname "$0")/.."
root=$(pwd)

if ! command -v valgrind > /dev/null; then
    echo "valgrind is not installed (apt-get install valgrind)" >&2
    exit 1
fi

build_fns=(
    'wheel_rail::builtin::SectionProfile::to_profile'
    'wheel_rail::planar::WheelRailPair::new'
    'wheel_rail::clt::ContactLookupTable::build'
    'contact_kec::planar::table_from_clt'
    'contact_kec::profile::EquivalentProfile::build'
    'contact_kec::constraint::KecWheelset::new'
    'contact_elastic::geometry::ElasticGeometry::new'
    'wheel_rail::hertz_table::HertzTable::new'
)
sim_fns=('engine::sim::simulate_with_progress')
out_fns=('*::report::columns' '*::report::write_csv' '*::report::summary_json' 'vehicle::summary::RunSummary::from_series')

if [[ -n "${RAILKEC_BIN:-}" ]]; then
    bin=$(realpath "$RAILKEC_BIN")
else
    echo "building release ..." >&2
    cargo build --release -p railkec --quiet
    bin="$root/target/release/railkec"
fi

work=$(mktemp -d)
if [[ "${KEEP:-0}" != 1 ]]; then
    trap 'rm -rf "$work"' EXIT
fi

dump_opts=()
for f in "${build_fns[@]}" "${sim_fns[@]}" "${out_fns[@]}"; do
    dump_opts+=("--dump-before=$f" "--dump-after=$f")
done

# part_of FUNCTION: the part of the function named in a dump trigger (the
# lists above hold names or glob patterns).
part_of() {
    local f
    # shellcheck disable=SC2053 # unquoted right-hand side: glob match
    for f in "${build_fns[@]}"; do [[ "$1" == $f ]] && { echo build; return; }; done
    # shellcheck disable=SC2053
    for f in "${sim_fns[@]}"; do [[ "$1" == $f ]] && { echo sim; return; }; done
    # shellcheck disable=SC2053
    for f in "${out_fns[@]}"; do [[ "$1" == $f ]] && { echo out; return; }; done
    echo rest
}

# measure LABEL ARGS...: one callgrind run of `railkec run ARGS`, prints a table row.
measure() {
    local label=$1
    shift
    local dir="$work/$(echo "$label" | tr -c 'A-Za-z0-9_.-' '_')"
    mkdir -p "$dir"
    (cd "$dir" && valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" \
        "${dump_opts[@]}" "$bin" run "$@" --no-plots --out "$dir/out" \
        > "$dir/log" 2>&1) || {
        echo "$label: railkec run failed, see $dir/log" >&2
        tail -5 "$dir/log" >&2
        return 1
    }
    local total=0 build=0 sim=0 out=0 rest=0 f trig cost fn part
    for f in "$dir"/cg.out*; do
        trig=$(sed -n 's/^desc: Trigger: //p' "$f")
        cost=$(sed -n 's/^summary: //p' "$f")
        cost=${cost:-0}
        total=$((total + cost))
        part=rest
        if [[ "$trig" == Client\ Request* || "$trig" == Program\ termination* ]]; then
            part=rest
        elif [[ "$trig" == *--dump-after=* ]]; then
            fn=${trig#*--dump-after=}
            part=$(part_of "$fn")
        fi
        case $part in
            build) build=$((build + cost)) ;;
            sim) sim=$((sim + cost)) ;;
            out) out=$((out + cost)) ;;
            *) rest=$((rest + cost)) ;;
        esac
    done
    printf '%-34s %12s %12s %12s %12s %12s\n' "$label" \
        "$(sci "$total")" "$(sci "$build")" "$(sci "$sim")" "$(sci "$out")" "$(sci "$rest")"
}

sci() { awk -v v="$1" 'BEGIN { printf "%.3e", v }'; }

cases=()
if [[ $# -gt 0 ]]; then
    for s in "$@"; do cases+=("$s"); done
else
    for s in scenarios/*.toml; do cases+=("$s"); done
fi

if [[ -n "${RAILKEC_BIN:-}" ]]; then
    echo "binary $bin, $(date -u +%Y-%m-%d), valgrind $(valgrind --version)"
else
    echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(date -u +%Y-%m-%d), valgrind $(valgrind --version)"
fi
printf '%-34s %12s %12s %12s %12s %12s\n' case "whole" "model build" "simulation" "output" "rest"
if [[ "${ELASTIC_ONLY:-0}" != 1 ]]; then
    for s in "${cases[@]}"; do
        measure "$(basename "$s" .toml) (own contact)" "$(realpath "$s")"
    done
fi
if [[ $# -eq 0 ]]; then
    preset=${ELASTIC_CONTACT:-elastic-1}
    elastic=("$root/scenarios/bogie_r1000.toml" --contact "$preset")
    label="bogie_r1000 $preset"
    if [[ -n "${ELASTIC_RESCAN:-}" ]]; then
        elastic+=(--set "contact.rescan_interval=$ELASTIC_RESCAN")
        label="$label rescan $ELASTIC_RESCAN"
    fi
    if [[ -n "${ELASTIC_END_TIME:-}" ]]; then
        elastic+=(--end-time "$ELASTIC_END_TIME")
        label="$label ${ELASTIC_END_TIME} s"
    fi
    measure "$label" "${elastic[@]}"
fi
if [[ "${KEEP:-0}" == 1 ]]; then
    echo "callgrind output kept in $work"
fi
