#!/bin/bash
# Run a railkec sweep with GNU parallel across hosts: one shard per job slot,
# then merge (docs/sweep.md, "Across hosts with GNU parallel").
#
#   examples/parallel_sweep.sh SWEEP.toml OUT_DIR [SHARDS] [HOSTS] [CPUS_PER_SHARD]
#
# HOSTS is GNU parallel's --sshlogin list, e.g. "4/node1,4/node2" (":" = this
# machine, the default). Each host runs `railkec sweep SWEEP.toml --out
# OUT_DIR/shard-K --shard K/SHARDS --jobs CPUS_PER_SHARD`, one shard per slot.
#
# Paths: with a filesystem shared by the hosts (NFS), give SWEEP.toml and
# OUT_DIR as paths valid on every host. Without one, set TRANSFER=1: the
# sweep file's folder and the base scenario's are sent with each job
# (--basefile, relative paths kept) and each shard folder is brought back
# (--return), then merged here. A shard that failed can be rerun with the
# same command: finished cases are skipped.
#
# Environment: RAILKEC (the binary on every host, default `railkec`).
set -euo pipefail

RAILKEC=${RAILKEC:-railkec}
sweep=${1:?usage: $0 SWEEP.toml OUT_DIR [SHARDS] [HOSTS] [CPUS_PER_SHARD]}
out=${2:?usage: $0 SWEEP.toml OUT_DIR [SHARDS] [HOSTS] [CPUS_PER_SHARD]}
shards=${3:-4}
hosts=${4:-:}
cpus=${5:-1}

command -v parallel > /dev/null || { echo "GNU parallel is not installed" >&2; exit 1; }
# Check every case before anything runs anywhere.
"$RAILKEC" sweep "$sweep" --out "$out" --check > /dev/null
mkdir -p "$out"

if [[ "${TRANSFER:-}" == 1 ]]; then
    # Send the sweep file and its base scenario (plus any BASEFILES the
    # scenario reads: profile or irregularity files), run in the remote
    # home folder, bring each shard folder back.
    scenario=$("$RAILKEC" sweep "$sweep" --out "$out" --check | sed -n 's/^base scenario: //p')
    basefiles=(--basefile "$sweep" --basefile "$scenario")
    for f in ${BASEFILES:-}; do basefiles+=(--basefile "$f"); done
    seq 1 "$shards" | parallel --sshlogin "$hosts" --jobs 1 --line-buffer --halt never \
        "${basefiles[@]}" --return "$out/shard-{}" --cleanup \
        "$RAILKEC" sweep "$sweep" --out "$out/shard-{}" --shard "{}/$shards" --jobs "$cpus"
else
    seq 1 "$shards" | parallel --sshlogin "$hosts" --jobs 1 --line-buffer --halt never \
        "$RAILKEC" sweep "$sweep" --out "$out/shard-{}" --shard "{}/$shards" --jobs "$cpus"
fi
"$RAILKEC" sweep merge "$out"/shard-* --out "$out"
