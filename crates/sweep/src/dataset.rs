//! The on-disk dataset: a directory of Parquet part files (zstd; encodings: docs/schema.md).
//!
//! ```text
//! DIR/part-<start>-<end>.parquet          main rows of jobs start..end (end exclusive, 12 digits)
//! DIR/<side>/part-<start>-<end>.parquet   a side table's rows of the same jobs, one directory
//!                                         per side table of the kind (`timeseries/`, …)
//! DIR/.tmp-part-<start>.parquet           a part being written (never read), also in <side>/
//! ```
//!
//! A part is written under its temporary name and renamed when complete (the side tables'
//! parts first, in the kind's order, the main part last: the main part's rename is the
//! commit). Every table is handled the same way; its footer's key-value
//! metadata records the config, its hash, the version, the shard and the job range
//! ([`keys`]); [`scan`] trusts a part only after reading that footer.

use crate::table::{Column, JobOutput, RowBatcher, Storage, TableSpec, schema};
use arrow::array::{Array, RecordBatch, StringArray};
use arrow::datatypes::{DataType, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::schema::types::ColumnPath;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

/// Rows buffered column-wise before they are handed to the Parquet encoder (a multiple of the
/// encoder's 1024-row mini-batches). The encoder keeps building the same row groups of
/// `row_group_rows`; handing it rows as they come spreads the encoding and compression over
/// the run instead of leaving a whole row group to encode, alone, after the last job.
const ENCODE_ROWS: usize = 8192;

/// Metadata keys of every part file.
pub mod keys {
    /// stickslip version that wrote the part.
    pub const VERSION: &str = "stickslip.version";
    /// Kind of the sweep.
    pub const KIND: &str = "stickslip.kind";
    /// The config text, verbatim.
    pub const CONFIG: &str = "stickslip.config";
    /// Fingerprint of the resolved plan (every setting after defaults).
    pub const CONFIG_HASH: &str = "stickslip.config_hash";
    /// The resolved plan, one `key = value` line per setting.
    pub const PLAN: &str = "stickslip.plan";
    /// The code that wrote the part: crate version and git commit.
    pub const CODE: &str = "stickslip.code";
    /// Path of the config file as given.
    pub const CONFIG_FILE: &str = "stickslip.config_file";
    /// Shard "I/N".
    pub const SHARD: &str = "stickslip.shard";
    /// Job range of the shard, "start..end".
    pub const SHARD_JOBS: &str = "stickslip.shard_jobs";
    /// Jobs in the whole grid.
    pub const TOTAL_JOBS: &str = "stickslip.total_jobs";
    /// Job range of this part, "start..end".
    pub const JOBS: &str = "stickslip.jobs";
    /// Rows in this part.
    pub const ROWS: &str = "stickslip.rows";
    /// Jobs of this part with a failed row.
    pub const FAILED_JOBS: &str = "stickslip.failed_jobs";
    /// "rows" for the main table, else the side table's name.
    pub const TABLE: &str = "stickslip.table";
}

/// I/O and format errors of the dataset.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file-system operation failed.
    #[error("{what} {path}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// On which path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Parquet or Arrow failed.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// The error.
        message: String,
    },
}

fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> DatasetError + 'a {
    move |source| DatasetError::Io {
        what,
        path: path.to_path_buf(),
        source,
    }
}

fn fmt_err(path: &Path) -> impl FnOnce(parquet::errors::ParquetError) -> DatasetError + '_ {
    move |e| DatasetError::Format {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Final name of a part.
pub fn part_name(start: u64, end: u64) -> String {
    format!("part-{start:012}-{end:012}.parquet")
}

/// Temporary name of a part being written.
pub fn tmp_name(start: u64) -> String {
    format!(".tmp-part-{start:012}.parquet")
}

/// What the footer of a complete part says.
#[derive(Clone, Debug, PartialEq)]
pub struct PartInfo {
    /// The file.
    pub path: PathBuf,
    /// First job.
    pub start: u64,
    /// One past the last job.
    pub end: u64,
    /// Rows (from the footer's row count).
    pub rows: u64,
    /// Jobs with a failed row.
    pub failed_jobs: u64,
    /// Config hash.
    pub hash: String,
    /// Shard (index, count).
    pub shard: (u64, u64),
    /// Jobs in the grid.
    pub total_jobs: u64,
    /// All key-value metadata.
    pub meta: BTreeMap<String, String>,
}

/// The contents of a dataset directory.
#[derive(Clone, Debug, Default)]
pub struct Scan {
    /// Complete main parts, by start.
    pub parts: Vec<PartInfo>,
    /// Complete parts of each side table (every subdirectory holding part files), by name,
    /// each by start.
    pub side: BTreeMap<String, Vec<PartInfo>>,
    /// Files named like parts whose footer could not be read or is not ours (path, why).
    pub invalid: Vec<(PathBuf, String)>,
    /// Temporary files of unfinished parts (of every table).
    pub temps: Vec<PathBuf>,
    /// `.parquet` files that are not parts of the dataset, read by `DIR/*.parquet` globs all
    /// the same (path, why): names other than `part-<start>-<end>.parquet` (a copy
    /// `part-… (1).parquet`, a user's file), and parts whose footer holds other jobs than
    /// their name says (a copy or a part renamed by hand).
    pub foreign: Vec<(PathBuf, String)>,
}

/// The job range in a part's file name: `part-<start>-<end>.parquet` exactly as
/// [`part_name`] writes it (at least 12 digits each, zero-padded), `start < end`.
pub fn parse_part_name(name: &str) -> Option<(u64, u64)> {
    let (a, b) = name
        .strip_prefix("part-")?
        .strip_suffix(".parquet")?
        .split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|c| c.is_ascii_digit());
    if !digits(a) || !digits(b) {
        return None;
    }
    let (start, end) = (a.parse().ok()?, b.parse().ok()?);
    (start < end && part_name(start, end) == name).then_some((start, end))
}

