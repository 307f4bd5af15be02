#!/usr/bin/env bash
# Real-SLURM end-to-end test of sharded sweeps (issue: cluster scale-out).
#
# Starts a single-node SLURM on localhost (shared/slurm/local-cluster.sh), submits a 4-task
# array of a small config through scripts/slurm/sweep-array.sbatch, kills one task mid-run,
# checks that `stickslip inspect` reports its shard as not complete and prints a resubmit
# command, resubmits exactly that, waits, and checks that the union of the shard part files
# equals an unsharded run row for row. Then stops the cluster.
#
#   tests/slurm/array_test.sh [PYTHON]     (PYTHON: an interpreter with pyarrow)
set -euo pipefail
top="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$top"
PY="${1:-python3}"
LC="${LOCAL_CLUSTER:-$top/../shared/slurm/local-cluster.sh}"
[ -f "$LC" ] || { echo "array_test: no local-cluster.sh at $LC" >&2; exit 1; }
export SLURM_LOCAL_DIR="${SLURM_LOCAL_DIR:-/tmp/stickslip-slurm-test}"

cargo build --quiet --release --bin stickslip
BIN="$top/target/release/stickslip"
WORK="$(mktemp -d /tmp/stickslip-slurm.XXXXXX)"
cleanup() { bash "$LC" down >/dev/null 2>&1 || true; }
trap cleanup EXIT

CONFIG="$top/tests/slurm/array.toml"
eval "$(bash "$LC" up)"

echo "== reference: unsharded run"
"$BIN" run "$CONFIG" --out "$WORK/whole" --quiet

echo "== 4-task array"
J=$(sbatch --parsable --array=0-3 -o "$WORK/log_%a.txt" \
      --export=ALL,STICKSLIP="$BIN" "$top/scripts/slurm/sweep-array.sbatch" "$CONFIG" "$WORK/sharded" 4)
# kill task 2 as soon as it has started computing
for _ in $(seq 1 300); do
  grep -q "shard 2/4" "$WORK/log_2.txt" 2>/dev/null && break
  sleep 0.1
done
sleep 0.5
scancel --signal=KILL "${J}_2" || true
scancel "${J}_2" || true
bash "$LC" wait "$J" 120 || true   # task 2 ends CANCELLED; the others COMPLETED

echo "== inspect after the kill"
"$BIN" inspect "$WORK/sharded" | tee "$WORK/inspect.txt"
grep -Eq "shard 2/4: (missing|partial)" "$WORK/inspect.txt" \
  || { echo "array_test: inspect did not report shard 2 as missing/partial" >&2; exit 1; }
grep -q -- "--array=2 " "$WORK/inspect.txt" \
  || { echo "array_test: inspect did not print the resubmit command for task 2" >&2; exit 1; }

echo "== resubmit task 2 only"
J2=$(sbatch --parsable --array=2 -o "$WORK/log_re_%a.txt" \
      --export=ALL,STICKSLIP="$BIN" "$top/scripts/slurm/sweep-array.sbatch" "$CONFIG" "$WORK/sharded" 4)
bash "$LC" wait "$J2" 120

"$BIN" inspect "$WORK/sharded" | tee "$WORK/inspect2.txt"
grep -q "shard 2/4: complete" "$WORK/inspect2.txt"

echo "== union of shards == unsharded run"
"$PY" "$top/tests/slurm/compare.py" "$WORK/whole" "$WORK/sharded"
rm -rf "$WORK"
echo "array_test: 1 passed, 0 failed"
