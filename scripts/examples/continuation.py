"""Figs. 4-5 by hand: oscillation amplitude against vb, the up and the down branch.

    python scripts/examples/continuation.py results/fig5 fig5.png

DuckDB reads the `continuation` dataset; one subplot per gain kc1, filled markers where the
run is stick-slip (`stick`), hollow where it is pure slip. An up/down difference is hysteresis.
"""
import sys

import duckdb
import matplotlib.pyplot as plt

data, out = sys.argv[1], sys.argv[2]
rows = duckdb.sql(
    f"""SELECT kc1, t1, direction, vb, amplitude, stick
        FROM '{data}/*.parquet' WHERE status = 'ok'
        ORDER BY kc1, direction DESC, vb"""
).fetchall()
gains = sorted({r[0] for r in rows})
fig, axes = plt.subplots(1, len(gains), figsize=(4.5 * len(gains), 3.8), squeeze=False)
for ax, kc1 in zip(axes[0], gains):
    for c, d in enumerate(["up", "down"]):
        b = [r for r in rows if r[0] == kc1 and r[2] == d]
        ax.plot([r[3] for r in b], [r[4] for r in b], "-" if d == "up" else "--", color=f"C{c}", label=d)
        for r in b:
            ax.plot(r[3], r[4], "o", color=f"C{c}", mfc=f"C{c}" if r[5] else "none")
    ax.set_title(f"$K_{{c1}}$ = {kc1:g}, $T_1$ = {b[0][1]:g}")
    ax.set_xlabel("$v_b$")
    ax.set_ylabel("amplitude")
    ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"{len(rows)} runs -> {out}")
