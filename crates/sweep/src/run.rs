//! Running a plan: shard selection, the shard's lock, resume, parallel jobs with one ordered
//! writer, graceful stop on a signal, progress.
//!
//! Workers take jobs one (or, for cheap kinds, a chunk) at a time and may run at most a
//! bounded number of jobs ahead of the writer ([`crate::ordered`]): a slow job never idles
//! the other cores, memory stays bounded whatever the number of jobs, and rows are written
//! in job-id order, identical for any number of threads. On SIGTERM or SIGINT no job is
//! started any more; the writer saves every row of the jobs finished within the grace
//! period, renames the part into place and the run reports what it saved.

use crate::config::Plan;
use crate::dataset::{self, DatasetError, PartInfo, PartWriter, RunMeta, keys};
use crate::grid::shard_range;
use crate::lock::{LockError, lock_shard};
use crate::ordered::{self, OrderedError, Outcome, Positions};
use crate::signals::StopRequest;
use crate::table::JobOutput;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
/// Most worker threads of a run (`--threads`, `RAYON_NUM_THREADS`): more than any node's
/// cores, and far below what the system refuses to start (100 000 threads took the run seconds
/// to fail).
pub const MAX_THREADS: u32 = 4096;

/// How to report progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Nothing at all.
    Quiet,
    /// A bar when stderr is a terminal, plain periodic lines otherwise.
    Auto,
}

/// Options of `stickslip run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (`None`: all cores, or `RAYON_NUM_THREADS` when set).
    pub threads: Option<usize>,
    /// Shard (index, count).
    pub shard: (u64, u64),
    /// Continue a previous run in `out`.
    pub resume: bool,
    /// Progress reporting.
    pub progress: Progress,
    /// Set by a signal: stop handing out jobs, save what is computed.
    pub stop: StopRequest,
    /// After a stop request, how long jobs already running may take to finish.
    pub grace: Duration,
    /// Resume or add shards to a dataset written by other code (another version or commit).
    pub allow_code_change: bool,
}

impl RunOptions {
    /// Options for `out` with the defaults of `stickslip run`.
    pub fn new(out: PathBuf) -> Self {
        Self {
            out,
            threads: None,
            shard: (0, 1),
            resume: false,
            progress: Progress::Quiet,
            stop: StopRequest::new(),
            grace: Duration::from_secs(5),
            allow_code_change: false,
        }
    }
}

