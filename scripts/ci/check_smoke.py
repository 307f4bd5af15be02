#!/usr/bin/env python3
"""Read the smoke datasets with pyarrow, polars and DuckDB; check row counts and values.

Usage: check_smoke.py DIR   (DIR holds one dataset per configs/smoke/<kind>.toml, DIR/<kind>/)
"""
import math
import sys
from pathlib import Path

import duckdb
import polars as pl
import pyarrow.dataset as ds
import pyarrow.parquet as pq

PARAMS = ["kc1", "t1", "vb", "n0", "xi", "sigma0", "sigma1", "sigma2", "mu_s", "mu_k", "vs"]
STATUSES = {"ok", "invalid_param", "invalid_option", "no_convergence", "max_steps",
            "step_too_small", "not_finite", "normal_form", "skipped", "panic", "no_hopf_point",
            "hopf_search_failed", "normal_form_failed", "singular", "no_fold"}
# kind -> (jobs, rows per job or None for "at least one", kind columns)
EXPECTED = {
    "eigen": (12, 1, ["re1", "im1", "re2", "im2", "n_unstable", "stable", "nodes", "residual"]),
    "critical_velocity": (2, None, ["vb_crit", "omega", "crossing"]),
    "criticality": (4, None, ["vb_crit", "omega", "l1", "l1_scale", "amplitude_coeff",
                              "dre_lambda_dvb", "criticality", "hopf"]),
    "hopf_curve": (2, None, ["branch", "piece", "omega", "on_boundary"]),
    "simulate": (2, 1, ["amplitude", "x_max", "x_min", "u_max", "u_min", "period", "stick",
                        "stick_fraction", "decayed", "method", "steps"]),
    "continuation": (2, 6, ["amplitude", "direction", "step"]),
    "periodic_orbit": (1, None, ["start", "branch", "hopf_start", "point", "period", "amplitude",
                                 "mu_re", "mu_im", "mu_abs", "n_unstable", "stable", "special", "end"]),
    "fold_curve": (1, None, ["curve", "branch", "start_param", "leg", "point", "period", "amplitude",
                             "u_max", "u_min", "stick", "mu_abs", "end"]),
    "points": (6, 1, []),
}

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print(f"FAIL {what}")