fn parse_range(s: &str) -> Option<(u64, u64)> {
    let (a, b) = s.split_once("..")?;
    Some((a.parse().ok()?, b.parse().ok()?))
}

/// Read a part's footer.
pub fn read_footer(path: &Path) -> Result<PartInfo, String> {
    let file = File::open(path).map_err(|e| e.to_string())?;
    let reader = SerializedFileReader::new(file).map_err(|e| e.to_string())?;
    let fm = reader.metadata().file_metadata();
    let meta: BTreeMap<String, String> = fm
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter_map(|k| Some((k.key.clone(), k.value.clone()?)))
                .collect()
        })
        .unwrap_or_default();
    let get = |k: &str| {
        meta.get(k)
            .ok_or_else(|| format!("no `{k}` in the footer metadata"))
    };
    let (start, end) = parse_range(get(keys::JOBS)?).ok_or("bad job range")?;
    let rows: u64 = get(keys::ROWS)?.parse().map_err(|_| "bad row count")?;
    if rows != fm.num_rows() as u64 {
        return Err(format!(
            "footer says {} rows, metadata {rows}",
            fm.num_rows()
        ));
    }
    let shard = get(keys::SHARD)?
        .split_once('/')
        .and_then(|(i, n)| Some((i.parse().ok()?, n.parse().ok()?)))
        .ok_or("bad shard")?;
    Ok(PartInfo {
        path: path.to_path_buf(),
        start,
        end,
        rows,
        failed_jobs: get(keys::FAILED_JOBS)?.parse().unwrap_or(0),
        hash: get(keys::CONFIG_HASH)?.clone(),
        shard,
        total_jobs: get(keys::TOTAL_JOBS)?.parse().map_err(|_| "bad total")?,
        meta,
    })
}

fn scan_one(dir: &Path, parts: &mut Vec<PartInfo>, scan: &mut Scan) -> Result<(), DatasetError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io("cannot list", dir)(e)),
    };
    let mut names: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    names.sort();
    for path in names {
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        if name.starts_with(".tmp-part-") {
            scan.temps.push(path.clone());
        } else if let Some((start, end)) = parse_part_name(name) {
            match read_footer(&path) {
                Ok(p) if (p.start, p.end) == (start, end) => parts.push(p),
                Ok(p) => scan.foreign.push((
                    path.clone(),
                    format!(
                        "named for jobs {start}..{end}, its footer holds jobs {}..{}: a copy \
                         or a renamed part",
                        p.start, p.end
                    ),
                )),
                Err(why) => scan.invalid.push((path.clone(), why)),
            }
        } else if name.ends_with(".parquet") && !name.starts_with('.') {
            scan.foreign
                .push((path.clone(), "not named part-<start>-<end>.parquet".into()));
        }
    }
    parts.sort_by_key(|p| (p.start, p.end));
    Ok(())
}

/// List the parts of a dataset directory and of its side tables (a missing directory is an
/// empty dataset).
pub fn scan(dir: &Path) -> Result<Scan, DatasetError> {
    let mut s = Scan::default();
    let mut parts = Vec::new();
    scan_one(dir, &mut parts, &mut s)?;
    s.parts = parts;
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(s),
        Err(e) => return Err(io("cannot list", dir)(e)),
    };
    let mut subs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for sub in subs {
        let Some(name) = sub.file_name().and_then(|n| n.to_str()).map(str::to_string) else {
            continue;
        };
        let mut side = Vec::new();
        scan_one(&sub, &mut side, &mut s)?;
        if !side.is_empty() {
            s.side.insert(name, side);
        }
    }
    Ok(s)
}

impl Scan {
    /// Pairs of parts of one table whose job ranges overlap (each part with the one before it
    /// that reaches furthest): `DIR/*.parquet` readers would read their common jobs twice.
    pub fn overlaps(&self) -> Vec<(&PartInfo, &PartInfo)> {
        let mut out = Vec::new();
        for parts in std::iter::once(&self.parts).chain(self.side.values()) {
            let mut reach: Option<&PartInfo> = None;
            for p in parts {
                match reach {
                    Some(r) if p.start < r.end => {
                        out.push((r, p));
                        if p.end > r.end {
                            reach = Some(p);
                        }
                    }
                    _ => reach = Some(p),
                }
            }
        }
        out
    }