/// Why a run could not proceed (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Reading or writing the dataset failed.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// Another process writes this shard.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The directory holds results of a different plan.
    #[error(
        "{dir} holds results of a different plan ({file}, written from {found_file}): {differences}. \
         Refusing to mix them: choose another --out, or delete the directory"
    )]
    ConfigChanged {
        /// The directory.
        dir: PathBuf,
        /// A part file of the other plan.
        file: PathBuf,
        /// Config file recorded there.
        found_file: String,
        /// What differs, `key: old -> new`.
        differences: String,
    },
    /// The directory holds results of other code.
    #[error(
        "{dir} holds results computed by stickslip {found} ({file}); this is stickslip {expected}. \
         Refusing to join rows computed by different code: choose another --out, or pass \
         --allow-code-change if you know the rows are computed the same way"
    )]
    CodeChanged {
        /// The directory.
        dir: PathBuf,
        /// A part file written by the other code.
        file: PathBuf,
        /// Code recorded there.
        found: String,
        /// This code.
        expected: String,
    },
    /// Without --resume, the directory already holds parts of this shard.
    #[error(
        "{dir} already holds {parts} part file(s) with jobs of this shard; \
         pass --resume to continue that run, or choose another --out"
    )]
    Exists {
        /// The directory.
        dir: PathBuf,
        /// How many parts.
        parts: usize,
    },
    /// A `.parquet` file that is not one of the dataset's parts sits among them.
    #[error(
        "{path} is not a part file of this dataset ({why}): readers of {dir}/*.parquet would \
         read it as rows of this dataset. Move it out of the dataset directory"
    )]
    Foreign {
        /// The directory.
        dir: PathBuf,
        /// The file.
        path: PathBuf,
        /// Why it is not a part.
        why: String,
    },
    /// Two parts of one table hold some of the same jobs (a part copied in from another
    /// dataset of the same plan).
    #[error(
        "{first} (jobs {first_jobs}) and {second} (jobs {second_jobs}) hold the same jobs: \
         readers would read their rows twice. Move one of them out of the dataset directory"
    )]
    Overlap {
        /// One part.
        first: PathBuf,
        /// Its jobs, `a..b`.
        first_jobs: String,
        /// The other part.
        second: PathBuf,
        /// Its jobs.
        second_jobs: String,
    },
    /// A worker thread could not be started.
    #[error("cannot start {threads} worker threads: {message}")]
    Pool {
        /// Requested threads.
        threads: usize,
        /// Why.
        message: String,
    },
    /// A job panicked outside its own guard.
    #[error("job {0} panicked outside its guard (a bug); rows before it are saved")]
    WorkerPanic(u64),
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Jobs of the shard.
    pub jobs: u64,
    /// Jobs already present from an earlier run (resume).
    pub resumed: u64,
    /// Jobs computed now.
    pub ran: u64,
    /// Jobs with a failed row (in the whole shard, including resumed parts).
    pub failed: u64,
    /// Rows written now.
    pub rows: u64,
    /// Wall time.
    pub wall: Duration,
    /// Output directory.
    pub out: PathBuf,
    /// Set when a stop request ended the run early: the jobs not computed.
    pub stopped: Option<Stopped>,
    /// Corrupt part files of the shard moved aside (from, to, why); their jobs are computed
    /// again.
    pub moved_aside: Vec<(PathBuf, PathBuf, String)>,
    /// Main parts of the shard removed, with their side parts, because a side part was
    /// missing or unreadable (path, what was missing); their jobs are computed again.
    pub recomputed: Vec<(PathBuf, String)>,
}

/// The part of a shard a stopped run left to do.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stopped {
    /// Jobs of the shard still missing.
    pub missing: u64,
    /// Jobs started but not saved when the grace period ended: still running, or finished
    /// behind one that was (rows are saved in job order; their results are dropped).
    pub abandoned: u64,
}

struct Counters {
    done: AtomicU64,
    failed: AtomicU64,
    rows: AtomicU64,
}

fn mkdir(p: &Path) -> Result<(), DatasetError> {
    std::fs::create_dir_all(p).map_err(|source| DatasetError::Io {
        what: "cannot create",
        path: p.to_path_buf(),
        source,
    })
}

/// `key: old -> new` for every setting that differs between the recorded plan and this one.
fn plan_differences(recorded: Option<&String>, plan: &Plan) -> String {
    let Some(recorded) = recorded else {
        return "the parts carry no resolved plan (written by an older stickslip)".into();
    };
    let parse = |t: &str| -> std::collections::BTreeMap<String, String> {
        t.lines()
            .filter_map(|l| l.split_once(" = "))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    };
    let (old, new) = (parse(recorded), parse(&plan.resolved_text()));
    let mut diffs = Vec::new();
    for (k, v) in &new {
        match old.get(k) {
            Some(o) if o == v => {}
            Some(o) => diffs.push(format!("{k}: {o} -> {v}")),
            None => diffs.push(format!("{k}: (absent) -> {v}")),
        }
    }
    for (k, o) in &old {
        if !new.contains_key(k) {
            diffs.push(format!("{k}: {o} -> (absent)"));
        }
    }
    if diffs.is_empty() {
        "the fingerprints differ".into()
    } else {
        diffs.join("; ")
    }
}

