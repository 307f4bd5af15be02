//! The run loop under cluster conditions: SIGTERM/SIGINT save what was computed, one writer
//! per shard, resumes refuse another plan, files that are not ours, a full disk.

use crate::util::*;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Simulations over τ ∈ [0, t_end] (about 10 ms per 1000 time units in the debug build), on
/// a jobs_per_axis² grid of stick-slip, pure-slip and decaying points.
fn sim_config(jobs_per_axis: u32, t_end: u32, extra: &str) -> String {
    format!(
        "kind = \"simulate\"\n[grid]\nkc1 = {{ linspace = [0, 10, {jobs_per_axis}] }}\n\
         vb = {{ linspace = [0.02, 0.6, {jobs_per_axis}] }}\n[simulate]\nt_end = {t_end}\n{extra}"
    )
}

fn spawn(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("SLURM_ARRAY_TASK_MIN")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start stickslip")
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill {sig} failed");
}

/// A child stopped with SIGSTOP, resumed (SIGCONT) when this is dropped, so that a failing
/// check does not leave it stopped.
struct Stopped<'a>(&'a Child);

impl Drop for Stopped<'_> {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-CONT", &self.0.id().to_string()])
            .status();
    }
}

fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn finish(child: Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().expect("wait");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// "saved N jobs (R rows)" from a stopped run's message.
fn saved_jobs(msg: &str) -> u64 {
    let at = msg
        .find("saved ")
        .unwrap_or_else(|| panic!("no `saved` in: {msg}"));
    msg[at + 6..]
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no job count in: {msg}"))
}

/// Whether process `pid` holds a `flock` (Linux's /proc/locks), seen without taking the lock.
fn holds_a_flock(pid: u32) -> bool {
    std::fs::read_to_string("/proc/locks").is_ok_and(|locks| {
        locks.lines().any(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            f.get(1) == Some(&"FLOCK") && f.get(4) == Some(&pid.to_string().as_str())
        })
    })
}

fn lock_held(dir: &Path) -> bool {
    dir.join(".lock-shard-0-of-1").exists()
}