    /// The main parts split into those whose jobs are complete — a readable part of the same
    /// name in every side table of `side` (the writer writes one per side table for every
    /// main part, without rows if the jobs had none, before the main part) — and those that
    /// lack one, each with what is missing.
    pub fn completeness(&self, side: &[&str]) -> (Vec<&PartInfo>, Vec<Incomplete<'_>>) {
        let mut complete = Vec::new();
        let mut incomplete = Vec::new();
        for p in &self.parts {
            let name = part_name(p.start, p.end);
            let mut lacks = Vec::new();
            for &t in side {
                // side parts are sorted by (start, end)
                let found = self.side.get(t).is_some_and(|v| {
                    v.binary_search_by_key(&(p.start, p.end), |s| (s.start, s.end))
                        .is_ok()
                });
                if found {
                    continue;
                }
                let bad = self.invalid.iter().find(|(path, _)| {
                    path.file_name().and_then(|n| n.to_str()) == Some(name.as_str())
                        && path
                            .parent()
                            .and_then(|d| d.file_name())
                            .and_then(|n| n.to_str())
                            == Some(t)
                });
                match bad {
                    Some((_, why)) => lacks.push(format!("{t}/{name} is not readable ({why})")),
                    None => lacks.push(format!("{t}/{name} is missing")),
                }
            }
            if lacks.is_empty() {
                complete.push(p);
            } else {
                incomplete.push(Incomplete {
                    part: p,
                    why: lacks.join("; "),
                });
            }
        }
        (complete, incomplete)
    }
}

/// A main part without a readable part of its jobs in one of the side tables.
#[derive(Clone, Debug)]
pub struct Incomplete<'a> {
    /// The main part.
    pub part: &'a PartInfo,
    /// What is missing, in words.
    pub why: String,
}

/// Union of the half-open ranges, merged and sorted.
pub fn union(ranges: impl IntoIterator<Item = (u64, u64)>) -> Vec<(u64, u64)> {
    let mut v: Vec<(u64, u64)> = ranges.into_iter().filter(|(a, b)| b > a).collect();
    v.sort();
    let mut out: Vec<(u64, u64)> = Vec::new();
    for (a, b) in v {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// `range` minus the (merged, sorted) `covered` ranges.
pub fn missing(range: (u64, u64), covered: &[(u64, u64)]) -> Vec<(u64, u64)> {
    let mut out = Vec::new();
    let mut at = range.0;
    for &(a, b) in covered {
        if b <= at || a >= range.1 {
            continue;
        }
        if a > at {
            out.push((at, a));
        }
        at = at.max(b);
    }
    if at < range.1 {
        out.push((at, range.1));
    }
    out
}

/// Jobs of `covered` inside `range`.
pub fn overlap(range: (u64, u64), covered: &[(u64, u64)]) -> u64 {
    covered
        .iter()
        .map(|&(a, b)| b.min(range.1).saturating_sub(a.max(range.0)))
        .sum()
}

/// The shard of `count` that holds job `job` of `total` (`job < total`): the inverse of
/// [`crate::grid::shard_range`], whose shard `i` starts at `⌊total·i/count⌋`.
pub fn shard_of(total: u64, count: u64, job: u64) -> u64 {
    // the largest i with ⌊total·i/count⌋ ≤ job, i.e. total·i < (job + 1)·count
    (((job as u128 + 1) * count as u128 - 1) / total.max(1) as u128) as u64
}

/// Whether every job of a run of shards is present, none, or some.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardState {
    /// Every job present (also a shard without jobs).
    Complete,
    /// Some jobs present.
    Partial,
    /// No job present.
    Missing,
}

impl ShardState {
    /// The state of shards of `jobs` jobs of which `present` are present.
    pub fn of(present: u64, jobs: u64) -> Self {
        if present == jobs {
            ShardState::Complete
        } else if present == 0 {
            ShardState::Missing
        } else {
            ShardState::Partial
        }
    }

    /// The state in words.
    pub fn name(self) -> &'static str {
        match self {
            ShardState::Complete => "complete",
            ShardState::Partial => "partial",
            ShardState::Missing => "missing",
        }
    }
}

/// Consecutive shards `first..=last` of one state (a partial shard is a run of its own; a
/// shard without jobs joins the run it sits in).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardRun {
    /// First shard.
    pub first: u64,
    /// Last shard.
    pub last: u64,
    /// Their jobs, `start..end`.
    pub jobs: (u64, u64),
    /// Jobs of them present.
    pub present: u64,
    /// Their state.
    pub state: ShardState,
}

/// How the shards of one shard count are covered.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ShardCoverage {
    /// Every shard, in runs of one state, in order.
    pub runs: Vec<ShardRun>,
    /// The shards that hold a missing job, as merged inclusive ranges `first..=last` (with
    /// more shards than jobs, a range also holds the shards without jobs between them).
    pub incomplete: Vec<(u64, u64)>,
    /// Shards with a missing job.
    pub incomplete_shards: u64,
}

