"""Check that two stickslip datasets hold the same rows (order: job_id, then row order)."""
import sys

import pyarrow.dataset as ds


def load(path):
    t = ds.dataset(path, format="parquet").to_table()
    rows = t.to_pylist()
    # stable sort by job_id keeps the within-job order the writer gave
    return sorted(rows, key=lambda r: r["job_id"])


a, b = load(sys.argv[1]), load(sys.argv[2])
if len(a) != len(b):
    sys.exit(f"row counts differ: {len(a)} vs {len(b)}")
for i, (x, y) in enumerate(zip(a, b)):
    if x != y:
        sys.exit(f"row {i} differs:\n  {x}\n  {y}")
ids = [r["job_id"] for r in a]
print(f"compare: {len(a)} rows identical ({len(set(ids))} jobs)")
