#!/usr/bin/env python3
"""Interleaved A/B of `stickslip run` binaries on one config (docs/perf/sweep.md,
docs/perf/integrator.md): each round runs every binary once, in turn, with `--threads 1
--quiet` into a fresh directory under /dev/shm; printed per binary: the median and minimum
CPU time (user + system of the child process) and the median wall time over the rounds.

    python3 scripts/bench/run_ab.py CONFIG ROUNDS BIN_A BIN_B ...

Copy the baseline binary aside first (`cp target/release/stickslip /tmp/stickslip-base`), then
build the change and compare the two; on a shared machine read the CPU medians.
"""

import os
import resource
import shutil
import statistics
import subprocess
import sys
import time


def main():
    cfg, rounds, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    cpu = {b: [] for b in bins}
    wall = {b: [] for b in bins}
    for _ in range(rounds):
        for k, b in enumerate(bins):
            out = f"/dev/shm/stickslip-ab-{os.getpid()}-{k}"
            shutil.rmtree(out, ignore_errors=True)
            r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
            subprocess.run([b, "run", cfg, "--out", out, "--threads", "1", "--quiet"],
                           check=True)
            wall[b].append(time.perf_counter() - t0)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu[b].append((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
            shutil.rmtree(out, ignore_errors=True)
    for b in bins:
        print(f"{b}: cpu {statistics.median(cpu[b]) * 1e3:.2f} ms (min {min(cpu[b]) * 1e3:.2f}), "
              f"wall {statistics.median(wall[b]) * 1e3:.2f} ms; {rounds} rounds, load "
              f"{os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