/// The coverage of the `count` shards of `total` jobs by the (merged, sorted) `covered`
/// ranges, in time proportional to the number of ranges (not to `count`).
pub fn shard_coverage(total: u64, count: u64, covered: &[(u64, u64)]) -> ShardCoverage {
    let count = count.max(1);
    let at = |i: u64| crate::grid::shard_start(total, i, count);
    let mut prefix = Vec::with_capacity(covered.len() + 1);
    prefix.push(0u64);
    for &(a, b) in covered {
        prefix.push(prefix[prefix.len() - 1] + (b - a));
    }
    let present = |a: u64, b: u64| -> u64 {
        let i = covered.partition_point(|r| r.1 <= a);
        let j = covered.partition_point(|r| r.0 < b);
        if i >= j {
            return 0;
        }
        prefix[j] - prefix[i] - a.saturating_sub(covered[i].0) - covered[j - 1].1.saturating_sub(b)
    };
    let mut cov = ShardCoverage::default();
    let push = |runs: &mut Vec<ShardRun>, first: u64, last: u64| {
        let jobs = (at(first), at(last + 1));
        let got = present(jobs.0, jobs.1);
        let state = ShardState::of(got, jobs.1 - jobs.0);
        match runs.last_mut() {
            Some(r) if r.state == state && state != ShardState::Partial => {
                r.last = last;
                r.jobs.1 = jobs.1;
                r.present += got;
            }
            _ => runs.push(ShardRun {
                first,
                last,
                jobs,
                present: got,
                state,
            }),
        }
    };
    // first shard not described yet
    let mut next = 0u64;
    for (a, b) in missing((0, total), covered) {
        let (s, e) = (shard_of(total, count, a), shard_of(total, count, b - 1));
        match cov.incomplete.last_mut() {
            Some(r) if s <= r.1 + 1 => r.1 = r.1.max(e),
            _ => cov.incomplete.push((s, e)),
        }
        // the gap's first shard, the shards inside it, its last shard (the first may be the
        // last shard of the gap before, described already)
        for (f, l) in [(s, s), (s + 1, e.saturating_sub(1)), (e, e)] {
            if l < f || f < next {
                continue;
            }
            if next < f {
                push(&mut cov.runs, next, f - 1);
            }
            push(&mut cov.runs, f, l);
            next = l + 1;
        }
    }
    if next < count {
        push(&mut cov.runs, next, count - 1);
    }
    cov.incomplete_shards = cov
        .incomplete
        .iter()
        .map(|&(f, l)| {
            if count <= total {
                l - f + 1
            } else {
                // at most one job per shard: as many shards with jobs as jobs
                at(l + 1) - at(f)
            }
        })
        .sum();
    cov
}

/// The first shard at or after `i` that holds a job, if any.
pub fn next_shard_with_jobs(total: u64, count: u64, i: u64) -> Option<u64> {
    if i >= count {
        return None;
    }
    let start = crate::grid::shard_start(total, i, count);
    (start < total).then(|| shard_of(total, count, start))
}

/// Metadata common to every part of a run.
#[derive(Clone, Debug)]
pub struct RunMeta {
    /// (key, value) pairs.
    pub pairs: Vec<(&'static str, String)>,
    /// Rows per row group.
    pub row_group_rows: usize,
}

/// Parts of fewer rows than this, written in one go, are stored uncompressed: zstd gains
/// nothing on column chunks of a few values, and each compressed column chunk costs a zstd
/// context (about 20 µs here, most of it the `cpuid` of its set-up; a one-job `simulate`
/// process has 30 main-table columns).
const SMALL_PART_ROWS: usize = 256;

/// A job with at least this many rows of a table is handed to the Parquet writer at once.
const LARGE_JOB_ROWS: usize = 4096;

/// A part being written; its Parquet writer is made at the first batch, when the part's size
/// (small, written at close, or not) is known.
struct OpenFile {
    tmp: PathBuf,
    state: FileState,
}

enum FileState {
    Pending {
        file: File,
        schema: SchemaRef,
        storage: Storage,
        row_group_rows: usize,
    },
    Open(Box<ArrowWriter<File>>),
    Poisoned,
}

fn open_writer(
    dir: &Path,
    start: u64,
    schema: SchemaRef,
    storage: Storage,
    meta: &RunMeta,
) -> Result<OpenFile, DatasetError> {
    let tmp = dir.join(tmp_name(start));
    let file = File::create(&tmp).map_err(io("cannot create", &tmp))?;
    Ok(OpenFile {
        tmp,
        state: FileState::Pending {
            file,
            schema,
            storage,
            row_group_rows: meta.row_group_rows.max(1),
        },
    })
}

/// The writer properties of a table: zstd unless `compress` is false; float columns plain,
/// without a dictionary (computed values rarely repeat, so the dictionary only costs hashing
/// before it is abandoned: 15 % of the CPU time of a 20 000-sample simulate job, and 24 %
/// larger files); a [`Storage::Series`] table's float columns uncompressed and without
/// statistics, its axis byte-stream-split, its `job_id` delta-encoded.
fn properties(
    schema: &SchemaRef,
    storage: Storage,
    row_group_rows: usize,
    compress: bool,
) -> WriterProperties {
    let zstd = Compression::ZSTD(ZstdLevel::default());
    let mut props = WriterProperties::builder()
        .set_compression(if compress {
            zstd
        } else {
            Compression::UNCOMPRESSED
        })
        .set_max_row_group_row_count(Some(row_group_rows));
    for f in schema.fields() {
        let col = || ColumnPath::from(f.name().as_str());
        // free text without min/max statistics: nobody prunes row groups by the lexical
        // range of a message, and comparing every string cost 8 % of the writer
        if f.name() == "message" {
            props = props.set_column_statistics_enabled(col(), EnabledStatistics::None);
        }
        if f.data_type() != &DataType::Float64 {
            continue;
        }
        props = props.set_column_dictionary_enabled(col(), false);
        if let Storage::Series { axis } = storage {
            if f.name() == axis {
                props = props.set_column_encoding(col(), Encoding::BYTE_STREAM_SPLIT);
            } else {
                // no min/max either: a sampled state spans its range in every row group, so
                // they would prune nothing
                props = props
                    .set_column_compression(col(), Compression::UNCOMPRESSED)
                    .set_column_statistics_enabled(col(), EnabledStatistics::None);
            }
        }
    }
    // job_id ascends: delta encoding stores it in a few bits per row whether the ids repeat
    // (a job's samples) or not (one row per job), where a dictionary hashed every row (the
    // largest single cost of the writer on one-row jobs)
    let id = ColumnPath::from("job_id");
    props = props
        .set_column_dictionary_enabled(id.clone(), false)
        .set_column_encoding(id, Encoding::DELTA_BINARY_PACKED);
    props.build()
}

impl OpenFile {
    /// Write a batch; `last`: the part ends with it.
    fn write(
        &mut self,
        batch: Result<RecordBatch, arrow::error::ArrowError>,
        last: bool,
    ) -> Result<(), DatasetError> {
        let batch = batch.map_err(|e| DatasetError::Format {
            path: self.tmp.clone(),
            message: e.to_string(),
        })?;
        let writer = self.writer(last && batch.num_rows() < SMALL_PART_ROWS)?;
        writer.write(&batch).map_err(fmt_err(&self.tmp))
    }

