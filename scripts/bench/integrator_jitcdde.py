#!/usr/bin/env python3
"""Peer benchmark for docs/perf/integrator.md: jitcdde (C-compiled Bogacki–Shampine 3(2) with
cubic Hermite history) on the two 1000-time-unit LuGre runs of the integrator benchmark.

    python3 -m venv .venv && .venv/bin/pip install -r scripts/bench/requirements-jitcdde.txt
    cargo run --release -p model --example integrator_bench target/bench   # writes references
    .venv/bin/python scripts/bench/integrator_jitcdde.py target/bench

Eq. (7) of the paper (nondimensional LuGre oscillator with delayed position feedback),
t1 = 0.75 and the paper's parameters otherwise; history: the sliding equilibrium plus
(0.01, 0, 0), constant; the derivative jump at t = 0 is handled with step_on_discontinuities.
The solution is sampled every 0.5 like the Rust run; the error is max |x - x_ref| over the
samples with t >= 1 against the Rust reference at rtol = atol = 1e-12 (the same measure the
Rust example prints), and, as a second column, over 1 <= t <= 100 only (before the phase
drift of the limit cycle accumulates) and the median of the first measure over five initial
histories (x offset 0.01 (1 + k/10), k = 0..4, references from the Rust example). JITCDDE_TOLS="1e-8,1e-7" sets the tolerances (default
1e-8). Wall time excludes the one-off C compilation (reported separately) and
is the median of 11 integrations; the thread's CPU time (time.thread_time) is reported too,
as it is robust when other jobs share the machine. Steps and RHS evaluations come from an extra, instrumented
run (3 evaluations per attempted step: BS3 with FSAL; no step is longer than the delay).
"""

import csv
import math
import os
import statistics
import sys
import time
import warnings

import symengine
from jitcdde import jitcdde, t, y  # noqa: F401  (t kept for clarity of the model)

PAPER = dict(t1=0.75, n0=1.0, xi=0.05, sigma0=100.0, sigma1=10.0, sigma2=0.0,
             mu_s=0.3, mu_k=0.1, vs=0.1)
PERTURBED = 4
CASES = [("stickslip", 2.0, 0.18), ("pureslip", 9.0, 0.1)]


def stribeck(p, v, exp=math.exp):
    return p["mu_k"] + (p["mu_s"] - p["mu_k"]) * exp(-(v / p["vs"]) ** 2)


def build(p):
    x, u, z = y(0), y(1), y(2)
    vr = p["vb"] - u
    g = stribeck(p, vr, exp=symengine.exp)
    zdot = vr - p["sigma0"] * z * symengine.Abs(vr) / g
    friction = p["sigma0"] * z + p["sigma1"] * zdot + p["sigma2"] * vr
    normal = p["n0"] + p["kc1"] * (y(0, t - p["t1"]) - x)
    f = [u, -2 * p["xi"] * u - x + normal * friction, zdot]
    dde = jitcdde(f, delays=[p["t1"]], max_delay=p["t1"], verbose=False)
    t0 = time.perf_counter()
    dde.compile_C(simplify=False, omp=False)
    return dde, time.perf_counter() - t0


def initial_state(p, dx=0.01):
    g = stribeck(p, p["vb"])
    return [p["n0"] * (g + p["sigma2"] * p["vb"]) + dx, 0.0, g / p["sigma0"]]


def run(dde, p, tol, sample_times, dx=0.01):
    dde.constant_past(initial_state(p, dx), time=0.0)
    dde.set_integration_parameters(rtol=tol, atol=tol)
    dde.step_on_discontinuities()
    return [dde.integrate(s)[0] for s in sample_times]


def main():
    # constant_past on a reused integrator warns that it replaces the old past: intended here
    warnings.filterwarnings("ignore", message="The spline already contains points")
    ref_dir = sys.argv[1] if len(sys.argv) > 1 else "target/bench"
    tols = [float(v) for v in os.environ.get("JITCDDE_TOLS", "1e-8").split(",")]
    for (name, kc1, vb), tol in ((c, tol) for c in CASES for tol in tols):
        p = dict(PAPER, kc1=kc1, vb=vb)
        with open(f"{ref_dir}/reference_{name}.csv") as fh:
            ref = [(float(r[0]), float(r[1])) for r in csv.reader(fh)]
        samples = [(s, x) for s, x in ref if s >= 1.0]
        times = [s for s, _ in samples]
        dde, t_compile = build(p)

        # instrumented run: count attempted and accepted steps
        counts = {"tries": 0, "accepted": 0}
        original = dde.try_single_step

        def counting(length, original=original):
            counts["tries"] += 1
            ok = original(length)
            counts["accepted"] += bool(ok)
            return ok

        dde.try_single_step = counting
        xs = run(dde, p, tol, times)
        del dde.try_single_step
        err = max(abs(a - b) for a, (_, b) in zip(xs, samples))
        err100 = max(abs(a - b) for a, (s, b) in zip(xs, samples) if s <= 100.0)
        # median over this and the perturbed histories x + 0.01 (1 + k/10), k = 1..4, each
        # against its own reference (written by the Rust example)
        errs = [err]
        for k in range(1, PERTURBED + 1):
            try:
                with open(f"{ref_dir}/reference_{name}_p{k}.csv") as fh:
                    ref_k = [float(r[1]) for r in csv.reader(fh) if float(r[0]) >= 1.0]
            except FileNotFoundError:
                break
            xs_k = run(dde, p, tol, times, dx=0.01 * (1 + k / 10))
            errs.append(max(abs(a - b) for a, b in zip(xs_k, ref_k)))
        err_median = statistics.median(errs)

        walls, cpus = [], []
        for _ in range(11):
            t0, c0 = time.perf_counter(), time.thread_time()
            run(dde, p, tol, times)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.thread_time() - c0)
        med, cpu = statistics.median(walls), statistics.median(cpus)
        print(f"{name} jitcdde rtol=atol={tol:g}: steps {counts['accepted']} "
              f"rejected {counts['tries'] - counts['accepted']} rhs {3 * counts['tries']} "
              f"max|x err| {err:.3e} (t <= 100: {err100:.3e}; median of {len(errs)} histories: "
              f"{err_median:.3e}) median wall {med * 1e3:.1f} ms cpu {cpu * 1e3:.1f} ms "
              f"(compile {t_compile:.1f} s)",
              flush=True)


if __name__ == "__main__":
    main()