/// SIGTERM in the middle of a run: exit 143, every job finished before the signal is in a
/// renamed part, no temporary file is left; `--resume` then gives exactly the rows of an
/// uninterrupted run. SIGINT likewise with 130.
#[test]
fn sigterm_saves_the_computed_rows_and_resume_completes_them() {
    let d = scratch("sigterm");
    // One part for the whole run unless stopped: the default part age (60 s) and size.
    let cfg = write_config(&d, "s.toml", &sim_config(14, 2000, ""));
    let c = cfg.to_str().unwrap();
    let whole = d.join("whole");
    let o = stickslip(&["run", c, "--out", whole.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let expected = read(&whole);
    assert_eq!(expected.rows.len(), 196);

    let cut = d.join("cut");
    let cut_s = cut.to_str().unwrap();
    for (sig, code) in [("-TERM", 143), ("-INT", 130)] {
        let child = spawn(&["run", c, "--out", cut_s, "--resume", "--threads", "2"]);
        wait_for("the lock", || lock_held(&cut));
        std::thread::sleep(Duration::from_millis(300));
        signal(&child, sig);
        let (status, msg) = finish(child);
        if status == Some(0) {
            break; // it finished before the signal: nothing more to stop
        }
        assert_eq!(status, Some(code), "{msg}");
        let saved = saved_jobs(&msg);
        assert!(saved >= 1, "nothing saved before the signal: {msg}");
        assert!(msg.contains("--resume"), "{msg}");
        let tmp: Vec<_> = std::fs::read_dir(&cut)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp"))
            .collect();
        assert!(tmp.is_empty(), "temporary files left: {tmp:?}");
    }
    let saved_rows = read(&cut).rows.len();
    assert!((1..196).contains(&saved_rows), "{saved_rows} rows saved");
    let o = stickslip(&["run", c, "--out", cut_s, "--resume", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(read(&cut).rows, expected.rows);
}

/// The same for a light kind, whose writer runs jobs itself (`--threads 1`: only the writer;
/// `--threads 2`: the writer and one worker): 10^5 eigen jobs of ~10 µs, SIGTERM mid-run, a
/// prefix saved, `--resume` gives the uninterrupted rows.
#[test]
fn sigterm_saves_the_rows_of_a_light_kind_whose_writer_runs_jobs() {
    let d = scratch("sigterm-light");
    let cfg = write_config(
        &d,
        "e.toml",
        "kind = \"eigen\"\n[grid]\nkc1 = { linspace = [0, 10, 200] }\n\
         t1 = { linspace = [0.1, 4, 500] }\n",
    );
    let c = cfg.to_str().unwrap();
    let whole = d.join("whole");
    let o = stickslip(&["run", c, "--out", whole.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let expected = read(&whole);
    assert_eq!(expected.rows.len(), 100_000);
    for threads in ["1", "2"] {
        let cut = d.join(format!("cut{threads}"));
        let cut_s = cut.to_str().unwrap();
        let child = spawn(&["run", c, "--out", cut_s, "--threads", threads]);
        wait_for("the lock", || lock_held(&cut));
        std::thread::sleep(Duration::from_millis(200));
        signal(&child, "-TERM");
        let (status, msg) = finish(child);
        if status != Some(0) {
            assert_eq!(status, Some(143), "{msg}");
            let saved = saved_jobs(&msg);
            assert!((1..100_000).contains(&saved), "{msg}");
            assert_eq!(read(&cut).rows.len() as u64, saved, "{msg}");
            // ~10 µs jobs: nothing can still be running when the 5 s grace period ends
            assert!(!msg.contains("grace period"), "{msg}");
        }
        let o = stickslip(&["run", c, "--out", cut_s, "--resume", "-q"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(read(&cut).rows, expected.rows, "threads {threads}");
    }
}

/// A second run of the same shard into the same directory is refused cleanly while the first
/// runs; another shard of the same count runs concurrently; after the first ends, the shard
/// can be resumed. The first run is paused (SIGSTOP) as soon as it holds its lock, so the
/// checks do not race its end.
#[test]
fn one_writer_per_shard_other_shards_run_concurrently() {
    let d = scratch("lock");
    let cfg = write_config(&d, "l.toml", &sim_config(14, 2000, ""));
    let c = cfg.to_str().unwrap();
    let out = d.join("ds");
    let o_s = out.to_str().unwrap();
    let first = spawn(&["run", c, "--out", o_s, "--shard", "0/2", "--threads", "1"]);
    let t0 = Instant::now();
    while !holds_a_flock(first.id()) {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "timed out waiting for the lock"
        );
        std::thread::sleep(Duration::from_micros(200));
    }
    signal(&first, "-STOP");
    let stopped = Stopped(&first);
    assert!(out.join(".lock-shard-0-of-2").exists());
    let o = stickslip(&["run", c, "--out", o_s, "--shard", "0/2", "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another stickslip process is writing shard 0/2"),
        "{}",
        stderr(&o)
    );
    // An overlapping shard of another count is refused too.
    let o = stickslip(&["run", c, "--out", o_s, "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("overlap"), "{}", stderr(&o));
    // The other half of the array writes into the same directory meanwhile.
    let o = stickslip(&["run", c, "--out", o_s, "--shard", "1/2", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    drop(stopped);
    let (status, msg) = finish(first);
    assert_eq!(status, Some(0), "{msg}");
    let whole = d.join("whole");
    let o = stickslip(&["run", c, "--out", whole.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(read(&out).rows, read(&whole).rows);
}

/// A resume whose resolved plan differs is refused and says what differs; the same settings
/// written differently (a default made explicit, comments, part sizes) resume.
#[test]
fn a_resume_with_a_changed_setting_is_refused_and_names_it() {
    let d = scratch("plan-changed");
    let implicit = write_config(
        &d,
        "a.toml",
        &sim_config(3, 400, "[output]\npart_rows = 4\n"),
    );
    let out = d.join("ds");
    let o_s = out.to_str().unwrap();
    let o = stickslip(&[
        "run",
        implicit.to_str().unwrap(),
        "--out",
        o_s,
        "-q",
        "--shard",
        "0/2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rtol = model::simulation::SimulationOptions::default().rtol;
    // The default written out, comments and another part size: the same plan.
    let explicit = write_config(
        &d,
        "b.toml",
        &sim_config(
            3,
            400,
            &format!("rtol = {rtol:e} # the default\n[output]\npart_rows = 2\n"),
        ),
    );
    let o = stickslip(&[
        "run",
        explicit.to_str().unwrap(),
        "--out",
        o_s,
        "-q",
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // A changed value: refused, naming the setting with both values.
    let changed = write_config(
        &d,
        "c.toml",
        &sim_config(3, 400, &format!("rtol = {:e}\n", rtol / 10.0)),
    );
    let o = stickslip(&["run", changed.to_str().unwrap(), "--out", o_s, "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("different plan") && msg.contains("simulate.rtol"),
        "{msg}"
    );
    // inspect shows the code and, with --config, the resolved plan.
    let o = stickslip(&["inspect", o_s, "--config"]);
    let text = stdout(&o);
    assert!(text.contains("code:     0.1.0"), "{text}");
    assert!(text.contains("simulate.rtol = "), "{text}");
}

/// Files that are not parts: a foreign `.parquet` file is refused by name (readers of
/// `DIR/*.parquet` would take it for rows); a truncated part is moved aside with a warning
/// and its jobs are computed again; nothing complete is lost.
#[test]
fn foreign_and_corrupt_files_are_named_and_complete_parts_kept() {
    let d = scratch("foreign");
    let cfg = write_config(
        &d,
        "f.toml",
        &sim_config(4, 400, "[output]\npart_rows = 4\n"),
    );
    let c = cfg.to_str().unwrap();
    let out = d.join("ds");
    let o_s = out.to_str().unwrap();
    let o = stickslip(&["run", c, "--out", o_s, "-q"]);
    assert_eq!(o.status.code(), Some(0));
    let expected = read(&out);
    let ps = parts(&out);
    assert_eq!(ps.len(), 4);

    std::fs::write(out.join("notes.parquet"), b"not parquet").unwrap();
    let o = stickslip(&["run", c, "--out", o_s, "--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("notes.parquet"), "{}", stderr(&o));
    let o = stickslip(&["inspect", o_s, "--require-complete"]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(stdout(&o).contains("foreign:  "), "{}", stdout(&o));
    std::fs::remove_file(out.join("notes.parquet")).unwrap();

    // Truncate the second part by hand.
    let bytes = std::fs::read(&ps[1]).unwrap();
    std::fs::write(&ps[1], &bytes[..bytes.len() / 2]).unwrap();
    let o = stickslip(&["inspect", o_s, "--require-complete"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("invalid:  "), "{}", stdout(&o));
    let o = stickslip(&["run", c, "--out", o_s, "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let name = ps[1].file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        stderr(&o).contains(&name) && stderr(&o).contains("moved it to"),
        "{}",
        stderr(&o)
    );
    assert!(out.join(format!(".corrupt-{name}")).exists());
    assert_eq!(read(&out).rows, expected.rows);
}

/// A full disk: the run fails with exit 2 and a message naming the file; nothing complete is
/// lost, and `--resume` after space is freed completes the dataset identically. Needs a small
/// tmpfs (root): CI sets STICKSLIP_TEST_TMPFS=1.
#[test]
fn a_full_disk_fails_cleanly_and_resume_completes_identically() {
    if std::env::var("STICKSLIP_TEST_TMPFS").as_deref() != Ok("1") {
        eprintln!("a_full_disk_…: set STICKSLIP_TEST_TMPFS=1 (root, mounts a tmpfs) to run it");
        return;
    }
    let d = scratch("full-disk");
    let mnt = d.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let m = mnt.to_str().unwrap();
    let mount = |opts: &str| {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", opts, "tmpfs", m])
            .status()
            .unwrap()
            .success();
        assert!(ok, "mount tmpfs {opts}");
    };
    mount("size=160k");
    let _unmount = Unmount(mnt.clone());
    let cfg = write_config(
        &d,
        "t.toml",
        &sim_config(4, 400, "output_interval = 0.05\n[output]\npart_rows = 2\n"),
    );
    let c = cfg.to_str().unwrap();
    let whole = d.join("whole");
    let o = stickslip(&["run", c, "--out", whole.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0));
    let out = mnt.join("ds");
    let o_s = out.to_str().unwrap();
    let o = stickslip(&["run", c, "--out", o_s, "-q"]);
    let msg = stderr(&o);
    let _ = Command::new("mount")
        .args(["-o", "remount,size=64m", m])
        .status();
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("No space left") && msg.contains(o_s), "{msg}");
    let o = stickslip(&["run", c, "--out", o_s, "--resume", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(read(&out).rows, read(&whole).rows);
    assert_eq!(
        read(&out.join("timeseries")).rows,
        read(&whole.join("timeseries")).rows
    );
}

/// Unmounts the test's tmpfs however the test ends.
struct Unmount(std::path::PathBuf);

impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// An unwritable output directory (a read-only file system; permissions do not stop root):
/// exit 2 before any job, one message naming the directory and the reason. Needs root
/// (STICKSLIP_TEST_TMPFS=1, as above).
#[test]
fn an_unwritable_output_directory_is_named_before_any_work() {
    if std::env::var("STICKSLIP_TEST_TMPFS").as_deref() != Ok("1") {
        eprintln!("an_unwritable_…: set STICKSLIP_TEST_TMPFS=1 (root, mounts a tmpfs) to run it");
        return;
    }
    let d = scratch("read-only");
    let mnt = d.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let ok = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            "size=64k,ro",
            "tmpfs",
            mnt.to_str().unwrap(),
        ])
        .status()
        .unwrap()
        .success();
    assert!(ok, "mount a read-only tmpfs");
    let _unmount = Unmount(mnt.clone());
    let cfg = write_config(&d, "r.toml", &sim_config(2, 100, ""));
    let out = mnt.join("ds");
    let o = stickslip(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains(out.to_str().unwrap()) && msg.contains("Read-only file system"),
        "{msg}"
    );
    assert_eq!(
        msg.matches("Read-only file system").count(),
        1,
        "reason said twice: {msg}"
    );
}

/// The smoke simulation (time series and segments) on four jobs, two per part.
const SIDE_TABLES: &str = "kind = \"simulate\"\n[params]\nvb = 0.18\nt1 = 0.75\n\
    [grid]\nkc1 = [0.0, 5.0, 1.0, 3.0]\n[simulate]\nt_end = 40.0\nsettle = 20.0\n\
    output_interval = 0.5\nsegment_settle = 10.0\n[[simulate.schedule]]\nt = 20.0\nkc1 = 2.0\n\
    [output]\npart_rows = 2\n";

/// A main part whose side part is truncated or deleted is incomplete: `status` says so and
/// exits 1 with --require-complete, `run --resume` removes it with its side parts and
/// computes its jobs again, giving every table of an uninterrupted run.
#[test]
fn a_corrupt_or_missing_side_part_makes_its_main_part_incomplete() {
    let d = scratch("side-parts");
    let cfg = write_config(&d, "s.toml", SIDE_TABLES);
    let c = cfg.to_str().unwrap();
    let out = d.join("ds");
    let o_s = out.to_str().unwrap();
    let o = stickslip(&["run", c, "--out", o_s, "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let tables = || {
        ["", "timeseries", "segments"]
            .map(|t| read(&out.join(t)).rows)
            .to_vec()
    };
    let expected = tables();
    assert!(expected.iter().all(|t| !t.is_empty()));
    let first = "part-000000000000-000000000002.parquet";
    let second = "part-000000000002-000000000004.parquet";
    // a truncated time-series part
    let f = std::fs::File::options()
        .write(true)
        .open(out.join("timeseries").join(first))
        .unwrap();
    f.set_len(50).unwrap();
    drop(f);
    let o = stickslip(&["status", o_s, "--require-complete"]);
    let text = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains(&format!("incomplete: {}", out.join(first).display()))
            && text.contains("jobs:     2 of 4 present"),
        "{text}"
    );
    let o = stickslip(&["run", c, "--out", o_s, "--resume"]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{msg}");
    assert!(
        msg.contains("moved it to") && msg.contains("was incomplete"),
        "{msg}"
    );
    assert!(
        out.join("timeseries")
            .join(format!(".corrupt-{first}"))
            .exists()
    );
    assert_eq!(tables(), expected);
    // a deleted segments part
    std::fs::remove_file(out.join("segments").join(second)).unwrap();
    let o = stickslip(&["status", o_s, "--require-complete"]);
    let text = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains(&format!("segments/{second} is missing")),
        "{text}"
    );
    // without --resume the shard's parts are refused as before
    let o = stickslip(&["run", c, "--out", o_s]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = stickslip(&["run", c, "--out", o_s, "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(tables(), expected);
    let o = stickslip(&["status", o_s, "--require-complete"]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
}

/// A copy of a part (`part-… (1).parquet`, or under another part's name) and a part of
/// another dataset whose jobs overlap are reported by `status` (exit 1 with
/// --require-complete) and refused by `run --resume` (exit 2), naming the files.
#[test]
fn duplicated_and_overlapping_parts_are_reported_and_refused() {
    let d = scratch("duplicates");
    let cfg = root().join("configs/smoke/eigen.toml");
    let c = cfg.to_str().unwrap();
    let out = d.join("ds");
    let o_s = out.to_str().unwrap();
    let o = stickslip(&["run", c, "--out", o_s, "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let expected = read(&out);
    let part = out.join("part-000000000000-000000000012.parquet");
    let half = d.join("half");
    let o = stickslip(&[
        "run",
        c,
        "--out",
        half.to_str().unwrap(),
        "--shard",
        "0/2",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let half_part = "part-000000000000-000000000006.parquet";
    let cases = [
        ("part-000000000000-000000000012 (1).parquet", part.clone()),
        ("part-000000000000-000000000004.parquet", part.clone()),
        (half_part, half.join(half_part)),
    ];
    for (name, from) in cases {
        let copy = out.join(name);
        std::fs::copy(&from, &copy).unwrap();
        let o = stickslip(&["status", o_s, "--require-complete"]);
        let text = stdout(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: {text}");
        assert!(text.contains(&copy.display().to_string()), "{name}: {text}");
        let o = stickslip(&["run", c, "--out", o_s, "--resume"]);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {msg}");
        assert!(msg.contains(&copy.display().to_string()), "{name}: {msg}");
        if name == half_part {
            assert!(
                msg.contains(&part.display().to_string()) && msg.contains("same jobs"),
                "{msg}"
            );
        }
        std::fs::remove_file(&copy).unwrap();
    }
    assert_eq!(read(&out), expected);
    let o = stickslip(&["status", o_s, "--require-complete"]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
}

/// `status` of one shard of 10^5 (and of 10^15) over 10^9 jobs: a few lines, the missing
/// shards as SLURM index ranges, in well under a second's work per shard count.
#[test]
fn status_output_does_not_grow_with_the_shard_count() {
    let d = scratch("many-shards");
    let cfg = write_config(
        &d,
        "p.toml",
        "kind = \"points\"\n[grid]\nkc1 = { linspace = [0, 1, 1000000000] }\n",
    );
    let c = cfg.to_str().unwrap();
    let big = "1000000000000000";
    for (shard, n, lines) in [
        (
            "0/100000",
            "100000",
            [
                "  0/100000  jobs 0..10000  complete (10000/10000)".to_string(),
                "  1/100000 … 99999/100000  jobs 10000..1000000000  missing (0/999990000)".into(),
                "  99999 of 100000 shards incomplete; resubmit exactly those:".into(),
                "    sbatch --array=1-99999 scripts/slurm/sweep-array.sbatch".into(),
            ],
        ),
        // the shard of 10^15 that holds job 0; with more shards than jobs the array also
        // names the shards without a job between those with one
        (
            "999999/1000000000000000",
            big,
            [
                format!("  0/{big} … 1999998/{big}  jobs 0..1  complete (1/1)"),
                format!(
                    "  1999999/{big} … 999999999999999/{big}  jobs 1..1000000000  missing (0/999999999)"
                ),
                format!("  999999999 of {big} shards incomplete; resubmit exactly those:"),
                "    sbatch --array=1999999-999999999999999 scripts/slurm/sweep-array.sbatch"
                    .into(),
            ],
        ),
    ] {
        let out = d.join(format!("ds{n}"));
        let o_s = out.to_str().unwrap();
        let o = stickslip(&["run", c, "--out", o_s, "--shard", shard, "-q"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let t0 = Instant::now();
        let o = stickslip(&["status", o_s]);
        let took = t0.elapsed();
        let text = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{text}");
        assert!(took < Duration::from_secs(10), "{took:?}");
        assert!(text.lines().count() < 40 && text.len() < 4000, "{text}");
        for l in lines {
            assert!(
                text.lines().any(|t| t.starts_with(&l)),
                "no `{l}` in:\n{text}"
            );
        }
    }
}
