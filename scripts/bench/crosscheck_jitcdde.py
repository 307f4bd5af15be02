#!/usr/bin/env python3
"""Independent check of `stickslip run` (default method and tolerances) against jitcdde at
rtol = atol = 1e-10 on random points of the ranges users sweep (docs/perf/integrator.md,
"An independent check over the parameter box").

    .venv/bin/python scripts/bench/crosscheck_jitcdde.py BIN [POINTS] [SEED]

Points: kc1 in [-2, 15], t1 from [0.001, 0.01], [0.01, 0.2] or (twice as often) [0.2, 10],
vb in [0.005, 1] and sigma0 in [10, 1e5] log-uniform, n0 in [0.2, 3], the paper's other
parameters; history the perturbed equilibrium of both codes (x + 0.01), 60 time units,
samples every 0.1. jitcdde's step_on_discontinuities integrates past the first delay before
its first sample, so the comparison starts there. Prints per point the largest |x - x_jit|
up to t = 10 and up to t = 60 (on a limit cycle the latter is mostly phase drift).
"""

import math
import os
import random
import shutil
import subprocess
import sys
import warnings

import pyarrow.parquet as pq

from integrator_jitcdde import PAPER, build, initial_state

T_END, DT = 60.0, 0.1


def draw(rng):
    p = dict(PAPER)
    p["kc1"] = rng.uniform(-2, 15)
    p["t1"] = rng.choice([rng.uniform(0.001, 0.01), rng.uniform(0.01, 0.2),
                          rng.uniform(0.2, 10), rng.uniform(0.2, 10)])
    p["vb"] = math.exp(rng.uniform(math.log(0.005), math.log(1.0)))
    p["n0"] = rng.uniform(0.2, 3)
    p["sigma0"] = math.exp(rng.uniform(math.log(10), math.log(1e5)))
    return p


def ours(binary, p, workdir):
    cfg = "\n".join(['kind = "simulate"', "[params]",
                     *(f"{k} = {p[k]!r}" for k in ("kc1", "t1", "vb", "n0", "sigma0")),
                     "[simulate]", f"t_end = {T_END}", "settle = 10.0",
                     f"output_interval = {DT}"]) + "\n"
    path = f"{workdir}/point.toml"
    with open(path, "w") as fh:
        fh.write(cfg)
    out = f"{workdir}/ds"
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run([binary, "run", path, "--out", out, "--quiet"], check=True)
    row = pq.read_table(out).to_pylist()[0]
    ts = pq.read_table(f"{out}/timeseries").to_pydict()
    return row, {round(t / DT): x for t, x in zip(ts["tau"], ts["x"])}


def main():
    warnings.filterwarnings("ignore")
    binary = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 16
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 11)
    workdir = "/dev/shm/stickslip-crosscheck"
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    worst10 = worst60 = 0.0
    for k in range(n):
        p = draw(rng)
        row, xs = ours(binary, p, workdir)
        dde, _ = build(p)
        dde.constant_past(initial_state(p), time=0.0)
        dde.set_integration_parameters(rtol=1e-10, atol=1e-10, max_step=min(p["t1"], 0.05))
        dde.step_on_discontinuities()
        start = dde.t
        e10 = e60 = 0.0
        for i in range(1, round(T_END / DT) + 1):
            s = i * DT
            if s <= start + 1e-9 or i not in xs:
                continue
            e = abs(xs[i] - dde.integrate(s)[0])
            e60 = max(e60, e)
            if s <= 10.0:
                e10 = max(e10, e)
        worst10, worst60 = max(worst10, e10), max(worst60, e60)
        print(f"{k:2d} kc1={p['kc1']:.3g} t1={p['t1']:.3g} vb={p['vb']:.3g} n0={p['n0']:.3g} "
              f"sigma0={p['sigma0']:.3g}: {row['status']}, {row['steps']} steps, "
              f"amplitude {row['amplitude']:.3g}, stick {row['stick']}; "
              f"max |x - x_jit| t <= 10: {e10:.1e}, t <= 60: {e60:.1e}", flush=True)
    print(f"worst over {n} points: {worst10:.1e} (t <= 10), {worst60:.1e} (t <= 60)")


if __name__ == "__main__":
    main()
