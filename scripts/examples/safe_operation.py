"""The safe-operation chart by hand: Hopf curve, fold-of-cycles curves, generalized Hopf point.

    python scripts/examples/safe_operation.py results/safe-operation chart.png

polars reads the three tables of a `fold_curve` dataset: the fold curves (main table, one line
per `curve` in `point` order), the Hopf curve of the equilibrium (`hopf_points/`, dashed where
l1 > 0: subcritical) and the generalized Hopf points (`generalized_hopf/`). Between a
subcritical Hopf curve and a fold curve sliding and a cycle coexist (bistable); one panel per
job (e.g. per delay t1).
"""
import sys

import matplotlib.pyplot as plt
import polars as pl

data, out = sys.argv[1], sys.argv[2]
folds = pl.read_parquet(f"{data}/*.parquet").filter(pl.col("status") == "ok")
hopf = pl.read_parquet(f"{data}/hopf_points/*.parquet")
try:
    gh = pl.read_parquet(f"{data}/generalized_hopf/*.parquet")
except FileNotFoundError:  # no curve ended at one
    gh = pl.DataFrame(schema={"job_id": pl.UInt64, "kc1": pl.Float64, "vb": pl.Float64})
jobs = sorted(set(hopf["job_id"].to_list()) | set(folds["job_id"].to_list()))
fig, axes = plt.subplots(1, len(jobs), figsize=(6 * len(jobs), 4.5), squeeze=False)
for ax, j in zip(axes[0], jobs):
    h = hopf.filter(pl.col("job_id") == j)
    for side in ["upper", "lower"]:
        s = h.filter(pl.col("hopf") == side).sort("kc1")
        for crit, style in [("supercritical", "-"), ("subcritical", "--")]:
            part = s.filter(pl.col("criticality") == crit)
            ax.plot(part["kc1"], part["vb"], style, color="k", lw=1.5,
                    label=f"Hopf, {crit}" if side == "upper" else None)
    f = folds.filter(pl.col("job_id") == j)
    for c in f["curve"].unique().sort().to_list():
        pts = f.filter(pl.col("curve") == c).sort("point")
        stick = pts["stick"].any()
        ax.plot(pts["kc1"], pts["vb"], color="C3" if stick else "C0",
                label=f"fold of cycles {c} ({'stick-slip' if stick else 'pure slip'})")
    g = gh.filter(pl.col("job_id") == j)
    ax.plot(g["kc1"], g["vb"], "s", mfc="none", color="C2", ms=9, label="generalized Hopf")
    t1 = h["t1"][0] if h.height else f["t1"][0]
    ax.set_title(f"$T_1$ = {t1:g}")
    ax.set_xlabel("$K_{c1}$")
    ax.set_ylabel("$v_b$")
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"{folds.height} fold-curve points, {hopf.height} Hopf points -> {out}")
