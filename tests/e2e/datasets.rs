//! Runs that write datasets: smoke configs, thread-count independence, sharding, resume.

use crate::util::*;
use std::collections::BTreeSet;

const KINDS: [(&str, &[&str]); 8] = [
    (
        "eigen",
        &[
            "re1",
            "im1",
            "re2",
            "im2",
            "n_unstable",
            "stable",
            "nodes",
            "residual",
        ],
    ),
    ("critical_velocity", &["vb_crit", "omega", "crossing"]),
    ("hopf_curve", &["branch", "piece", "omega", "on_boundary"]),
    (
        "simulate",
        &[
            "amplitude",
            "x_max",
            "x_min",
            "u_max",
            "u_min",
            "period",
            "stick",
            "stick_fraction",
            "decayed",
            "method",
            "steps",
        ],
    ),
    ("continuation", &["amplitude", "direction", "step"]),
    (
        "periodic_orbit",
        &[
            "start",
            "branch",
            "point",
            "period",
            "amplitude",
            "mu_abs",
            "n_unstable",
            "stable",
            "special",
            "end",
        ],
    ),
    (
        "fold_curve",
        &[
            "curve",
            "branch",
            "start_param",
            "leg",
            "point",
            "period",
            "amplitude",
            "stick",
            "mu_abs",
            "end",
        ],
    ),
    ("points", &[]),
];

const COMMON: [&str; 14] = [
    "job_id", "kc1", "t1", "vb", "n0", "xi", "sigma0", "sigma1", "sigma2", "mu_s", "mu_k", "vs",
    "status", "message",
];

/// Every smoke config runs, and its dataset reads back with the documented columns, one or
/// more rows per job, every job present, and a message on every failed row.
#[test]
fn smoke_configs_run_and_read_back() {
    for (kind, cols) in KINDS {
        let out = scratch(&format!("smoke-{kind}"));
        let cfg = root().join(format!("configs/smoke/{kind}.toml"));
        let o = stickslip(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0 | 1)),
            "{kind}: {code:?} {}",
            stderr(&o)
        );
        assert!(stderr(&o).contains("jobs"), "summary line: {}", stderr(&o));
        let t = read(&out);
        for c in COMMON.iter().chain(cols) {
            t.col(c);
        }
        let plan = stdout(&stickslip(&["plan", cfg.to_str().unwrap()]));
        let jobs: u64 = plan
            .lines()
            .find_map(|l| l.strip_prefix("jobs:"))
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        let ids: BTreeSet<u64> = t.job_ids().into_iter().collect();
        assert_eq!(ids, (0..jobs).collect(), "{kind}: every job has rows");
        let (s, m) = (t.col("status"), t.col("message"));
        let mut failed = false;
        for r in &t.rows {
            if r[s] != "ok" {
                failed = true;
                assert!(
                    !r[m].is_empty(),
                    "{kind}: failed row without message: {r:?}"
                );
            }
        }
        assert_eq!(
            code == Some(1),
            failed,
            "{kind}: exit code 1 iff a job failed"
        );
        if kind == "continuation" {
            assert_eq!(
                t.rows.len() as u64,
                jobs * 6,
                "3 values up + 3 down per job"
            );
            let d = t.col("direction");
            assert_eq!(t.rows[0][d], "up");
            assert_eq!(t.rows[5][d], "down");
            assert_eq!(t.rows[5][t.col("vb")], "0.1", "down ends where up started");
        }
        if kind == "simulate" {
            let ts = read(&out.join("timeseries"));
            assert_eq!(ts.columns, ["job_id", "tau", "x", "u", "z"]);
            assert!(ts.job_ids().iter().all(|id| ids.contains(id)));
            let seg = read(&out.join("segments"));
            for c in COMMON
                .iter()
                .chain(&["segment", "t_start", "t_end", "amplitude", "decayed"])
            {
                seg.col(c);
            }
            // the schedule switches kc1 to 2 at t = 20: ok runs have two stretches
            let ok_jobs = t.rows.iter().filter(|r| r[s] == "ok").count();
            assert_eq!(seg.rows.len(), 2 * ok_jobs);
            for r in &seg.rows {
                let later = r[seg.col("segment")] == "1";
                assert_eq!(
                    r[seg.col("kc1")] == "2.0",
                    later,
                    "parameters in force: {r:?}"
                );
            }
        }
        let info = stdout(&stickslip(&["inspect", out.to_str().unwrap()]));
        assert!(info.contains(&format!("kind:     {kind}")), "{info}");
        assert!(info.contains("complete"), "{info}");
    }
}

fn grid_config(jobs_per_axis: u32, kind: &str, extra: &str) -> String {
    format!(
        "kind = \"{kind}\"\n[grid]\nkc1 = {{ linspace = [0, 10, {jobs_per_axis}] }}\n\
         n0 = {{ logspace = [0.5, 2, {jobs_per_axis}] }}\n\
         [[grid.zip]]\nxi = [0.05, 0.1]\nsigma1 = [10, 5]\n{extra}"
    )
}