def main(root: Path):
    for kind, (jobs, per_job, cols) in EXPECTED.items():
        d = root / kind
        glob = str(d / "*.parquet")
        # the part files only: a recursive ds.dataset(d) would also pick up timeseries/
        table = ds.dataset(sorted(str(p) for p in d.glob("part-*.parquet")), format="parquet").to_table()
        df = pl.read_parquet(glob)
        n_duck = duckdb.sql(f"SELECT count(*) FROM read_parquet('{glob}')").fetchall()[0][0]
        n = table.num_rows
        print(f"{kind}: pyarrow {n} rows, polars {df.height}, duckdb {n_duck}")
        check(n == df.height == n_duck, f"{kind}: readers agree on the row count")
        if per_job is None:
            check(n >= jobs, f"{kind}: at least one row per job")
        else:
            check(n == jobs * per_job, f"{kind}: {jobs} x {per_job} rows")
        for c in ["job_id", *PARAMS, "status", "message", *cols]:
            check(c in df.columns, f"{kind}: column {c}")
        check(sorted(df["job_id"].unique().to_list()) == list(range(jobs)), f"{kind}: job ids 0..{jobs}")
        check(set(df["status"].unique().to_list()) <= STATUSES, f"{kind}: status classes")
        bad = df.filter((pl.col("status") != "ok") & (pl.col("message") == ""))
        check(bad.height == 0, f"{kind}: every failed row has a message")
        # provenance in the footer
        part = sorted(d.glob("part-*.parquet"))[0]
        meta = pq.read_metadata(part).metadata
        check(meta.get(b"stickslip.kind") == kind.encode(), f"{kind}: kind in metadata")
        check(meta.get(b"stickslip.config_hash", b"").startswith(b"fnv1a64:"), f"{kind}: hash")
        check(b"kind = " in meta.get(b"stickslip.config", b""), f"{kind}: config text")
        # rows are in job-id order
        ids = duckdb.sql(f"SELECT job_id FROM read_parquet('{glob}')").fetchall()
        check([i for (i,) in ids] == sorted(i for (i,) in ids), f"{kind}: job-id order")
        ok = df.filter(pl.col("status") == "ok")
        if kind == "eigen":
            check(set(df["kc1"].unique().to_list()) == {0.0, 2.0, 5.0}, "eigen: kc1 axis")
            check(set(df["t1"].unique().to_list()) == {0.25, 0.5, 0.75, 1.0}, "eigen: t1 linspace")
            # job id = mixed-radix index, t1 (last axis) fastest
            row5 = df.filter(pl.col("job_id") == 5).row(0, named=True)
            check((row5["kc1"], row5["t1"]) == (2.0, 0.5), "eigen: job 5 is (kc1 = 2, t1 = 0.5)")
            for r in ok.iter_rows(named=True):
                check(r["stable"] == (r["n_unstable"] == 0), "eigen: stable iff n_unstable = 0")
                check(r["im1"] >= 0 and r["re1"] >= (r["re2"] if r["re2"] is not None else -math.inf),
                      "eigen: im1 >= 0, re1 rightmost")
        if kind == "critical_velocity":
            for r in ok.iter_rows(named=True):
                if r["vb_crit"] is not None:
                    check(0.01 <= r["vb_crit"] <= 0.6, "critical_velocity: vb_crit in range")
                    check(r["crossing"] in ("destabilising", "stabilising"), "crossing values")
        if kind == "criticality":
            for r in ok.iter_rows(named=True):
                if r["vb_crit"] is not None:
                    check(r["hopf"] in ("upper", "lower"), "criticality: hopf values")
                    # (v_bo)_h is stabilising in vb, (v_bo)_l destabilising
                    check((r["dre_lambda_dvb"] < 0) == (r["hopf"] == "upper"),
                          "criticality: sign of dre_lambda_dvb matches hopf")
                    check(r["amplitude_coeff"] > 0, "criticality: amplitude_coeff > 0")
        if kind == "hopf_curve":
            check(set(df["vb"].unique().to_list()) == {0.18, 0.3}, "hopf_curve: vb axis")
        if kind == "simulate":
            for r in ok.iter_rows(named=True):
                check(abs(r["amplitude"] - (r["x_max"] - r["x_min"]) / 2) <= 1e-12 * max(1, abs(r["x_max"])),
                      "simulate: amplitude = (x_max - x_min)/2")
            ts = pl.read_parquet(str(d / "timeseries" / "*.parquet"))
            check(ts.columns == ["job_id", "tau", "x", "u", "z"], "timeseries columns")
            check(set(ts["job_id"].unique().to_list()) <= set(range(jobs)), "timeseries job ids")
            seg = duckdb.sql(f"SELECT segment, t_start, t_end, kc1 FROM read_parquet('{d}/segments/*.parquet') ORDER BY job_id, segment").fetchall()
            check(len(seg) == 2 * ok.height, f"segments: two stretches per ok job, got {seg}")
            check(all((s, a, b, k) in ((0, 0.0, 20.0, 0.0), (0, 0.0, 20.0, 5.0), (1, 20.0, 40.0, 2.0)) for s, a, b, k in seg),
                  f"segments: stretches and the gain in force, got {seg}")
        if kind == "continuation":
            counts = duckdb.sql(
                f"SELECT direction, count(*) FROM read_parquet('{glob}') GROUP BY 1 ORDER BY 1"
            ).fetchall()
            check(counts == [("down", 6), ("up", 6)], f"continuation: 6 up and 6 down rows, got {counts}")
            ups = df.filter((pl.col("job_id") == 0) & (pl.col("direction") == "up"))["vb"].to_list()
            downs = df.filter((pl.col("job_id") == 0) & (pl.col("direction") == "down"))["vb"].to_list()
            check(ups == [0.1, 0.2, 0.3] and downs == [0.3, 0.2, 0.1], "continuation: up then down")
        if kind == "periodic_orbit":
            # one branch in point order, ending at the lower Hopf point; stable = no unstable
            # multiplier; amplitude = half the range; profiles join on (job_id, branch, point)
            pts = ok.sort("point")
            check(pts["point"].to_list() == list(range(pts.height)), "periodic_orbit: points 0..n")
            check(pts["end"].unique().to_list() == ["hopf"], "periodic_orbit: ends at a Hopf point")
            for r in pts.iter_rows(named=True):
                check(r["stable"] == (r["n_unstable"] == 0), "periodic_orbit: stable iff n_unstable = 0")
                check(abs(r["amplitude"] - (r["x_max"] - r["x_min"]) / 2) <= 1e-12, "periodic_orbit: amplitude")
            prof = duckdb.sql(
                f"SELECT count(*), count(DISTINCT point) FROM read_parquet('{d}/profiles/*.parquet')"
            ).fetchall()[0]
            check(prof == (5 * pts.height, pts.height), f"periodic_orbit: 5 profile samples per point, got {prof}")
            bif = pl.read_parquet(str(d / "bifurcations" / "*.parquet"))
            kinds = sorted(bif["special"].to_list())
            check(kinds.count("period_doubling") == 2 and "hopf" in kinds, f"periodic_orbit: specials {kinds}")
        if kind == "fold_curve":
            # three curves (the upper fold and the two low-vb folds), each one line in point
            # order with its start fold at kc1 = 7; the upper one ends at the generalized Hopf
            # point, written to generalized_hopf/ with l1 ~ 0 and l2 < 0
            for c in range(3):
                pts = ok.filter(pl.col("curve") == c).sort("point")
                check(pts["point"].to_list() == list(range(pts.height)), f"fold_curve {c}: points 0..n")
                check(7.0 in pts["kc1"].to_list(), f"fold_curve {c}: starts at kc1 = 7")
            ends = duckdb.sql(f"SELECT DISTINCT curve, leg, \"end\" FROM read_parquet('{glob}') ORDER BY 1, 2").fetchall()
            check((0, "up", "generalized_hopf") in ends, f"fold_curve: ends {ends}")
            gh = pl.read_parquet(str(d / "generalized_hopf" / "*.parquet"))
            # refined on the Hopf curve: the l1 root of `criticality` (7.4028560); the curve's own
            # end, extrapolated on this coarse mesh, within 1e-3 of it
            check(gh.height == 1 and abs(gh["kc1"][0] - 7.402856) < 1e-6, f"fold_curve: generalized Hopf {gh}")
            check(abs(gh["extrapolated_curve_param"][0] - gh["kc1"][0]) < 1e-3, "fold_curve: the curve ends at the point")
            check(abs(gh["l1"][0]) < 1e-3 * gh["l1_scale"][0] and gh["l2"][0] < 0, "fold_curve: l1 ~ 0, l2 < 0")
            hp = pl.read_parquet(str(d / "hopf_points" / "*.parquet"))
            ks = sorted(set(hp["kc1"].to_list()))
            check(len(ks) == 5 and all(abs(a - b) < 1e-12 for a, b in zip(ks, [6.8, 7.0, 7.2, 7.4, 7.6])),
                  f"fold_curve: Hopf samples {ks}")
    if failures:
        print(f"{len(failures)} check(s) failed")
        sys.exit(1)
    print("all reader checks passed")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
