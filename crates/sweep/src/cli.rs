//! The command line of `stickslip`: `run`, `plan`, `inspect`, `plot`.

use crate::config::{ConfigError, Plan};
use crate::dataset::{self, keys};
use crate::grid::shard_range;
use crate::kinds::RowsPerJob;
use crate::run::{Progress, RunError, RunOptions};
use crate::signals::StopRequest;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// `println!` that treats a closed stdout (`stickslip status DIR | head`) as the end of the
/// output: exit 0 quietly, as `head` intends, instead of panicking. Other write errors are
/// reported on stderr and exit 2.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("stickslip: error: cannot write to stdout: {e}");
            std::process::exit(2);
        }
    }};
}

/// Parameter sweeps of the LuGre friction oscillator with delayed feedback.
///
/// Exit codes: 0 every job ok; 1 some jobs failed (their rows say why); 2 bad config or usage,
/// or the run could not proceed (the message says why).
#[derive(Parser, Debug)]
#[command(name = "stickslip", version, about, long_about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the jobs of one or more configs and write Parquet datasets.
    Run {
        /// Config file(s) (TOML; see docs/config.md).
        #[arg(required = true)]
        configs: Vec<PathBuf>,
        /// Output directory [default: results/<config file stem>/; with several configs,
        /// DIR/<stem>/].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Threads that run jobs, 1 to 4096 (for kinds of cheap jobs the writer is one of them,
        /// so N threads keep N cores busy) [default: all cores, or RAYON_NUM_THREADS].
        #[arg(long, value_name = "N",
              value_parser = clap::value_parser!(u32).range(1..=crate::run::MAX_THREADS as i64))]
        threads: Option<u32>,
        /// Run only shard I of N (0-based), a contiguous slice of the job ids [default: from
        /// SLURM_ARRAY_TASK_ID (minus SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_COUNT, else 0/1].
        #[arg(long, value_name = "I/N", value_parser = parse_shard)]
        shard: Option<(u64, u64)>,
        /// Continue an interrupted run in DIR: skip jobs present in complete part files.
        #[arg(long)]
        resume: bool,
        /// Print nothing (no progress, no summary).
        #[arg(long, short)]
        quiet: bool,
        /// On SIGTERM or SIGINT, how long jobs already running may take to finish before
        /// their rows are given up (the rows of finished jobs are always saved).
        #[arg(long, value_name = "SECONDS", default_value_t = 5.0, value_parser = parse_grace)]
        grace: f64,
        /// Resume (or add shards to) a dataset written by another stickslip version or
        /// commit. Only for rows known to be computed the same way.
        #[arg(long)]
        allow_code_change: bool,
    },
    /// Validate a config and print its axes, job count and rough cost; run nothing.
    Plan {
        /// Config file(s).
        #[arg(required = true)]
        configs: Vec<PathBuf>,
    },
    /// Describe a dataset: schema, rows, status counts, provenance, shard coverage, and the
    /// commands that finish the missing shards (alias: `status`).
    #[command(visible_alias = "status")]
    Inspect {
        /// Dataset directory.
        dir: PathBuf,
        /// Also print the config text stored in the dataset.
        #[arg(long)]
        config: bool,
        /// Exit with 1 unless every job of the grid is present and every `*.parquet` file is
        /// a readable part of the dataset (no copies, strays, overlapping or incomplete parts).
        #[arg(long)]
        require_complete: bool,
    },
    /// Draw the figure that fits a dataset's kind (see docs/reproduction.md).
    Plot {
        /// Dataset directory.
        dir: PathBuf,
        /// Output image, .png or .svg [default: DIR/plot.png].
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// A second dataset: an `eigen` grid for hopf_curve (shades the stable region), a
        /// `critical_velocity` or `criticality` dataset for continuation (marks the Hopf
        /// points), a `continuation` dataset for periodic_orbit (the simulated amplitudes).
        #[arg(long, value_name = "DIR2")]
        with: Option<PathBuf>,
    },
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: expected I/N, e.g. 0/4"))?;
    let i: u64 = i
        .trim()
        .parse()
        .map_err(|_| format!("`{i}` is not a shard index"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}` is not a shard count"))?;
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need N >= 1 and 0 <= I < N"));
    }
    Ok((i, n))
}

/// Shard from the SLURM array environment, if set.
fn slurm_shard() -> Result<Option<(u64, u64)>, CliError> {
    let get = |k: &str| std::env::var(k).ok();
    let (Some(id), Some(count)) = (get("SLURM_ARRAY_TASK_ID"), get("SLURM_ARRAY_TASK_COUNT"))
    else {
        return Ok(None);
    };
    let bad = |what: String| CliError::Usage(format!("SLURM array environment: {what}"));
    let id: u64 = id
        .parse()
        .map_err(|_| bad(format!("SLURM_ARRAY_TASK_ID = `{id}`")))?;
    let count: u64 = count
        .parse()
        .map_err(|_| bad(format!("SLURM_ARRAY_TASK_COUNT = `{count}`")))?;
    let min: u64 = match get("SLURM_ARRAY_TASK_MIN") {
        Some(m) => m
            .parse()
            .map_err(|_| bad(format!("SLURM_ARRAY_TASK_MIN = `{m}`")))?,
        None => 0,
    };
    let i = id
        .checked_sub(min)
        .ok_or_else(|| bad("task id below the minimum".into()))?;
    parse_shard(&format!("{i}/{count}")).map(Some).map_err(bad)
}

/// Errors of the CLI; each maps to an exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Bad usage.
    #[error("{0}")]
    Usage(String),
    /// The run could not proceed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The dataset could not be read.
    #[error(transparent)]
    Dataset(#[from] dataset::DatasetError),
    /// The dataset could not be plotted.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// The signal handlers could not be installed.
    #[error("cannot install the SIGTERM/SIGINT handlers: {0}")]
    Signals(String),
}

impl CliError {
    /// The exit code (always 2: bad config, usage or an unworkable run).
    pub fn exit_code(&self) -> u8 {
        2
    }
}

fn parse_grace(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && (0.0..=3600.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{s} is out of range: must be between 0 and 3600 seconds"
        ))
    }
}

/// Parse the arguments and run; `Ok(exit code)`.
pub fn main_with(cli: Cli) -> Result<u8, CliError> {
    match cli.command {
        Command::Run {
            configs,
            out,
            threads,
            shard,
            resume,
            quiet,
            grace,
            allow_code_change,
        } => {
            // SIGTERM (a scheduler's time limit) and SIGINT stop the run gracefully.
            let stop = StopRequest::install().map_err(|e| CliError::Signals(e.to_string()))?;
            // Validate every config before running any.
            let plans = configs
                .iter()
                .map(|c| Plan::from_file(c))
                .collect::<Result<Vec<_>, _>>()?;
            let shard = match shard {
                Some(s) => s,
                None => slurm_shard()?.unwrap_or((0, 1)),
            };
            let several = plans.len() > 1;
            let dirs: Vec<PathBuf> = plans
                .iter()
                .map(|plan| match (&out, several) {
                    (Some(d), false) => d.clone(),
                    (Some(d), true) => d.join(plan.stem()),
                    (None, _) => Path::new("results").join(plan.stem()),
                })
                .collect();
            // two configs of one file stem would write one dataset directory: refused before
            // any of them runs
            for (i, d) in dirs.iter().enumerate() {
                if let Some(j) = dirs[..i].iter().position(|e| e == d) {
                    return Err(CliError::Usage(format!(
                        "{} and {} would both write {}: give configs with different file names \
                         (each dataset goes to <out>/<file stem>/), or run them one at a time",
                        configs[j].display(),
                        configs[i].display(),
                        d.display()
                    )));
                }
            }
            let mut code = 0;
            for (plan, dir) in plans.iter().zip(dirs) {
                let opts = RunOptions {
                    out: dir,
                    threads: threads.map(|t| t as usize),
                    shard,
                    resume,
                    progress: if quiet {
                        Progress::Quiet
                    } else {
                        Progress::Auto
                    },
                    stop: stop.clone(),
                    grace: Duration::from_secs_f64(grace),
                    allow_code_change,
                };
                let s = crate::run::run(plan, &opts)?;
                for (path, why) in &s.recomputed {
                    eprintln!(
                        "stickslip: warning: {} was incomplete ({why}); removed it with its side parts and computed its jobs again",
                        path.display()
                    );
                }
                for (path, aside, why) in &s.moved_aside {
                    eprintln!(
                        "stickslip: warning: {} was not a readable part ({why}); moved it to {} and computed its jobs again",
                        path.display(),
                        aside.display()
                    );
                }
                if let Some(st) = &s.stopped {
                    let sig = stop.signal_name().unwrap_or("a stop request");
                    eprintln!(
                        "stickslip: stopped by {sig}: saved {} jobs ({} rows) into {}; {} jobs of this shard are missing{}. \
                         Run the same command with --resume to complete it.",
                        s.ran,
                        s.rows,
                        s.out.display(),
                        st.missing,
                        if st.abandoned > 0 {
                            format!(
                                " ({} started jobs were not saved: still running when the {grace} s grace period ended, or finished behind one that was, since rows are saved in job order)",
                                st.abandoned
                            )
                        } else {
                            String::new()
                        }
                    );
                    return Ok(stop.exit_code().unwrap_or(143));
                }
                if !quiet {
                    let ok = s.jobs - s.failed;
                    let resumed = if s.resumed > 0 {
                        format!(", {} from an earlier run", s.resumed)
                    } else {
                        String::new()
                    };
                    let shard_txt = if shard.1 > 1 {
                        format!(" (shard {}/{})", shard.0, shard.1)
                    } else {
                        String::new()
                    };
                    eprintln!(
                        "stickslip: {} jobs{shard_txt}: {ok} ok, {} failed{resumed}; {} rows in {:.2} s -> {}",
                        s.jobs,
                        s.failed,
                        s.rows,
                        s.wall.as_secs_f64(),
                        s.out.display()
                    );
                }
                if s.failed > 0 {
                    code = 1;
                }
            }
            Ok(code)
        }
        Command::Plan { configs } => {
            for c in &configs {
                let plan = Plan::from_file(c)?;
                print_plan(&plan);
            }
            Ok(0)
        }
        Command::Inspect {
            dir,
            config,
            require_complete,
        } => inspect(&dir, config, require_complete),
        Command::Plot { dir, out, with } => {
            let written = crate::plot::plot(&dir, out.as_deref(), with.as_deref())?;
            eprintln!("stickslip: wrote {}", written.display());
            Ok(0)
        }
    }
}

/// An axis in words, for `plan`.
pub(crate) fn fmt_values(v: &crate::grid::Values) -> String {
    use crate::grid::Values::*;
    match v {
        List(l) if l.len() <= 8 => format!("{l:?}"),
        List(l) => format!(
            "[{}, {}, …, {}] ({} values)",
            l[0],
            l[1],
            l[l.len() - 1],
            l.len()
        ),
        Linspace { a, b, n } => format!("linspace {a} … {b} ({n} values)"),
        Logspace { a, b, n } => format!("logspace {a} … {b} ({n} values, geometric)"),
    }
}

fn print_plan(plan: &Plan) {
    let g = &plan.grid;
    out!("config:   {}", plan.path.display());
    if let Some(d) = &plan.description {
        out!("about:    {d}");
    }
    out!("kind:     {}", plan.task.kind());
    out!("hash:     {}", plan.hash);
    let varied: Vec<_> = g.varied().collect();
    let fixed: Vec<String> = model::Param::ALL
        .into_iter()
        .filter(|n| !varied.contains(n))
        .map(|n| format!("{n} = {}", g.base.param(n)))
        .collect();
    out!("fixed:    {}", fixed.join(", "));
    out!("axes (slowest first; job id = mixed-radix index, last axis fastest):");
    if g.dims.is_empty() {
        out!("  (none: one job)");
    }
    for d in &g.dims {
        if d.axes.len() == 1 {
            out!("  {:<8} {}", d.axes[0].0, fmt_values(&d.axes[0].1));
        } else {
            out!("  zip of {} ({} points):", d.axes.len(), d.len);
            for (n, v) in &d.axes {
                out!("    {n:<8} {}", fmt_values(v));
            }
        }
    }
    out!("jobs:     {}", g.total);
    out!("per job:  {}", plan.task.cost_per_job());
    let rows = match plan.task.rows_per_job() {
        RowsPerJob::Exactly(n) => format!("{} rows", g.total.saturating_mul(n)),
        RowsPerJob::AtLeastOne(per) => format!("≥ {} rows (one per {per})", g.total),
    };
    out!("output:   {rows}");
    for n in plan.task.plan_notes(g.total) {
        out!("          {n}");
    }
    out!();
}

/// SLURM's `--array` list of the inclusive index ranges: `1-99999`, `3`, commas between.
fn array_spec(ranges: &[(u64, u64)]) -> String {
    let list: Vec<String> = ranges
        .iter()
        .map(|&(f, l)| {
            if f == l {
                f.to_string()
            } else {
                format!("{f}-{l}")
            }
        })
        .collect();
    list.join(",")
}

/// Lines of shard states printed for one shard count; the rest is summarised.
const SHARD_LINES: usize = 20;

/// The shard states of one shard count `n`, one line per shard for a few, else one line per
/// run of shards of one state (the first [`SHARD_LINES`], the rest summarised), then
/// the commands that finish exactly the incomplete shards: a SLURM array over their index
/// ranges (scripts/slurm/sweep-array.sbatch, one shard per task), or one run each. The output
/// grows with the number of missing job ranges, not with `n`.
fn print_shards(config: &str, dir: &Path, total: u64, n: u64, covered: &[(u64, u64)]) {
    let cov = dataset::shard_coverage(total, n, covered);
    out!("shards of {n}:");
    let runs = if n <= SHARD_LINES as u64 {
        // few shards: each on its line
        for i in 0..n {
            let r = shard_range(total, i, n);
            let got = dataset::overlap(r, covered);
            out!(
                "  {i}/{n}  jobs {}..{}  {} ({got}/{})",
                r.0,
                r.1,
                dataset::ShardState::of(got, r.1 - r.0).name(),
                r.1 - r.0
            );
        }
        &[][..]
    } else {
        &cov.runs[..]
    };
    for r in runs.iter().take(SHARD_LINES) {
        let shards = if r.first == r.last {
            format!("{}/{n}", r.first)
        } else {
            format!("{}/{n} … {}/{n}", r.first, r.last)
        };
        out!(
            "  {shards}  jobs {}..{}  {} ({}/{})",
            r.jobs.0,
            r.jobs.1,
            r.state.name(),
            r.present,
            r.jobs.1 - r.jobs.0
        );
    }
    if runs.len() > SHARD_LINES {
        let rest = &runs[SHARD_LINES..];
        let count = |st| rest.iter().filter(|r| r.state == st).count();
        out!(
            "  … {} more lines up to shard {}/{n}: {} partial shards, {} runs of missing and {} of complete ones",
            rest.len(),
            n - 1,
            count(dataset::ShardState::Partial),
            count(dataset::ShardState::Missing),
            count(dataset::ShardState::Complete)
        );
    }
    if cov.incomplete.is_empty() {
        return;
    }
    out!(
        "  {} of {n} shards incomplete; resubmit exactly those:",
        cov.incomplete_shards
    );
    out!(
        "    sbatch --array={} scripts/slurm/sweep-array.sbatch {config} {} {n}",
        array_spec(&cov.incomplete),
        dir.display()
    );
    if n > total {
        out!(
            "    (more shards than jobs: the array also names the shards between them that hold no job; they finish at once)"
        );
    }
    out!("  or run them here (--resume keeps every complete part):");
    let mut shown = 0u64;
    'ranges: for &(f, l) in &cov.incomplete {
        let mut i = f;
        while let Some(s) = dataset::next_shard_with_jobs(total, n, i).filter(|&s| s <= l) {
            if shown == 3 {
                break 'ranges;
            }
            out!(
                "    stickslip run {config} --out {} --resume --shard {s}/{n}",
                dir.display()
            );
            shown += 1;
            i = s + 1;
        }
    }
    if cov.incomplete_shards > shown {
        out!("    … ({} more)", cov.incomplete_shards - shown);
    }
}

fn inspect(dir: &Path, show_config: bool, require_complete: bool) -> Result<u8, CliError> {
    if !dir.is_dir() {
        return Err(CliError::Usage(format!(
            "{} is not a directory",
            dir.display()
        )));
    }
    let scan = dataset::scan(dir)?;
    out!("dataset:  {}", dir.display());
    let Some(first) = scan.parts.first() else {
        out!("no complete part files");
        for (p, why) in &scan.invalid {
            out!("invalid:  {} ({why})", p.display());
        }
        for (p, why) in &scan.foreign {
            out!("foreign:  {} ({why})", p.display());
        }
        for t in &scan.temps {
            out!("unfinished (ignored): {}", t.display());
        }
        return Ok(if require_complete { 1 } else { 0 });
    };
    // The side tables of the kind, from the plan recorded in the footer (else those present):
    // a main part counts only with its part in each.
    let recorded = first.meta.get(keys::CONFIG).and_then(|text| {
        let file = first
            .meta
            .get(keys::CONFIG_FILE)
            .map_or("dataset.toml", String::as_str);
        Plan::from_str(Path::new(file), text).ok()
    });
    let side_names: Vec<&str> = match &recorded {
        Some(plan) => plan.task.side_tables().iter().map(|t| t.name).collect(),
        None => scan.side.keys().map(String::as_str).collect(),
    };
    let (parts, incomplete) = scan.completeness(&side_names);
    let overlaps = scan.overlaps();
    let m = |k: &str| first.meta.get(k).cloned().unwrap_or_else(|| "?".into());
    out!("kind:     {}", m(keys::KIND));
    out!(
        "config:   {} (hash {})",
        m(keys::CONFIG_FILE),
        m(keys::CONFIG_HASH)
    );
    out!("version:  stickslip {}", m(keys::VERSION));
    out!(
        "code:     {}",
        first
            .meta
            .get(keys::CODE)
            .cloned()
            .unwrap_or_else(|| "not recorded".into())
    );
    let mut codes: Vec<&str> = scan
        .parts
        .iter()
        .map(|p| {
            p.meta
                .get(keys::CODE)
                .map_or("not recorded", |c| c.as_str())
        })
        .collect();
    codes.sort();
    codes.dedup();
    if codes.len() > 1 {
        out!(
            "WARNING:  parts computed by {} different builds: {codes:?}",
            codes.len()
        );
    }
    let mut hashes: Vec<&str> = scan.parts.iter().map(|p| p.hash.as_str()).collect();
    hashes.sort();
    hashes.dedup();
    if hashes.len() > 1 {
        out!(
            "WARNING:  parts from {} different plans: {hashes:?}",
            hashes.len()
        );
    }
    let rows: u64 = parts.iter().map(|p| p.rows).sum();
    let failed: u64 = parts.iter().map(|p| p.failed_jobs).sum();
    let total = first.total_jobs;
    let covered = dataset::union(parts.iter().map(|p| (p.start, p.end)));
    let have = dataset::overlap((0, total), &covered);
    out!("parts:    {} ({} rows)", parts.len(), rows);
    out!(
        "jobs:     {have} of {total} present ({failed} with failures){}",
        if have == total { ", complete" } else { "" }
    );
    let counts = dataset::status_counts(parts.iter().copied())?;
    let counts: Vec<String> = counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
    out!("status:   {}", counts.join(", "));
    let schema = dataset::arrow_schema(&first.path)?;
    out!("schema:");
    for f in schema.fields() {
        out!(
            "  {:<16} {}{}",
            f.name(),
            f.data_type(),
            if f.is_nullable() { " (nullable)" } else { "" }
        );
    }
    for (name, parts) in &scan.side {
        let n: u64 = parts.iter().map(|p| p.rows).sum();
        let cols = dataset::arrow_schema(&parts[0].path)?;
        let names: Vec<&str> = cols.fields().iter().map(|f| f.name().as_str()).collect();
        out!(
            "{name}/: {} parts, {n} rows ({})",
            parts.len(),
            if names.len() <= 8 {
                names.join(", ")
            } else {
                format!("{} columns", names.len())
            }
        );
    }
    // shard coverage, for every shard count seen
    let mut counts: Vec<u64> = scan.parts.iter().map(|p| p.shard.1).collect();
    counts.sort();
    counts.dedup();
    for n in counts {
        print_shards(&m(keys::CONFIG_FILE), dir, total, n, &covered);
    }
    let gaps = dataset::missing((0, total), &covered);
    if !gaps.is_empty() {
        let shown: Vec<String> = gaps
            .iter()
            .take(10)
            .map(|(a, b)| format!("{a}..{b}"))
            .collect();
        out!(
            "missing job ranges: {}{}",
            shown.join(", "),
            if gaps.len() > 10 { ", …" } else { "" }
        );
    }
    for (p, why) in &scan.invalid {
        out!(
            "invalid:  {} ({why}; `run --resume` moves it aside and computes its jobs again)",
            p.display()
        );
    }
    for i in &incomplete {
        out!(
            "incomplete: {} ({}; `run --resume` removes it with its side parts and computes its jobs again)",
            i.part.path.display(),
            i.why
        );
    }
    for (a, b) in &overlaps {
        out!(
            "overlap:  {} (jobs {}..{}) and {} (jobs {}..{}) hold the same jobs (DIR/*.parquet readers would read them twice: move one out)",
            a.path.display(),
            a.start,
            a.end,
            b.path.display(),
            b.start,
            b.end
        );
    }
    for (p, why) in &scan.foreign {
        out!(
            "foreign:  {} ({why}; not a part of this dataset, but DIR/*.parquet readers would read it: move it out)",
            p.display()
        );
    }
    for t in &scan.temps {
        out!("unfinished (ignored; removed by --resume): {}", t.display());
    }
    if show_config {
        out!("--- config ---\n{}", m(keys::CONFIG));
        out!("--- resolved plan ---\n{}", m(keys::PLAN));
    }
    let unclean = !scan.invalid.is_empty()
        || !scan.foreign.is_empty()
        || !incomplete.is_empty()
        || !overlaps.is_empty();
    Ok(if require_complete && (have < total || unclean) {
        1
    } else {
        0
    })
}