    /// The Parquet writer, made now if it is not yet (`small`: uncompressed).
    fn writer(&mut self, small: bool) -> Result<&mut ArrowWriter<File>, DatasetError> {
        if let FileState::Pending { .. } = self.state {
            let FileState::Pending {
                file,
                schema,
                storage,
                row_group_rows,
            } = std::mem::replace(&mut self.state, FileState::Poisoned)
            else {
                unreachable!("matched above")
            };
            let props = properties(&schema, storage, row_group_rows, !small);
            let w = ArrowWriter::try_new(file, schema, Some(props)).map_err(fmt_err(&self.tmp))?;
            self.state = FileState::Open(Box::new(w));
        }
        match &mut self.state {
            FileState::Open(w) => Ok(w),
            _ => Err(DatasetError::Format {
                path: self.tmp.clone(),
                message: "the part's writer failed to open".into(),
            }),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn close_writer(
    mut f: OpenFile,
    dir: &Path,
    start: u64,
    end: u64,
    rows: u64,
    failed: u64,
    table: &str,
    meta: &RunMeta,
) -> Result<PathBuf, DatasetError> {
    let mut kv: Vec<(&str, String)> = meta.pairs.clone();
    kv.push((keys::JOBS, format!("{start}..{end}")));
    kv.push((keys::ROWS, rows.to_string()));
    kv.push((keys::FAILED_JOBS, failed.to_string()));
    kv.push((keys::TABLE, table.to_string()));
    // a part without rows: no column chunk to compress
    let writer = f.writer(true)?;
    for (k, v) in kv {
        writer.append_key_value_metadata(KeyValue::new(k.to_string(), v));
    }
    let FileState::Open(writer) = f.state else {
        unreachable!("opened above")
    };
    let file = (*writer).into_inner().map_err(fmt_err(&f.tmp))?;
    file.sync_all().map_err(io("cannot sync", &f.tmp))?;
    drop(file);
    let dest = dir.join(part_name(start, end));
    std::fs::rename(&f.tmp, &dest).map_err(io("cannot rename into", &dest))?;
    Ok(dest)
}

/// One table being written: its directory, name and columns.
struct TableOut {
    dir: PathBuf,
    name: &'static str,
    columns: Vec<Column>,
    storage: Storage,
}

/// Writes consecutive jobs into part files (the main table and every side table), rolling
/// parts by rows and age.
pub struct PartWriter {
    meta: RunMeta,
    main: TableOut,
    side: Vec<TableOut>,
    part_rows: usize,
    part_age: std::time::Duration,
    cur: Option<Current>,
    /// Paths of the main parts completed so far.
    pub written: Vec<PathBuf>,
}

/// An open part of one table.
struct OpenPart {
    file: OpenFile,
    batch: RowBatcher,
    rows: u64,
}

struct Current {
    start: u64,
    next: u64,
    failed: u64,
    opened: std::time::Instant,
    main: OpenPart,
    side: Vec<OpenPart>,
}

impl PartWriter {
    /// A writer into `dir` for the main table's `columns` and the `side` tables (each in
    /// `dir/<name>/`, created by the caller).
    pub fn new(
        dir: &Path,
        columns: &[Column],
        side: &[TableSpec],
        meta: RunMeta,
        part_rows: usize,
        part_seconds: f64,
    ) -> Self {
        Self {
            meta,
            main: TableOut {
                dir: dir.to_path_buf(),
                name: "rows",
                columns: columns.to_vec(),
                storage: Storage::Compressed,
            },
            side: side
                .iter()
                .map(|t| TableOut {
                    dir: dir.join(t.name),
                    name: t.name,
                    columns: t.columns.clone(),
                    storage: t.storage,
                })
                .collect(),
            part_rows,
            part_age: std::time::Duration::from_secs_f64(part_seconds),
            cur: None,
            written: Vec::new(),
        }
    }

    fn open(&self, t: &TableOut, start: u64) -> Result<OpenPart, DatasetError> {
        Ok(OpenPart {
            file: open_writer(&t.dir, start, schema(&t.columns), t.storage, &self.meta)?,
            batch: RowBatcher::new(&t.columns),
            rows: 0,
        })
    }

    /// Append one job's output (jobs must come in increasing id order; a gap closes the part).
    pub fn push(&mut self, out: &JobOutput) -> Result<(), DatasetError> {
        if self.cur.as_ref().is_some_and(|c| c.next != out.job_id) {
            self.close()?;
        }
        if self.cur.is_none() {
            let main = self.open(&self.main, out.job_id)?;
            let side = self
                .side
                .iter()
                .map(|t| self.open(t, out.job_id))
                .collect::<Result<Vec<_>, _>>()?;
            self.cur = Some(Current {
                start: out.job_id,
                next: out.job_id,
                failed: 0,
                opened: std::time::Instant::now(),
                main,
                side,
            });
        }
        let rg = self.meta.row_group_rows;
        let Some(c) = self.cur.as_mut() else {
            return Ok(());
        };
        if out.side.len() != c.side.len() {
            return Err(DatasetError::Format {
                path: c.main.file.tmp.clone(),
                message: format!(
                    "job {}: {} side tables, the kind declares {}",
                    out.job_id,
                    out.side.len(),
                    c.side.len()
                ),
            });
        }
        let tables =
            std::iter::once((&mut c.main, &out.main)).chain(c.side.iter_mut().zip(&out.side));
        for (part, rows) in tables {
            part.batch
                .push(out.job_id, rows)
                .map_err(|message| DatasetError::Format {
                    path: part.file.tmp.clone(),
                    message,
                })?;
            part.rows += rows.len() as u64;
            // rows go to the Parquet encoder every ENCODE_ROWS, and a job's many rows (a time
            // series) at once: the column buffers then stay short and are reused by the
            // allocator, where buffers growing to a row group would be fresh pages each time
            if part.batch.len() >= rg.min(ENCODE_ROWS) || rows.len() >= LARGE_JOB_ROWS {
                part.file.write(part.batch.finish(), false)?;
            }
        }
        if !out.is_ok() {
            c.failed += 1;
        }
        c.next = out.job_id + 1;
        if c.main.rows as usize >= self.part_rows || c.opened.elapsed() >= self.part_age {
            self.close()?;
        }
        Ok(())
    }

    /// Finish the current part, if any: the side tables' parts first, the main part last.
    pub fn close(&mut self) -> Result<(), DatasetError> {
        let Some(c) = self.cur.take() else {
            return Ok(());
        };
        for (mut part, t) in c.side.into_iter().zip(&self.side) {
            if !part.batch.is_empty() {
                part.file.write(part.batch.finish(), true)?;
            }
            close_writer(
                part.file, &t.dir, c.start, c.next, part.rows, 0, t.name, &self.meta,
            )?;
        }
        let mut main = c.main;
        if !main.batch.is_empty() {
            main.file.write(main.batch.finish(), true)?;
        }
        let p = close_writer(
            main.file,
            &self.main.dir,
            c.start,
            c.next,
            main.rows,
            c.failed,
            self.main.name,
            &self.meta,
        )?;
        self.written.push(p);
        Ok(())
    }
}

/// Count the values of the `status` column over the parts.
pub fn status_counts<'a>(
    parts: impl IntoIterator<Item = &'a PartInfo>,
) -> Result<BTreeMap<String, u64>, DatasetError> {
    let mut counts = BTreeMap::new();
    for p in parts {
        let file = File::open(&p.path).map_err(io("cannot open", &p.path))?;
        let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(fmt_err(&p.path))?;
        let mask = ProjectionMask::columns(b.parquet_schema(), ["status"]);
        let reader = b.with_projection(mask).build().map_err(fmt_err(&p.path))?;
        for batch in reader {
            let batch = batch.map_err(|e| DatasetError::Format {
                path: p.path.clone(),
                message: e.to_string(),
            })?;
            if let Some(col) = batch
                .column_by_name("status")
                .and_then(|c| c.as_any().downcast_ref::<StringArray>())
            {
                for i in 0..col.len() {
                    *counts.entry(col.value(i).to_string()).or_insert(0) += 1;
                }
            }
        }
    }
    Ok(counts)
}

/// The Arrow schema of a part.
pub fn arrow_schema(path: &Path) -> Result<SchemaRef, DatasetError> {
    let file = File::open(path).map_err(io("cannot open", path))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(fmt_err(path))?;
    Ok(b.schema().clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{Record, Rows, SideTable};
    use parquet::basic::{Compression, Encoding};

    crate::record! {
        #[derive(Clone, Debug, PartialEq)]
        struct Main {
            a: Option<f64>,
        }
    }

    crate::record! {
        #[derive(Clone, Debug, PartialEq)]
        struct Point {
            t: f64,
            v: f64,
        }
    }

    const SERIES: SideTable<Point> = SideTable::series("series", "t");

    /// (compression, encodings, has statistics) of each column of the first row group.
    fn chunks(path: &Path) -> Vec<(String, Compression, Vec<Encoding>, bool)> {
        let r = SerializedFileReader::new(File::open(path).unwrap()).unwrap();
        let rg = r.metadata().row_group(0);
        rg.columns()
            .iter()
            .map(|c| {
                let enc = c.encodings().collect();
                (
                    c.column_path().string(),
                    c.compression(),
                    enc,
                    c.statistics().is_some(),
                )
            })
            .collect()
    }

    fn write(dir: &Path, jobs: u64, samples: usize) -> (PathBuf, PathBuf) {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir.join("series")).unwrap();
        let meta = RunMeta {
            pairs: vec![(keys::CONFIG_HASH, "h".into())],
            row_group_rows: 1 << 17,
        };
        let mut w = PartWriter::new(dir, &Main::columns(), &[SERIES.spec()], meta, 1 << 20, 1e9);
        for id in 0..jobs {
            let mut main = Rows::of::<Main>();
            main.push(&Main { a: Some(id as f64) });
            let mut side = Rows::of::<Point>();
            for k in 0..samples {
                side.push(&Point {
                    t: k as f64,
                    v: (k as f64).sin(),
                });
            }
            w.push(&JobOutput {
                job_id: id,
                main,
                failed: false,
                side: vec![side],
            })
            .unwrap();
        }
        w.close().unwrap();
        let name = part_name(0, jobs);
        (dir.join(&name), dir.join("series").join(&name))
    }

    #[test]
    fn small_parts_are_uncompressed_series_keep_their_states_plain() {
        let dir = std::env::temp_dir().join(format!("stickslip-storage-{}", std::process::id()));
        // one job: the main part is small, the series large
        let (main, series) = write(&dir, 1, 5000);
        assert!(
            chunks(&main)
                .iter()
                .all(|c| c.1 == Compression::UNCOMPRESSED)
        );
        let c = chunks(&series);
        let by = |n: &str| c.iter().find(|c| c.0 == n).unwrap().clone();
        let zstd = |c: &Compression| matches!(c, Compression::ZSTD(_));
        let (id, t, v) = (by("job_id"), by("t"), by("v"));
        assert!(
            id.2.contains(&Encoding::DELTA_BINARY_PACKED) && id.3,
            "{id:?}"
        );
        assert!(
            zstd(&t.1) && t.2.contains(&Encoding::BYTE_STREAM_SPLIT) && t.3,
            "{t:?}"
        );
        assert!(
            v.1 == Compression::UNCOMPRESSED && v.2 == [Encoding::PLAIN] && !v.3,
            "{v:?}"
        );
        // many jobs: the main part is compressed again
        let (main, _) = write(&dir, SMALL_PART_ROWS as u64, 1);
        assert!(
            chunks(&main).iter().all(|c| zstd(&c.1)),
            "{:?}",
            chunks(&main)
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Every shard's state, one by one (the definition `shard_coverage` must agree with).
    fn states_one_by_one(total: u64, count: u64, covered: &[(u64, u64)]) -> Vec<ShardState> {
        (0..count)
            .map(|i| {
                let r = crate::grid::shard_range(total, i, count);
                ShardState::of(overlap(r, covered), r.1 - r.0)
            })
            .collect()
    }

    #[test]
    fn shard_coverage_agrees_with_the_shards_one_by_one() {
        let covers: [&[(u64, u64)]; 5] = [
            &[],
            &[(0, 3)],
            &[(2, 5), (7, 8)],
            &[(0, 1), (3, 4), (6, 9), (11, 12)],
            &[(0, 12)],
        ];
        for total in [0, 1, 5, 12] {
            for count in [1, 2, 3, 5, 7, 12, 13, 40] {
                for cov in covers {
                    let cov = union(cov.iter().map(|&(a, b)| (a.min(total), b.min(total))));
                    let want = states_one_by_one(total, count, &cov);
                    let got = shard_coverage(total, count, &cov);
                    let ctx = format!("total {total}, count {count}, covered {cov:?}: {got:?}");
                    let mut flat = Vec::new();
                    let mut next = 0;
                    for r in &got.runs {
                        assert_eq!(r.first, next, "{ctx}");
                        let jobs = (
                            crate::grid::shard_range(total, r.first, count).0,
                            crate::grid::shard_range(total, r.last, count).1,
                        );
                        assert_eq!(r.jobs, jobs, "{ctx}");
                        assert_eq!(r.present, overlap(jobs, &cov), "{ctx}");
                        flat.extend((r.first..=r.last).map(|_| r.state));
                        next = r.last + 1;
                    }
                    // a shard without jobs is complete on its own, and takes the state of
                    // the run it sits in
                    assert_eq!(flat.len(), want.len(), "{ctx}");
                    for (i, (f, w)) in flat.iter().zip(&want).enumerate() {
                        let r = crate::grid::shard_range(total, i as u64, count);
                        assert!(f == w || r.0 == r.1, "shard {i}: {ctx}");
                    }
                    // the incomplete ranges hold every incomplete shard, and otherwise only
                    // shards without jobs
                    let mut n = 0;
                    for i in 0..count {
                        let inside = got.incomplete.iter().any(|&(f, l)| (f..=l).contains(&i));
                        let r = crate::grid::shard_range(total, i, count);
                        if want[i as usize] != ShardState::Complete {
                            assert!(inside, "shard {i}: {ctx}");
                            n += 1;
                        } else if inside {
                            assert_eq!(r.0, r.1, "complete shard {i} with jobs listed: {ctx}");
                        }
                    }
                    assert_eq!(got.incomplete_shards, n, "{ctx}");
                    let with_jobs: Vec<u64> = (0..count)
                        .filter(|&i| {
                            let r = crate::grid::shard_range(total, i, count);
                            r.0 < r.1
                        })
                        .collect();
                    for i in 0..count {
                        let want = with_jobs.iter().copied().find(|&j| j >= i);
                        assert_eq!(next_shard_with_jobs(total, count, i), want, "{i}: {ctx}");
                    }
                }
            }
        }
    }

    #[test]
    fn shard_coverage_takes_time_of_the_ranges_not_of_the_shards() {
        // 10^9 jobs in 10^15 shards, the first 10^4 jobs present: two runs
        let (total, count) = (1_000_000_000, 1_000_000_000_000_000);
        let t0 = std::time::Instant::now();
        let c = shard_coverage(total, count, &[(0, 10_000)]);
        assert!(t0.elapsed() < std::time::Duration::from_secs(1));
        assert_eq!(c.runs.len(), 2, "{c:?}");
        assert_eq!(c.runs[0].state, ShardState::Complete);
        assert_eq!(c.runs[1].state, ShardState::Missing);
        assert_eq!(c.runs[1].last, count - 1);
        assert_eq!(c.incomplete_shards, total - 10_000);
        assert_eq!(
            c.incomplete,
            vec![(shard_of(total, count, 10_000), count - 1)]
        );
        // 10^5 shards, shard 0 present
        let c = shard_coverage(total, 100_000, &[(0, 10_000)]);
        assert_eq!(c.incomplete, vec![(1, 99_999)]);
        assert_eq!(c.incomplete_shards, 99_999);
    }

    fn info(start: u64, end: u64) -> PartInfo {
        PartInfo {
            path: PathBuf::from(part_name(start, end)),
            start,
            end,
            rows: end - start,
            failed_jobs: 0,
            hash: String::new(),
            shard: (0, 1),
            total_jobs: 20,
            meta: BTreeMap::new(),
        }
    }

    #[test]
    fn overlapping_parts_are_paired() {
        let ranges = |pairs: Vec<(&PartInfo, &PartInfo)>| -> Vec<_> {
            pairs
                .iter()
                .map(|(a, b)| ((a.start, a.end), (b.start, b.end)))
                .collect()
        };
        let mut scan = Scan {
            parts: vec![info(0, 4), info(4, 8), info(8, 12)],
            ..Scan::default()
        };
        assert!(scan.overlaps().is_empty());
        // a part inside a longer one, and one past its end
        scan.parts = vec![info(0, 10), info(2, 4), info(6, 12), info(12, 14)];
        assert_eq!(
            ranges(scan.overlaps()),
            [((0, 10), (2, 4)), ((0, 10), (6, 12))]
        );
        // in a side table too
        scan.parts = vec![info(0, 4)];
        scan.side.insert("s".into(), vec![info(0, 4), info(3, 4)]);
        assert_eq!(ranges(scan.overlaps()), [((0, 4), (3, 4))]);
    }

    #[test]
    fn part_names_are_exact() {
        assert_eq!(parse_part_name(&part_name(0, 12)), Some((0, 12)));
        let big = part_name(7, 10_000_000_000_000);
        assert_eq!(parse_part_name(&big), Some((7, 10_000_000_000_000)));
        for bad in [
            "part-000000000000-000000000012 (1).parquet",
            "part-000000000000-000000000012.parquet.parquet",
            "part-0-12.parquet",
            "part-000000000012-000000000012.parquet",
            "part-+00000000000-000000000012.parquet",
            "part-000000000000-000000000012-copy.parquet",
        ] {
            assert_eq!(parse_part_name(bad), None, "{bad}");
        }
    }

    #[test]
    fn union_and_missing_are_complementary() {
        let cov = union([(5, 8), (0, 2), (7, 10), (12, 12)]);
        assert_eq!(cov, vec![(0, 2), (5, 10)]);
        assert_eq!(missing((0, 12), &cov), vec![(2, 5), (10, 12)]);
        assert_eq!(missing((6, 9), &cov), vec![]);
        assert_eq!(overlap((1, 6), &cov), 2);
    }
}
