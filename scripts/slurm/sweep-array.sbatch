#!/usr/bin/env bash
# sweep-array.sbatch — run one stickslip sweep as a SLURM job array.
#
#   sbatch --array=0-(A-1) scripts/slurm/sweep-array.sbatch CONFIG DIR [SHARDS]
#
# Array task t runs `stickslip run CONFIG --out DIR --resume --shard I/SHARDS` for the
# shards I = t·K … t·K + K − 1 (K = SHARDS_PER_TASK, default 1, so task t runs shard t).
# SHARDS defaults to (array task count) × K. The shard count is a property of the dataset,
# the array size only of one submission: set SHARDS_PER_TASK > 1 when the cluster's
# MaxArraySize caps the array below the shard count you want.
#
# Resubmitting some tasks (`sbatch --array=1,3 ... CONFIG DIR SHARDS`) must name the SAME
# SHARDS (a resubmitted sparse array has a different task count). `--resume` skips every job
# already in a complete part file, so a requeued or preempted task never duplicates rows.
# `stickslip inspect DIR` lists missing or partial shards and prints the exact command to
# resubmit them.
#
# Environment:
#   STICKSLIP        path of the stickslip binary (default: `stickslip` on PATH, else
#                    target/release/stickslip under the submit directory)
#   SHARDS           shard count (else the third argument, else array size × K)
#   SHARDS_PER_TASK  K, shards per array task (default 1)
#
#SBATCH --job-name=stickslip
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=stickslip_%A_%a.log
set -euo pipefail

usage="usage: sbatch --array=0-(A-1) sweep-array.sbatch CONFIG DIR [SHARDS]"
CONFIG="${1:?$usage}"
DIR="${2:?$usage}"
TASK="${SLURM_ARRAY_TASK_ID:?run this under sbatch --array}"
K="${SHARDS_PER_TASK:-1}"
SHARDS="${SHARDS:-${3:-$(( ${SLURM_ARRAY_TASK_COUNT:-1} * K ))}}"
THREADS="${SLURM_CPUS_PER_TASK:-1}"

if [ -n "${STICKSLIP:-}" ]; then BIN="$STICKSLIP"
elif command -v stickslip >/dev/null 2>&1; then BIN=stickslip
else BIN="${SLURM_SUBMIT_DIR:-.}/target/release/stickslip"; fi

status=0
first=$(( TASK * K ))
if (( first >= SHARDS )); then
  # e.g. a resubmission --array=7 without SHARDS: the array count no longer tells the shard count
  echo "[sweep-array] task $TASK has no shard: shard $first of $SHARDS does not exist." \
       "Pass the sweep's shard count as the third argument (or SHARDS=...);" \
       "\`stickslip status $DIR\` prints the exact resubmit line." >&2
  exit 2
fi
for (( I = first; I < first + K && I < SHARDS; I++ )); do
  echo "[sweep-array] task $TASK: shard $I/$SHARDS, $THREADS threads, $(date -u +%FT%TZ)"
  rc=0
  "$BIN" run "$CONFIG" --out "$DIR" --resume --shard "$I/$SHARDS" --threads "$THREADS" --quiet || rc=$?
  # exit 1 = some jobs failed; their rows say why and the shard is complete.
  case "$rc" in
    0|1) echo "[sweep-array] shard $I/$SHARDS complete (exit $rc)" ;;
    *) echo "[sweep-array] shard $I/$SHARDS failed (exit $rc)" >&2; status=$rc ;;
  esac
done
exit "$status"