/// Refuse parts of another plan or other code (every part of the directory: resumed shards
/// and shards added later must be of the same plan and code).
fn check_compatible(plan: &Plan, opts: &RunOptions, parts: &[&PartInfo]) -> Result<(), RunError> {
    let code = crate::code_version();
    for p in parts {
        if p.hash != plan.hash {
            return Err(RunError::ConfigChanged {
                dir: opts.out.clone(),
                file: p.path.clone(),
                found_file: p
                    .meta
                    .get(keys::CONFIG_FILE)
                    .cloned()
                    .unwrap_or_else(|| "an unknown file".into()),
                differences: plan_differences(p.meta.get(keys::PLAN), plan),
            });
        }
        let found = p.meta.get(keys::CODE).cloned().unwrap_or_else(|| {
            format!(
                "{} (commit unknown)",
                p.meta.get(keys::VERSION).map_or("?", |v| v)
            )
        });
        if found != code && !opts.allow_code_change {
            return Err(RunError::CodeChanged {
                dir: opts.out.clone(),
                file: p.path.clone(),
                found,
                expected: code,
            });
        }
    }
    Ok(())
}

/// Run `plan` (or one shard of it) into `opts.out`.
pub fn run(plan: &Plan, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let t0 = Instant::now();
    let dir = &opts.out;
    let side = plan.task.side_tables();
    mkdir(dir)?;
    for t in &side {
        mkdir(&dir.join(t.name))?;
    }
    let total = plan.grid.total;
    let (index, count) = opts.shard;
    let range = shard_range(total, index, count);
    // One writer per shard and directory, held until this function returns.
    let _lock = lock_shard(dir, index, count, total)?;

    let scan = dataset::scan(dir)?;
    if let Some((path, why)) = scan.foreign.first() {
        return Err(RunError::Foreign {
            dir: dir.clone(),
            path: path.clone(),
            why: why.clone(),
        });
    }
    if let Some((a, b)) = scan.overlaps().first() {
        return Err(RunError::Overlap {
            first: a.path.clone(),
            first_jobs: format!("{}..{}", a.start, a.end),
            second: b.path.clone(),
            second_jobs: format!("{}..{}", b.start, b.end),
        });
    }
    let every: Vec<&PartInfo> = scan
        .parts
        .iter()
        .chain(scan.side.values().flatten())
        .collect();
    check_compatible(plan, opts, &every)?;
    let in_range = |a: u64, b: u64| a < range.1 && b > range.0;
    let side_names: Vec<&str> = side.iter().map(|t| t.name).collect();
    let (complete, incomplete) = scan.completeness(&side_names);
    let mine: Vec<&PartInfo> = complete
        .into_iter()
        .filter(|p| in_range(p.start, p.end))
        .collect();
    let incomplete: Vec<_> = incomplete
        .into_iter()
        .filter(|i| in_range(i.part.start, i.part.end))
        .collect();
    if !opts.resume && (!mine.is_empty() || !incomplete.is_empty()) {
        return Err(RunError::Exists {
            dir: dir.clone(),
            parts: mine.len() + incomplete.len(),
        });
    }
    // Main parts of the shard lacking a side part: removed first (their rename was the
    // commit, so a crash from here on leaves side parts without a main part, removed below
    // or by the next resume), their jobs computed again.
    let mut recomputed = Vec::new();
    for i in &incomplete {
        std::fs::remove_file(&i.part.path).map_err(|source| DatasetError::Io {
            what: "cannot remove the incomplete part",
            path: i.part.path.clone(),
            source,
        })?;
        recomputed.push((i.part.path.clone(), i.why.clone()));
    }
    // Corrupt part files (truncated, overwritten) of the shard: moved aside under a hidden
    // name, so that readers of DIR/*.parquet are not broken by them; their jobs are computed
    // again.
    let mut moved_aside = Vec::new();
    for (path, why) in &scan.invalid {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !dataset::parse_part_name(&name).is_some_and(|(a, b)| in_range(a, b)) {
            continue;
        }
        let aside = path.with_file_name(format!(".corrupt-{name}"));
        std::fs::rename(path, &aside).map_err(|source| DatasetError::Io {
            what: "cannot move the corrupt part aside",
            path: path.clone(),
            source,
        })?;
        moved_aside.push((path.clone(), aside, why.clone()));
    }
    // Stray temporary files and orphaned side-table parts of this shard: a killed run's, and
    // those of the incomplete main parts removed above.
    for t in &scan.temps {
        let start = t.file_name().and_then(|n| n.to_str()).and_then(|n| {
            n.strip_prefix(".tmp-part-")?
                .strip_suffix(".parquet")?
                .parse::<u64>()
                .ok()
        });
        if start.is_some_and(|s| s >= range.0 && s < range.1) {
            let _ = std::fs::remove_file(t);
        }
    }
    let removed: std::collections::BTreeSet<(u64, u64)> = incomplete
        .iter()
        .map(|i| (i.part.start, i.part.end))
        .collect();
    let committed: std::collections::BTreeSet<(u64, u64)> = scan
        .parts
        .iter()
        .map(|p| (p.start, p.end))
        .filter(|r| !removed.contains(r))
        .collect();
    for s in scan.side.values().flatten() {
        if !committed.contains(&(s.start, s.end)) && in_range(s.start, s.end) {
            let _ = std::fs::remove_file(&s.path);
        }
    }
    let covered = dataset::union(mine.iter().map(|p| (p.start, p.end)));
    let todo = dataset::missing(range, &covered);
    let resumed = dataset::overlap(range, &covered);
    let prior_failed: u64 = mine.iter().map(|p| p.failed_jobs).sum();

    let workers = match opts.threads {
        Some(t) if t > 0 => t,
        _ => std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&t| t > 0 && t <= MAX_THREADS as usize)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    // Heavy jobs (seconds) one at a time, a few per worker ahead; light ones in chunks.
    let (chunk, lookahead) = if plan.task.heavy() {
        (1, (workers * 4).max(16))
    } else {
        (64, (workers * 256).max(4096))
    };

    let meta = RunMeta {
        pairs: vec![
            (keys::VERSION, env!("CARGO_PKG_VERSION").to_string()),
            (keys::CODE, crate::code_version()),
            (keys::KIND, plan.task.kind().to_string()),
            (keys::CONFIG, plan.text.clone()),
            (keys::CONFIG_HASH, plan.hash.clone()),
            (keys::PLAN, plan.resolved_text()),
            (keys::CONFIG_FILE, plan.path.display().to_string()),
            (keys::SHARD, format!("{index}/{count}")),
            (keys::SHARD_JOBS, format!("{}..{}", range.0, range.1)),
            (keys::TOTAL_JOBS, total.to_string()),
        ],
        row_group_rows: plan.output.row_group_rows,
    };
    let columns = plan.task.columns();
    let mut writer = PartWriter::new(
        dir,
        &columns,
        &side,
        meta,
        plan.output.part_rows,
        plan.output.part_seconds,
    );
    let counters = Arc::new(Counters {
        done: AtomicU64::new(0),
        failed: AtomicU64::new(0),
        rows: AtomicU64::new(0),
    });
    let positions = Positions::new(&todo);
    let to_run = positions.len();
    let quit_reporter = Arc::new(AtomicBool::new(false));
    let reporter = (opts.progress == Progress::Auto).then(|| {
        let (c, s) = (counters.clone(), quit_reporter.clone());
        std::thread::spawn(move || report(&c, &s, to_run, resumed))
    });

    let mut task = plan.task.clone();
    task.set_job_threads((workers / to_run.clamp(1, workers.max(1) as u64) as usize).max(1));
    let job_plan = Arc::new((task, plan.grid.clone()));
    let compute: Arc<dyn Fn(u64) -> JobOutput + Send + Sync> =
        Arc::new(move |id| job_plan.0.run(id, &job_plan.1.point(id)));
    let mut sink = |_id: u64, o: &JobOutput| -> Result<(), DatasetError> {
        writer.push(o)?;
        counters
            .rows
            .fetch_add(o.main.len() as u64, Ordering::Relaxed);
        if !o.is_ok() {
            counters.failed.fetch_add(1, Ordering::Relaxed);
        }
        counters.done.fetch_add(1, Ordering::Relaxed);
        Ok(())
    };
    let outcome = ordered::run_ordered(
        &positions,
        &ordered::Options {
            threads: workers,
            chunk,
            lookahead,
            grace: opts.grace,
            // cheap jobs: the writer runs chunks too, so `threads` cores are busy, not more
            consumer_computes: !plan.task.heavy(),
        },
        &opts.stop.flag,
        compute,
        &mut sink,
    );
    // Whatever happened, the rows handed to the writer are saved.
    let closed = writer.close();
    quit_reporter.store(true, Ordering::Relaxed);
    if let Some(r) = reporter {
        let _ = r.join();
    }
    let outcome = match outcome {
        Ok(o) => o,
        Err(OrderedError::Sink(e)) => return Err(e.into()),
        Err(OrderedError::Spawn { source, .. }) => {
            return Err(RunError::Pool {
                threads: workers,
                message: source.to_string(),
            });
        }
        Err(OrderedError::WorkerPanic { job_id }) => return Err(RunError::WorkerPanic(job_id)),
    };
    closed?;
    let ran = counters.done.load(Ordering::Relaxed);
    let stopped = match outcome {
        Outcome::Complete => None,
        Outcome::Stopped { abandoned, .. } => Some(Stopped {
            missing: to_run - ran,
            abandoned,
        }),
    };
    Ok(RunSummary {
        jobs: range.1 - range.0,
        resumed,
        ran,
        failed: prior_failed + counters.failed.load(Ordering::Relaxed),
        rows: counters.rows.load(Ordering::Relaxed),
        wall: t0.elapsed(),
        out: dir.clone(),
        stopped,
        moved_aside,
        recomputed,
    })
}

