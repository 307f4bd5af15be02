//! The job kinds: the ONLY module that calls into `model`.
//!
//! A kind is one module here with one type implementing [`Kind`]: its name, its config
//! section (a raw serde struct with `deny_unknown_fields`, validated by
//! [`Kind::from_config`]), its row ([`Kind::Row`], a [`record!`](crate::record) whose fields
//! are the main-table columns after the common ones), its side tables, `run`, the cost and
//! rows per job for `stickslip plan`, whether its jobs are heavy (the run window), its
//! figure, and a canonical description of its validated settings.
//!
//! The [`kinds!`] invocation at the bottom of this file is the registry: one line per kind
//! generates [`Task`] (the enum of validated kinds), its dispatch, the config's top-level
//! [`RawConfig`] (one optional section per kind) and [`KINDS`]. Every dispatch is an
//! exhaustive `match` over [`Task`] or a loop over the registry: a kind cannot be half
//! registered. Adding a kind = a module here + one line in `kinds!`.
//!
//! Failures of the numerics become rows with a failure `status` and a `message`; a panic
//! inside the numerics is caught and becomes a row with status `panic`.

use crate::config::{ConfigError, KindCx};
use crate::plot::FigureFn;
use crate::table::{Column, JobOutput, Output, Record, Row, TableSpec};
use model::Params;
use serde::de::DeserializeOwned;

/// How many main-table rows a job writes (for `stickslip plan`).
#[derive(Clone, Debug, PartialEq)]
pub enum RowsPerJob {
    /// Exactly this many.
    Exactly(u64),
    /// At least one, one per … (in words).
    AtLeastOne(&'static str),
}

/// One job kind. See the module docs.
pub trait Kind: Clone + std::fmt::Debug + PartialEq + Send + Sync + Sized + 'static {
    /// The name in `kind = "..."`, the dataset footer and the plot dispatch.
    const NAME: &'static str;
    /// The config sections this kind reads (section names are kind names); any other
    /// kind's section in a config of this kind is an error.
    const SECTIONS: &'static [&'static str];
    /// The raw `[NAME]` section (serde, `deny_unknown_fields`, every key optional).
    type Section: DeserializeOwned + Default + std::fmt::Debug;
    /// The kind's main-table row after the common columns (`Default` = all null, the cells
    /// of a failure row).
    type Row: Record + Default + Send;

    /// Validate the kind's sections (and refuse grid axes it cannot take).
    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError>;

    /// Compute one job. Failures are rows (status, message), never panics.
    fn run(&self, p: &Params) -> Output<Self::Row>;

    /// The side tables written with these settings.
    fn side_tables(&self) -> Vec<TableSpec> {
        Vec::new()
    }

    /// Every side table the kind can write, whatever its settings (docs/schema.md lists them).
    fn all_side_tables() -> Vec<TableSpec> {
        Vec::new()
    }

    /// Rough work per job, in words.
    fn cost_per_job(&self) -> String;

    /// Main-table rows per job.
    fn rows_per_job(&self) -> RowsPerJob {
        RowsPerJob::Exactly(1)
    }

    /// Heavy jobs (seconds each) run in small windows so that the writer keeps up and a
    /// killed run loses little; light ones in windows of 4096.
    fn heavy(&self) -> bool {
        false
    }

    /// The threads one job may use for work it can split (the run loop passes the workers
    /// left idle when there are fewer jobs than workers: `workers / jobs`, at least 1). Kinds
    /// whose jobs are sequential ignore it; results must not depend on it.
    fn set_job_threads(&mut self, _threads: usize) {}

    /// Extra lines of `stickslip plan` (e.g. the continued parameter, side-table sizes).
    fn plan_notes(&self, _jobs: u64) -> Vec<String> {
        Vec::new()
    }

    /// The figure of a dataset of this kind (`stickslip plot`); `None` if the kind has none.
    const FIGURE: Option<FigureFn> = None;

    /// Every validated setting as (key, value) text, in a fixed order: a description that
    /// depends only on the values (not on Rust's `Debug` layout), for fingerprints.
    fn describe(&self) -> Vec<(String, String)>;
}

/// `(key, value)` with the value written by `Display` (floats in Rust's shortest round-trip
/// form, which is exact).
pub(crate) fn kv(key: impl Into<String>, value: impl std::fmt::Display) -> (String, String) {
    (key.into(), value.to_string())
}

