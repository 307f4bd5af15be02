#!/usr/bin/env bash
# Peak and sampled RSS of stickslip on a 10^7-job grid (docs/perf/sweep.md).
# Usage: scripts/bench/sweep_rss.sh [seconds-per-partial-run]   (release binary)
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=target/release/stickslip
secs=${1:-60}
out=target/rss
rm -rf "$out"
echo "== plan (10^7 eigen jobs)"
/usr/bin/time -f "plan: max RSS %M KiB, %e s" "$bin" plan scripts/bench/sweep-1e7-eigen.toml > /dev/null
echo "== points kind, full run of 10^7 jobs, 2 threads"
/usr/bin/time -f "points: max RSS %M KiB, %e s wall" "$bin" run scripts/bench/sweep-1e7-points.toml --out "$out/points" --threads 2 --quiet
du -sh "$out/points"
echo "== eigen kind, partial run (${secs} s), 2 threads, RSS every 5 s"
"$bin" run scripts/bench/sweep-1e7-eigen.toml --out "$out/eigen" --threads 2 --quiet &
pid=$!
for ((t = 5; t <= secs; t += 5)); do
    sleep 5
    if ! kill -0 "$pid" 2>/dev/null; then break; fi
    rss=$(awk '/VmRSS/ {print $2}' /proc/$pid/status)
    hwm=$(awk '/VmHWM/ {print $2}' /proc/$pid/status)
    echo "t = ${t} s: RSS ${rss} KiB (peak ${hwm} KiB)"
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
"$bin" inspect "$out/eigen" | grep -E "^(jobs|parts|status)"
