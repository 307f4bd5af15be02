#!/usr/bin/env bash
# `stickslip run` against jitcdde 1.8.3, side by side (docs/performance.md): the stick-slip
# (kc1 = 2, vb = 0.18) and pure-slip (kc1 = 9, vb = 0.1) runs, 1000 time units, t1 = 0.75,
# samples every 0.05 written to DIR/timeseries/; ours is the whole process on one thread, the
# peer's integration at rtol = atol = 1e-8 (JITCDDE_TOL) in the same Python process; the two
# alternate REPEAT times, medians and ratio printed with both errors against a Radau 1e-12
# reference (scripts/bench/simulate_jitcdde.py says more).
# Usage: scripts/bench/simulate_jitcdde.sh [REPEAT] [OUTDIR]
#   STICKSLIP_METHOD / STICKSLIP_RTOL / STICKSLIP_ATOL: our method and tolerances (unset: the
#   defaults); STICKSLIP_RTOLS="1e-4,1e-5": the rtol -> error scan instead (ours only).
#   OUTDIR defaults to /dev/shm (a tmpfs: the fsync of the finished parts is then free; on a
#   disk it adds the disk's flush time, which is not the code's).
set -euo pipefail
cd "$(dirname "$0")/../.."
repeat=${1:-7}
out=${2:-/dev/shm/stickslip-bench-jitcdde}
venv=${VENV:-.venv}
cargo build --release -q --bin stickslip
if ! "$venv/bin/python" -c "import jitcdde, pyarrow" 2>/dev/null; then
    [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
    "$venv/bin/pip" install -q -r scripts/bench/requirements-jitcdde.txt
fi
"$venv/bin/python" scripts/bench/simulate_jitcdde.py "$PWD/target/release/stickslip" \
    "$out" "$repeat"