/// `--threads 1` and `--threads 2` write the same rows.
#[test]
fn rows_do_not_depend_on_the_thread_count() {
    let d = scratch("threads");
    let cfgs = [
        write_config(&d, "points.toml", &grid_config(30, "points", "")),
        root().join("configs/smoke/eigen.toml"),
        root().join("configs/smoke/continuation.toml"),
    ];
    for cfg in &cfgs {
        let mut tables = Vec::new();
        for th in ["1", "2"] {
            let out = d.join(format!(
                "{}-{th}",
                cfg.file_stem().unwrap().to_string_lossy()
            ));
            let o = stickslip(&[
                "run",
                cfg.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--threads",
                th,
                "--quiet",
            ]);
            assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
            assert!(
                o.stderr.is_empty(),
                "--quiet prints nothing: {}",
                stderr(&o)
            );
            tables.push(read(&out));
        }
        assert!(!tables[0].rows.is_empty());
        assert_eq!(tables[0], tables[1], "{}", cfg.display());
    }
}

/// Shards 0/3, 1/3, 2/3 in one directory give the unsharded dataset row for row; `inspect`
/// reports a missing shard before the last one runs.
#[test]
fn shards_union_to_the_whole() {
    let d = scratch("shards");
    let cfg = write_config(
        &d,
        "g.toml",
        &grid_config(25, "points", "[output]\npart_rows = 100\n"),
    );
    let whole = d.join("whole");
    let sharded = d.join("sharded");
    let c = cfg.to_str().unwrap();
    assert_eq!(
        stickslip(&["run", c, "--out", whole.to_str().unwrap(), "-q"])
            .status
            .code(),
        Some(0)
    );
    for i in 0..3 {
        let shard = format!("{i}/3");
        let o = stickslip(&[
            "run",
            c,
            "--out",
            sharded.to_str().unwrap(),
            "--shard",
            &shard,
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        if i == 1 {
            let info = stdout(&stickslip(&["inspect", sharded.to_str().unwrap()]));
            assert!(
                info.contains("0/3") && info.contains("2/3  jobs 833..1250  missing"),
                "{info}"
            );
            let o = stickslip(&["inspect", sharded.to_str().unwrap(), "--require-complete"]);
            assert_eq!(o.status.code(), Some(1));
        }
    }
    let (a, b) = (read(&whole), read(&sharded));
    assert_eq!(a.rows.len(), 1250);
    assert_eq!(a, b);
    // a shard count from the SLURM array environment
    let slurm = d.join("slurm");
    for i in 1..=2 {
        let o = std::process::Command::new(BIN)
            .args(["run", c, "--out", slurm.to_str().unwrap(), "-q"])
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "1")
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    assert_eq!(read(&slurm), a);
}

/// Row groups stay within `[output] row_group_rows`, parts within `part_rows`.
#[test]
fn row_groups_and_parts_are_bounded() {
    let d = scratch("rowgroups");
    let cfg = write_config(
        &d,
        "g.toml",
        &grid_config(
            40,
            "points",
            "[output]\nrow_group_rows = 300\npart_rows = 1000\n",
        ),
    );
    let out = d.join("out");
    assert_eq!(
        stickslip(&[
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q"
        ])
        .status
        .code(),
        Some(0)
    );
    let t = read(&out);
    assert_eq!(t.rows.len(), 3200);
    assert!(t.row_groups_max <= 300 && t.row_groups_max > 0);
    assert_eq!(parts(&out).len(), 4);
}

/// kill -9 in the middle of a run, then `--resume`: exactly the rows of an uninterrupted run,
/// and the killed run's temporary file is gone.
#[test]
fn kill_then_resume_gives_the_whole() {
    let d = scratch("resume");
    let cfg = write_config(
        &d,
        "g.toml",
        &grid_config(300, "points", "[output]\npart_rows = 10000\n"),
    );
    let c = cfg.to_str().unwrap();
    let whole = d.join("whole");
    let killed = d.join("killed");
    assert_eq!(
        stickslip(&["run", c, "--out", whole.to_str().unwrap(), "-q"])
            .status
            .code(),
        Some(0)
    );
    let mut child = std::process::Command::new(BIN)
        .args([
            "run",
            c,
            "--out",
            killed.to_str().unwrap(),
            "-q",
            "--threads",
            "1",
        ])
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while parts(&killed).is_empty() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    let _ = child.wait();
    let before = parts(&killed).len();
    assert!(before >= 1);
    // a fresh run into a non-empty dataset is refused
    let o = stickslip(&["run", c, "--out", killed.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let o = stickslip(&["run", c, "--out", killed.to_str().unwrap(), "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let a = read(&whole);
    assert_eq!(a.rows.len(), 180_000);
    assert_eq!(read(&killed), a);
    let leftovers: Vec<_> = std::fs::read_dir(&killed)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // resuming a complete dataset does nothing and still succeeds
    let o = stickslip(&[
        "run",
        c,
        "--out",
        killed.to_str().unwrap(),
        "--resume",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(read(&killed), a);
}

/// Resuming with a changed config is refused (exit 2, a message naming the change); comments do
/// not count.
#[test]
fn resume_with_a_changed_config_is_refused() {
    let d = scratch("changed");
    let text = grid_config(4, "points", "");
    let cfg = write_config(&d, "g.toml", &text);
    let out = d.join("out");
    let (c, o_) = (cfg.to_str().unwrap(), out.to_str().unwrap());
    assert_eq!(
        stickslip(&["run", c, "--out", o_, "-q"]).status.code(),
        Some(0)
    );
    write_config(&d, "g.toml", &format!("# a comment\n{text}"));
    assert_eq!(
        stickslip(&["run", c, "--out", o_, "--resume", "-q"])
            .status
            .code(),
        Some(0)
    );
    write_config(&d, "g.toml", &text.replace("10, 4", "11, 4"));
    let o = stickslip(&["run", c, "--out", o_, "--resume", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("different plan"), "{}", stderr(&o));
}

/// A job that fails becomes a row with its status and message; the sweep goes on; exit 1.
#[test]
fn failing_jobs_become_rows_and_exit_1() {
    let d = scratch("failing");
    let cfg = write_config(
        &d,
        "f.toml",
        "kind = \"simulate\"\n[grid]\nkc1 = [0, 1, 2]\n[simulate]\nt_end = 50\nsettle = 10\nmax_steps = 1\n",
    );
    let out = d.join("out");
    let o = stickslip(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("0 ok, 3 failed"), "{}", stderr(&o));
    let t = read(&out);
    assert_eq!(t.rows.len(), 3);
    for r in &t.rows {
        assert_ne!(r[t.col("status")], "ok");
        assert!(!r[t.col("message")].is_empty());
        assert_eq!(r[t.col("amplitude")], "null");
    }
}

/// Two kinds agree through the datasets (an independent route): just below and above each
/// critical velocity found by `critical_velocity`, `eigen` reports the stability change in the
/// direction the `crossing` column names.
#[test]
fn eigen_rows_confirm_the_critical_velocities() {
    let d = scratch("routes");
    let crit = write_config(
        &d,
        "crit.toml",
        "kind = \"critical_velocity\"\n[params]\nkc1 = 4.0\nt1 = 0.75\n\
         [critical_velocity]\nvb_min = 0.01\nvb_max = 0.6\npoints = 40\n",
    );
    let out = d.join("crit");
    let o = stickslip(&[
        "run",
        crit.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = read(&out);
    let (v, c) = (t.col("vb_crit"), t.col("crossing"));
    let hits: Vec<(f64, String)> = t
        .rows
        .iter()
        .filter(|r| r[v] != "null")
        .map(|r| (r[v].parse().unwrap(), r[c].clone()))
        .collect();
    assert!(
        !hits.is_empty(),
        "kc1 = 4, t1 = 0.75 has Hopf points in vb: {:?}",
        t.rows
    );
    let vbs: Vec<String> = hits
        .iter()
        .flat_map(|(vc, _)| [vc * 0.99, vc * 1.01])
        .map(|x| format!("{x:e}"))
        .collect();
    let eig = write_config(
        &d,
        "eig.toml",
        &format!(
            "kind = \"eigen\"\n[params]\nkc1 = 4.0\nt1 = 0.75\n[grid]\nvb = [{}]\n",
            vbs.join(", ")
        ),
    );
    let out = d.join("eig");
    let o = stickslip(&[
        "run",
        eig.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let e = read(&out);
    let s = e.col("stable");
    for (k, (vc, crossing)) in hits.iter().enumerate() {
        let (below, above) = (&e.rows[2 * k][s], &e.rows[2 * k + 1][s]);
        let expect = if crossing == "destabilising" {
            ("true", "false")
        } else {
            ("false", "true")
        };
        assert_eq!(
            (below.as_str(), above.as_str()),
            expect,
            "around vb_crit = {vc} ({crossing})"
        );
    }
}

/// Every shipped config (the paper's figures and the smoke set) is valid: `plan` accepts it
/// and reports at least one job.
#[test]
fn every_shipped_config_plans() {
    let mut seen = 0;
    for dir in ["configs", "configs/smoke"] {
        let mut files: Vec<_> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        for cfg in files {
            let o = stickslip(&["plan", cfg.to_str().unwrap()]);
            assert!(o.status.success(), "{}: {}", cfg.display(), stderr(&o));
            let jobs: u64 = stdout(&o)
                .lines()
                .find_map(|l| l.strip_prefix("jobs:"))
                .and_then(|j| j.trim().parse().ok())
                .unwrap_or_else(|| panic!("{}: no job count in {}", cfg.display(), stdout(&o)));
            assert!(jobs >= 1, "{}", cfg.display());
            seen += 1;
        }
    }
    assert!(seen >= 12, "only {seen} configs found");
}
