"""Fig. 6 by hand: x(tau) of a `simulate` dataset with time series, and the phase plane.

    python scripts/examples/simulate.py results/fig6 fig6.png

The time series is the second table under DIR/timeseries/ (job_id, tau, x, u, z); the main
table gives the job's parameters; DIR/segments/ (with `segment_settle`) summarises each gain
stage of the schedule, printed here.
"""
import glob
import sys

import matplotlib.pyplot as plt
import polars as pl

data, out = sys.argv[1], sys.argv[2]
ts = pl.read_parquet(f"{data}/timeseries/*.parquet")
jobs = pl.read_parquet(f"{data}/*.parquet").select("job_id", "kc1", "vb", "t1")
first = ts["job_id"].min()
one = ts.filter(pl.col("job_id") == first)
if glob.glob(f"{data}/segments/*.parquet"):
    seg = pl.read_parquet(f"{data}/segments/*.parquet").filter(pl.col("job_id") == first)
    print(seg.select("segment", "t_start", "t_end", "kc1", "amplitude", "stick", "decayed"))
fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
for (job,), g in ts.group_by(["job_id"], maintain_order=True):
    kc1 = jobs.filter(pl.col("job_id") == job)["kc1"][0]
    a.plot(g["tau"], g["x"], lw=0.8, label=f"job {job}: $K_{{c1}}$ = {kc1:g} at τ = 0")
a.set_xlabel("τ")
a.set_ylabel("x")
a.legend()
half = one.filter(pl.col("tau") >= one["tau"].max() / 2)
b.plot(half["x"], half["u"], lw=0.8)
b.set_xlabel("x")
b.set_ylabel("u = x'")
b.set_title(f"phase plane, job {first}, second half")
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"{len(ts)} samples -> {out}")