/// Run one job of kind `K`; a panic in the numerics becomes a `panic` row.
fn run_one<K: Kind>(k: &K, job_id: u64, p: &Params) -> JobOutput {
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| k.run(p)));
    let out = caught.unwrap_or_else(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Output::failed(p, "panic", format!("the job panicked: {msg}"))
    });
    JobOutput::from_output(job_id, out, &k.side_tables())
}

/// A kind's tables for the schema doc: (table name, columns after `job_id`), main table first
/// (named after the kind).
pub type KindSchema = (&'static str, Vec<(&'static str, Vec<Column>)>);

fn schema_of<K: Kind>() -> KindSchema {
    let mut t = vec![(K::NAME, Row::<K::Row>::columns())];
    t.extend(
        K::all_side_tables()
            .into_iter()
            .map(|s| (s.name, s.columns)),
    );
    (K::NAME, t)
}

macro_rules! kinds {
    ($($(#[$cfg:meta])* $variant:ident($module:ident),)*) => {
        $(
            $(#[$cfg])*
            pub mod $module;
        )*

        /// The validated work of a sweep: which kind, with its settings.
        // one per run, cloned once for the workers: the size of the largest settings is no cost
        #[allow(clippy::large_enum_variant)]
        #[derive(Clone, Debug, PartialEq)]
        pub enum Task {
            $(
                $(#[$cfg])*
                #[doc = concat!("`kind = \"", stringify!($module), "\"`.")]
                $variant($module::Settings),
            )*
        }

        /// The kinds accepted by `kind = "..."`, in registry order.
        pub const KINDS: &[&str] = &[$($(#[$cfg])* <$module::Settings as Kind>::NAME),*];

        /// Each kind's name and the config sections it reads.
        pub(crate) const SECTIONS: &[(&str, &[&str])] = &[$(
            $(#[$cfg])*
            (<$module::Settings as Kind>::NAME, <$module::Settings as Kind>::SECTIONS)
        ),*];

        /// A whole config file, raw: the common sections and one optional section per kind.
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        pub struct RawConfig {
            /// `kind = "..."`.
            pub kind: toml::Spanned<String>,
            /// Free text.
            pub description: Option<String>,
            /// `[params]`.
            pub params: Option<toml::Spanned<crate::config::raw::RawParams>>,
            /// `[grid]`.
            pub grid: Option<toml::Spanned<crate::config::raw::RawGrid>>,
            /// `[output]`.
            pub output: Option<toml::Spanned<crate::config::raw::RawOutput>>,
            $(
                $(#[$cfg])*
                #[doc = concat!("`[", stringify!($module), "]`.")]
                pub $module: Option<toml::Spanned<<$module::Settings as Kind>::Section>>,
            )*
        }

        impl RawConfig {
            /// The kind sections present: (name, span).
            pub(crate) fn sections(&self) -> Vec<(&'static str, std::ops::Range<usize>)> {
                let mut v = Vec::new();
                $(
                    $(#[$cfg])*
                    if let Some(s) = &self.$module {
                        v.push((stringify!($module), s.span()));
                    }
                )*
                v
            }
        }

        impl Task {
            /// Validate the sections of kind `name`; `None` for an unknown kind.
            pub(crate) fn from_config(name: &str, cx: &KindCx<'_>) -> Option<Result<Task, ConfigError>> {
                $(
                    $(#[$cfg])*
                    if name == <$module::Settings as Kind>::NAME {
                        return Some(<$module::Settings as Kind>::from_config(cx).map(Task::$variant));
                    }
                )*
                None
            }

            /// The kind's name as written in configs.
            pub fn kind(&self) -> &'static str {
                match self { $($(#[$cfg])* Task::$variant(_) => <$module::Settings as Kind>::NAME,)* }
            }

            /// Columns of the main table after `job_id`: the eleven parameters, status,
            /// message, then the kind's.
            pub fn columns(&self) -> Vec<Column> {
                match self {
                    $($(#[$cfg])* Task::$variant(_) => Row::<<$module::Settings as Kind>::Row>::columns(),)*
                }
            }

            /// The side tables written with these settings.
            pub fn side_tables(&self) -> Vec<TableSpec> {
                match self { $($(#[$cfg])* Task::$variant(s) => s.side_tables(),)* }
            }

            /// Run one job. Never panics: a panic in the numerics becomes a `panic` row.
            pub fn run(&self, job_id: u64, p: &Params) -> JobOutput {
                match self { $($(#[$cfg])* Task::$variant(s) => run_one(s, job_id, p),)* }
            }

            /// Rough work per job, in words, for `stickslip plan`.
            pub fn cost_per_job(&self) -> String {
                match self { $($(#[$cfg])* Task::$variant(s) => s.cost_per_job(),)* }
            }

            /// Main-table rows per job.
            pub fn rows_per_job(&self) -> RowsPerJob {
                match self { $($(#[$cfg])* Task::$variant(s) => s.rows_per_job(),)* }
            }

            /// Whether jobs are heavy (small run windows).
            pub fn heavy(&self) -> bool {
                match self { $($(#[$cfg])* Task::$variant(s) => s.heavy(),)* }
            }

            /// See [`Kind::set_job_threads`].
            pub fn set_job_threads(&mut self, threads: usize) {
                match self { $($(#[$cfg])* Task::$variant(s) => s.set_job_threads(threads),)* }
            }

            /// Extra lines of `stickslip plan`.
            pub fn plan_notes(&self, jobs: u64) -> Vec<String> {
                match self { $($(#[$cfg])* Task::$variant(s) => s.plan_notes(jobs),)* }
            }

            /// The validated settings as (key, value) text.
            pub fn describe(&self) -> Vec<(String, String)> {
                match self { $($(#[$cfg])* Task::$variant(s) => s.describe(),)* }
            }
        }

        /// The figure of datasets of kind `name`: `None` for a kind without one (or unknown).
        pub fn figure(name: &str) -> Option<FigureFn> {
            $(
                $(#[$cfg])*
                if name == <$module::Settings as Kind>::NAME {
                    return <$module::Settings as Kind>::FIGURE;
                }
            )*
            None
        }

        /// The kinds that have a figure.
        pub fn plottable() -> Vec<&'static str> {
            let mut v = Vec::new();
            $(
                $(#[$cfg])*
                if <$module::Settings as Kind>::FIGURE.is_some() {
                    v.push(<$module::Settings as Kind>::NAME);
                }
            )*
            v
        }

        /// Every kind's tables and columns (docs/schema.md must list exactly these).
        pub fn schemas() -> Vec<KindSchema> {
            vec![$($(#[$cfg])* schema_of::<$module::Settings>()),*]
        }
    };
}

// The registry: one line per kind, `Variant(module)`: it declares `pub mod module;`, whose
// `Settings` implements `Kind`. (`toy` is a kind of the unit tests only: the proof that a
// kind with a section, a side table and a figure-less plan is one file and this one line.)
kinds! {
    Points(points),
    Eigen(eigen),
    CriticalVelocity(critical_velocity),
    Criticality(criticality),
    HopfCurve(hopf_curve),
    Simulate(simulate),
    Continuation(continuation),
    PeriodicOrbit(periodic_orbit),
    FoldCurve(fold_curve),
    #[cfg(test)]
    Toy(toy),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{RowBatcher, Rows};

    #[test]
    fn names_are_module_names_and_sections_are_kinds() {
        for (name, sections) in SECTIONS {
            assert_eq!(
                sections.first(),
                Some(name),
                "a kind reads its own section first"
            );
            for s in *sections {
                assert!(KINDS.contains(s), "{name}: section [{s}] is no kind's");
            }
        }
        let mut sorted = KINDS.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), KINDS.len(), "kind names are unique");
    }

    /// Every table of every kind: a default row fills exactly its columns, and the writer's
    /// batcher accepts it (a null in a non-nullable column would be refused by Arrow).
    #[test]
    fn every_kind_row_fits_its_columns() {
        for (kind, tables) in schemas() {
            let (main, cols) = &tables[0];
            assert_eq!(main, &kind);
            let names: Vec<_> = cols.iter().map(|c| c.name).collect();
            assert_eq!(&names[..11], &model::PARAM_NAMES[..], "{kind}");
            assert_eq!(&names[11..13], &["status", "message"], "{kind}");
            let mut seen = names.clone();
            seen.sort();
            seen.dedup();
            assert_eq!(seen.len(), names.len(), "{kind}: duplicate column");
            for (t, cols) in &tables[1..] {
                assert!(!cols.is_empty(), "{kind}: {t}");
                assert!(RowBatcher::new(cols).is_empty());
            }
        }
        // failure rows of each kind: head + all-null cells, accepted by the batcher
        let p = Params::paper();
        macro_rules! check {
            ($($m:ident),*) => {$(
                let out = Output::<<$m::Settings as Kind>::Row>::failed(&p, "x", "y".into());
                let mut rows = Rows::of::<Row<<$m::Settings as Kind>::Row>>();
                rows.push(&out.rows[0]);
                let cols = Row::<<$m::Settings as Kind>::Row>::columns();
                let mut b = RowBatcher::new(&cols);
                b.push(0, &rows).unwrap();
                b.finish().unwrap();
            )*};
        }
        check!(
            points,
            eigen,
            critical_velocity,
            criticality,
            hopf_curve,
            simulate,
            continuation,
            periodic_orbit,
            fold_curve
        );
    }

    /// The backticked names in the first cell of every table row of each section of
    /// docs/schema.md, by heading.
    fn documented() -> Vec<(String, Vec<String>)> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/schema.md");
        let text = std::fs::read_to_string(path).expect("docs/schema.md");
        let mut out: Vec<(String, Vec<String>)> = Vec::new();
        for line in text.lines() {
            if line.starts_with('#') {
                out.push((line.trim_start_matches('#').trim().to_string(), Vec::new()));
            } else if let (Some(rest), Some((_, names))) = (line.strip_prefix('|'), out.last_mut())
            {
                let cell = rest.split('|').next().unwrap_or("");
                names.extend(cell.split('`').skip(1).step_by(2).map(str::to_string));
            }
        }
        out
    }

    /// docs/schema.md lists exactly the columns of every kind and side table.
    #[test]
    fn the_schema_doc_lists_exactly_every_column() {
        let doc = documented();
        let section = |h: &str| -> Vec<String> {
            doc.iter()
                .find(|(t, _)| t.starts_with(h))
                .unwrap_or_else(|| panic!("docs/schema.md has no section `{h}`"))
                .1
                .clone()
        };
        let head: Vec<String> = std::iter::once("job_id")
            .chain(model::PARAM_NAMES)
            .chain(["status", "message"])
            .map(str::to_string)
            .collect();
        assert_eq!(section("Columns of every row"), head);
        let sorted = |mut v: Vec<String>| {
            v.sort();
            v
        };
        for (kind, tables) in schemas().into_iter().filter(|(k, _)| *k != "toy") {
            for (k, (name, cols)) in tables.iter().enumerate() {
                let heading = if k == 0 {
                    format!("`{kind}`")
                } else {
                    format!("`{name}/`")
                };
                let mut listed = section(&heading);
                let actual: Vec<String> = std::iter::once("job_id")
                    .chain(cols.iter().map(|c| c.name))
                    .map(str::to_string)
                    .collect();
                if k == 0 {
                    // the main table's common columns are documented once; a kind may repeat some
                    listed.retain(|c| !head.contains(c));
                    let own: Vec<String> = actual
                        .iter()
                        .filter(|c| !head.contains(c))
                        .cloned()
                        .collect();
                    assert_eq!(sorted(listed), sorted(own), "docs/schema.md, {heading}");
                } else {
                    assert_eq!(sorted(listed), sorted(actual), "docs/schema.md, {heading}");
                }
            }
        }
        // and no section documents a kind or a side table that does not exist
        let side: Vec<String> = schemas()
            .into_iter()
            .flat_map(|(_, t)| t.into_iter().skip(1).map(|(n, _)| format!("{n}/")))
            .collect();
        for (h, _) in &doc {
            let name = h.strip_prefix('`').and_then(|h| h.split('`').next());
            if let Some(name) = name {
                assert!(
                    KINDS.contains(&name) || side.iter().any(|s| s == name),
                    "docs/schema.md documents `{name}`"
                );
            }
        }
    }

    /// Every kind's described settings have distinct keys (a fingerprint must not collide).
    #[test]
    fn descriptions_have_distinct_keys() {
        let plan = |t: &str| crate::config::Plan::from_str(std::path::Path::new("d.toml"), t);
        for kind in KINDS {
            let extra = if *kind == "continuation" {
                "[continuation]\nparam = \"vb\"\nvalues = [0.1, 0.2]\n"
            } else {
                ""
            };
            let p = plan(&format!("kind = \"{kind}\"\n{extra}")).unwrap();
            let d = p.task.describe();
            let mut keys: Vec<_> = d.iter().map(|(k, _)| k.clone()).collect();
            keys.sort();
            keys.dedup();
            assert_eq!(keys.len(), d.len(), "{kind}: {d:?}");
        }
    }
}