fn report(c: &Counters, stop: &AtomicBool, total: u64, resumed: u64) {
    let t0 = Instant::now();
    if std::io::stderr().is_terminal() {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} jobs  {prefix}  ETA {eta}  {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        while !stop.load(Ordering::Relaxed) {
            let d = c.done.load(Ordering::Relaxed);
            bar.set_position(d);
            bar.set_prefix(format!(
                "{:.1} jobs/s",
                d as f64 / t0.elapsed().as_secs_f64().max(1e-9)
            ));
            let f = c.failed.load(Ordering::Relaxed);
            if f > 0 {
                bar.set_message(format!("{f} failed"));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        bar.set_position(c.done.load(Ordering::Relaxed));
        bar.finish_and_clear();
    } else {
        let every = Duration::from_secs(10);
        let mut next = every;
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(20));
            let el = t0.elapsed();
            if el >= next {
                next += every;
                let d = c.done.load(Ordering::Relaxed);
                let rate = d as f64 / el.as_secs_f64();
                let eta = if rate > 0.0 {
                    format!("{:.0} s", (total - d.min(total)) as f64 / rate)
                } else {
                    "?".into()
                };
                eprintln!(
                    "stickslip: {d}/{total} jobs ({:.1}%), {} failed, {rate:.1} jobs/s, ETA {eta}{}",
                    100.0 * d as f64 / total.max(1) as f64,
                    c.failed.load(Ordering::Relaxed),
                    if resumed > 0 {
                        format!(" ({resumed} done before resume)")
                    } else {
                        String::new()
                    }
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn part(plan: &Plan, code: Option<&str>) -> PartInfo {
        let mut meta = BTreeMap::new();
        meta.insert(keys::PLAN.to_string(), plan.resolved_text());
        if let Some(c) = code {
            meta.insert(keys::CODE.to_string(), c.to_string());
        }
        meta.insert(keys::VERSION.to_string(), "0.0.1".to_string());
        PartInfo {
            path: PathBuf::from("d/part-000000000000-000000000001.parquet"),
            start: 0,
            end: 1,
            rows: 1,
            failed_jobs: 0,
            hash: plan.hash.clone(),
            shard: (0, 1),
            total_jobs: 2,
            meta,
        }
    }

    #[test]
    fn parts_of_other_code_are_refused_unless_allowed() {
        let plan = Plan::from_str(
            Path::new("t.toml"),
            "kind = \"points\"\n[grid]\nkc1 = [1, 2]\n",
        )
        .unwrap();
        let mut opts = RunOptions::new(PathBuf::from("d"));
        let same = part(&plan, Some(&crate::code_version()));
        assert!(check_compatible(&plan, &opts, &[&same]).is_ok());
        let other = part(&plan, Some("0.0.9 (0123abc)"));
        let e = check_compatible(&plan, &opts, &[&same, &other]).unwrap_err();
        assert!(matches!(e, RunError::CodeChanged { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("0.0.9 (0123abc)") && msg.contains("--allow-code-change"),
            "{msg}"
        );
        let unrecorded = part(&plan, None);
        assert!(check_compatible(&plan, &opts, &[&unrecorded]).is_err());
        opts.allow_code_change = true;
        assert!(check_compatible(&plan, &opts, &[&other, &unrecorded]).is_ok());
    }

    #[test]
    fn a_main_part_without_a_readable_side_part_is_computed_again() {
        let dir = std::env::temp_dir().join(format!("stickslip-side-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let plan = Plan::from_str(
            Path::new("toy.toml"),
            "kind = \"toy\"\n[grid]\nkc1 = [1, 2, 3, 4]\n[toy]\ncopies = 2\n\
             [output]\npart_rows = 2\n",
        )
        .unwrap();
        let opts = RunOptions {
            threads: Some(1),
            ..RunOptions::new(dir.clone())
        };
        run(&plan, &opts).unwrap();
        let resume = RunOptions {
            resume: true,
            ..opts
        };
        let main = dir.join(dataset::part_name(2, 4));
        let side = dir.join("copies").join(dataset::part_name(2, 4));
        let whole = |dir: &Path| {
            let scan = dataset::scan(dir).unwrap();
            let (complete, incomplete) = scan.completeness(&["copies"]);
            let side: u64 = scan.side["copies"].iter().map(|p| p.rows).sum();
            (complete.len(), incomplete.len(), side)
        };
        assert_eq!(whole(&dir), (2, 0, 8));
        // deleted
        std::fs::remove_file(&side).unwrap();
        assert_eq!(whole(&dir), (1, 1, 4));
        let s = run(&plan, &resume).unwrap();
        assert_eq!((s.resumed, s.ran, s.recomputed.len()), (2, 2, 1), "{s:?}");
        assert_eq!(s.recomputed[0].0, main);
        assert!(s.recomputed[0].1.contains("is missing"), "{s:?}");
        assert_eq!(whole(&dir), (2, 0, 8));
        // unreadable
        std::fs::write(&side, b"PAR1").unwrap();
        let s = run(&plan, &resume).unwrap();
        assert_eq!((s.resumed, s.ran), (2, 2), "{s:?}");
        assert_eq!((s.recomputed.len(), s.moved_aside.len()), (1, 1), "{s:?}");
        assert_eq!(s.moved_aside[0].0, side);
        assert_eq!(whole(&dir), (2, 0, 8));
        // nothing left to do
        let s = run(&plan, &resume).unwrap();
        assert_eq!((s.resumed, s.ran), (4, 0), "{s:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_changed_plan_names_what_differs() {
        let a = Plan::from_str(
            Path::new("a.toml"),
            "kind = \"eigen\"\n[grid]\nkc1 = [1, 2]\n",
        )
        .unwrap();
        let b = Plan::from_str(
            Path::new("b.toml"),
            "kind = \"eigen\"\n[params]\nt1 = 2\n[grid]\nkc1 = [1, 3]\n",
        )
        .unwrap();
        let opts = RunOptions::new(PathBuf::from("d"));
        let e =
            check_compatible(&b, &opts, &[&part(&a, Some(&crate::code_version()))]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("params.t1: 0.75 -> 2"), "{msg}");
        assert!(
            msg.contains("grid.0.kc1: list [1, 2] -> list [1, 3]"),
            "{msg}"
        );
    }
}
