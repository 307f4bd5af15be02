#!/usr/bin/env python3
"""`stickslip run` against jitcdde on the two 1000-time-unit LuGre runs, side by side
(docs/performance.md, docs/perf/integrator.md). Run it through scripts/bench/simulate_jitcdde.sh,
which builds the binary and sets up the environment.

    python simulate_jitcdde.py BIN OUTDIR [REPEAT]

Per run (stick-slip kc1 = 2, vb = 0.18; pure slip kc1 = 9, vb = 0.1; t1 = 0.75 and the paper's
parameters otherwise; history: sliding equilibrium + (0.01, 0, 0); samples every 0.05):

* a reference: `stickslip run` with method = "radau", rtol = atol = 1e-12;
* ours: the whole `stickslip run` process, one job on one thread (`--threads 1`), the time
  series written to DIR/timeseries/, at the method and tolerances given by STICKSLIP_METHOD,
  STICKSLIP_RTOL, STICKSLIP_ATOL (unset: the config's defaults, i.e. no key in the config);
* the peer: jitcdde (JITCDDE_TOL, default 1e-8 for rtol and atol), sampled at the same times
  with `integrate`, step_on_discontinuities for the jump at t = 0; its one-off C compilation
  is excluded, its integration timed in the same Python process.

STICKSLIP_JOBS=N runs N copies of the run in one process (one thread) and divides our times
by N: the time per job of a sweep, without the process start.

With STICKSLIP_RTOLS="1e-4,1e-5,..." only ours runs, once per rtol (atol from
STICKSLIP_ATOL or the default), printing the error and the error per time unit: the
rtol -> error table of docs/perf/integrator.md.

Ours and the peer alternate, REPEAT times (default 7); printed: the medians of the wall times
(ours: the whole process; peer: the integration) and their ratio, and the same for the CPU
time (ours: user + system of the child process; peer: the thread's CPU time), which is the
robust measure when other jobs share the machine, and both errors max |x - x_ref| over the samples with t >= 1
(step_on_discontinuities puts jitcdde's first step past t = 0.75).
"""

import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
import warnings

import pyarrow.parquet as pq

from integrator_jitcdde import PAPER, build, initial_state

CASES = [("stickslip", 2.0, 0.18), ("pureslip", 9.0, 0.1)]
T_END, DT = 1000.0, 0.05


def config(kc1, vb, method=None, rtol=None, atol=None, jobs=1):
    # jobs > 1: that many copies of the run in one process (kc1 moved by 1e-12 per job, a grid
    # needs distinct values), to give the time per job without the process start
    kc1s = ", ".join(str(kc1 + 1e-12 * k) for k in range(jobs))
    lines = [
        'kind = "simulate"',
        'description = "bench: stickslip run against jitcdde"',
        "[params]",
        f"vb = {vb}",
        "t1 = 0.75",
        "[grid]",
        f"kc1 = [{kc1s}]",
        "[simulate]",
        f"t_end = {T_END}",
        "settle = 500.0",
        f"output_interval = {DT}",
    ]
    for key, val in (("method", method), ("rtol", rtol), ("atol", atol)):
        if val:
            lines.append(f'{key} = "{val}"' if key == "method" else f"{key} = {val}")
    return "\n".join(lines) + "\n"


def run_ours(binary, cfg_path, out):
    shutil.rmtree(out, ignore_errors=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([binary, "run", cfg_path, "--out", out, "--threads", "1", "--quiet"],
                   check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def read_x(out):
    # the first job's samples
    table = pq.read_table(f"{out}/timeseries").to_pydict()
    first = min(table["job_id"])
    return {round(t / DT): x for j, t, x in zip(table["job_id"], table["tau"], table["x"])
            if j == first}


def err_vs(xs, ref):
    return max(abs(x - ref[k]) for k, x in xs.items() if k * DT >= 1.0 - 1e-9)


def main():
    warnings.filterwarnings("ignore", message="The spline already contains points")
    binary, outdir = sys.argv[1], sys.argv[2]
    repeat = int(sys.argv[3]) if len(sys.argv) > 3 else 7
    method = os.environ.get("STICKSLIP_METHOD")
    rtol, atol = os.environ.get("STICKSLIP_RTOL"), os.environ.get("STICKSLIP_ATOL")
    tol = float(os.environ.get("JITCDDE_TOL", "1e-8"))
    jobs = int(os.environ.get("STICKSLIP_JOBS", "1"))
    os.makedirs(outdir, exist_ok=True)
    for name, kc1, vb in CASES:
        ref_cfg, ours_cfg = f"{outdir}/{name}-ref.toml", f"{outdir}/{name}.toml"
        with open(ref_cfg, "w") as fh:
            fh.write(config(kc1, vb, "radau", "1e-12", "1e-12"))
        with open(ours_cfg, "w") as fh:
            fh.write(config(kc1, vb, method, rtol, atol, jobs))
        run_ours(binary, ref_cfg, f"{outdir}/{name}-ref")
        ref = read_x(f"{outdir}/{name}-ref")
        scan = os.environ.get("STICKSLIP_RTOLS")
        if scan:
            for r in scan.split(","):
                with open(ours_cfg, "w") as fh:
                    fh.write(config(kc1, vb, method, r, atol))
                _, cpu = run_ours(binary, ours_cfg, f"{outdir}/{name}")
                e = err_vs(read_x(f"{outdir}/{name}"), ref)
                print(f"{name}: {method or 'default'} rtol={r} atol={atol or 'default'}: "
                      f"err {e:.2e}, per time unit {e / T_END:.1e}, cpu {cpu * 1e3:.1f} ms",
                      flush=True)
            continue

        p = dict(PAPER, kc1=kc1, vb=vb)
        dde, t_compile = build(p)
        times = [k * DT for k in range(round(1.0 / DT), round(T_END / DT) + 1)]

        def peer():
            dde.constant_past(initial_state(p), time=0.0)
            dde.set_integration_parameters(rtol=tol, atol=tol)
            dde.step_on_discontinuities()
            t0, c0 = time.perf_counter(), time.thread_time()
            xs = [dde.integrate(s)[0] for s in times]
            return time.perf_counter() - t0, time.thread_time() - c0, xs

        ours_wall, ours_cpu, peer_wall, peer_cpu = [], [], [], []
        for _ in range(repeat):
            w, c = run_ours(binary, ours_cfg, f"{outdir}/{name}")
            ours_wall.append(w / jobs)
            ours_cpu.append(c / jobs)
            w, c, xs = peer()
            peer_wall.append(w)
            peer_cpu.append(c)
        err_ours = err_vs(read_x(f"{outdir}/{name}"), ref)
        err_peer = max(abs(x - ref[round(s / DT)]) for s, x in zip(times, xs))
        mo, mp = statistics.median(ours_wall), statistics.median(peer_wall)
        co, cp = statistics.median(ours_cpu), statistics.median(peer_cpu)
        print(f"{name}: ours ({method or 'default'} rtol={rtol or 'default'} "
              f"atol={atol or 'default'}, per job of {jobs}) {mo * 1e3:.1f} ms wall, {co * 1e3:.1f} ms cpu, "
              f"err {err_ours:.2e}; jitcdde {tol:g} {mp * 1e3:.1f} ms wall, {cp * 1e3:.1f} ms "
              f"cpu, err {err_peer:.2e} (compile {t_compile:.1f} s); ratio wall "
              f"{mp / mo:.1f}x, cpu {cp / co:.1f}x; medians of {repeat}, load "
              f"{os.getloadavg()[0]:.2f}", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
