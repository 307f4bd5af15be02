"""Fig. 3 by hand: critical belt velocity against the delay t1, one line per gain kc1.

    python scripts/examples/critical_velocity.py results/fig3 fig3.png

Reads the main table of a `critical_velocity` dataset with polars (one row per crossing;
null vb_crit where a job found none) and draws each crossing rank as a line.
"""
import sys

import matplotlib.pyplot as plt
import polars as pl

data, out = sys.argv[1], sys.argv[2]
df = (
    pl.read_parquet(f"{data}/*.parquet")
    .filter((pl.col("status") == "ok") & pl.col("vb_crit").is_not_null())
    .sort("kc1", "t1", "vb_crit")
    # rank of the crossing within its job: 0 = lowest critical velocity
    .with_columns(rank=pl.col("vb_crit").rank("ordinal").over("job_id") - 1)
)
fig, ax = plt.subplots(figsize=(7, 4.5))
for i, ((kc1,), g) in enumerate(df.group_by(["kc1"], maintain_order=True)):
    for r, ((rank,), b) in enumerate(g.group_by(["rank"], maintain_order=True)):
        ax.plot(b["t1"], b["vb_crit"], color=f"C{i}", label=f"$K_{{c1}}$ = {kc1:g}" if r == 0 else None)
ax.set_xlabel("$T_1$ (delay)")
ax.set_ylabel("critical $v_b$")
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"{len(df)} crossings -> {out}")
