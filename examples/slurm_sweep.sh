#!/bin/bash
# Run a railkec sweep as a SLURM job array: one array task per shard, then a
# merge job that waits for all of them (docs/sweep.md, "On a SLURM cluster").
#
#   examples/slurm_sweep.sh SWEEP.toml OUT_DIR [SHARDS] [CPUS_PER_SHARD]
#
# submits the array (tasks 1..SHARDS, each `railkec sweep SWEEP.toml --out
# OUT_DIR/shard-K --shard K/SHARDS --jobs CPUS_PER_SHARD`) and the merge job
# (`railkec sweep merge OUT_DIR/shard-* --out OUT_DIR`, afterok on the array).
# OUT_DIR must be on a filesystem every node sees. A failed or timed-out task
# can be resubmitted as is: finished cases are skipped.
#
# Environment: RAILKEC (the binary, default `railkec` on PATH), SBATCH_ARGS
# (extra sbatch options, e.g. "--partition=short --time=01:00:00").
# Inside a task (SLURM_ARRAY_TASK_ID set) the script runs its shard.
set -euo pipefail

RAILKEC=${RAILKEC:-railkec}
sweep=${1:?usage: $0 SWEEP.toml OUT_DIR [SHARDS] [CPUS_PER_SHARD]}
out=${2:?usage: $0 SWEEP.toml OUT_DIR [SHARDS] [CPUS_PER_SHARD]}
shards=${3:-4}
cpus=${4:-2}

if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    # One array task: shard K of N, on the cores SLURM gave it.
    k=$SLURM_ARRAY_TASK_ID
    n=${SLURM_ARRAY_TASK_COUNT:-$shards}
    exec "$RAILKEC" sweep "$sweep" --out "$out/shard-$k" --shard "$k/$n" \
        --jobs "${SLURM_CPUS_PER_TASK:-$cpus}"
fi

if [[ "${MERGE_ONLY:-}" == 1 ]]; then
    exec "$RAILKEC" sweep merge "$out"/shard-* --out "$out"
fi

# Check the sweep (every case) before anything is queued.
"$RAILKEC" sweep "$sweep" --out "$out" --check > /dev/null
mkdir -p "$out"
self=$(readlink -f "$0")
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=railkec-sweep \
    --array="1-$shards" --cpus-per-task="$cpus" --output="$out/slurm-%A_%a.log" \
    --export=ALL,RAILKEC="$RAILKEC" "$self" "$sweep" "$out" "$shards" "$cpus")
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=railkec-merge \
    --dependency="afterok:$array" --output="$out/slurm-merge-%j.log" \
    --export=ALL,RAILKEC="$RAILKEC",MERGE_ONLY=1 "$self" "$sweep" "$out" "$shards" "$cpus")
echo "submitted array job $array ($shards shards) and merge job $merge; tables in $out/sweep.csv"
