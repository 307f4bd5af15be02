//! Configs: TOML → raw structs (`deny_unknown_fields`, with spans) → a validated [`Plan`].
//!
//! Everything a user can get wrong is caught here, before the first job runs, and reported as
//! a [`ConfigError`] naming the file, line, column, key path and what is allowed. The parts:
//! [`raw`] (the common raw sections; each kind's own section is a raw struct in its module
//! under `kinds/`), `location` (spans to line:column), `checks` (ranges), `grid` (the axes),
//! and this module (the order of validation, [`KindCx`] for the kinds, the output options).
//! See `docs/config.md` for every key.

mod checks;
mod grid;
mod location;
pub mod raw;

pub use crate::kinds::KINDS;
pub use checks::{Check, param_check, quoted};
pub use location::Ctx;

use crate::grid::Grid;
use crate::kinds::{RawConfig, SECTIONS, Task};
use model::Param;
use raw::RawOutput;
use std::ops::{Deref, Range};
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Largest row group (rows).
pub const MAX_ROW_GROUP: usize = 131_072;

/// Largest `[output] part_seconds` (about 30 years).
const MAX_PART_SECONDS: f64 = 1e9;

/// A config error at a place in the file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {path}: {message}")]
pub struct ConfigError {
    /// The config file.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// Key path, e.g. `grid.kc1` (`<file>` when no key applies).
    pub path: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// Output layout settings (`[output]`).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputOptions {
    /// Rows per Parquet row group (≤ 131072).
    pub row_group_rows: usize,
    /// A part file is closed after this many rows …
    pub part_rows: usize,
    /// … or after this many seconds (whichever first), so a killed run loses little.
    pub part_seconds: f64,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            row_group_rows: MAX_ROW_GROUP,
            part_rows: 1 << 20,
            part_seconds: 60.0,
        }
    }
}

/// A validated config: ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Path of the config file.
    pub path: PathBuf,
    /// Its text, verbatim (stored in the dataset's metadata).
    pub text: String,
    /// Fingerprint of the resolved plan ([`Plan::resolved`]): comments, layout, output
    /// settings and defaults written out or left implicit do not count; every value that
    /// changes a row does.
    pub hash: String,
    /// Free-text description.
    pub description: Option<String>,
    /// The grid of jobs.
    pub grid: Grid,
    /// What each job computes.
    pub task: Task,
    /// Output layout.
    pub output: OutputOptions,
}

impl Plan {
    /// Read and validate a config file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            file: path.display().to_string(),
            line: 0,
            column: 0,
            path: "<file>".into(),
            message: format!("cannot read the config: {e}"),
        })?;
        Self::from_str(path, &text)
    }

    /// Validate a config text (`path` is used in messages and for the default output dir).
    pub fn from_str(path: &Path, text: &str) -> Result<Self, ConfigError> {
        let ctx = Ctx {
            file: path.display().to_string(),
            text,
        };
        let mut tables = vec!["params", "grid", "output", "*.spectral"];
        tables.extend(crate::kinds::SECTIONS.iter().map(|(name, _)| *name));
        ctx.check_section_shapes(&tables, &["grid.zip", "simulate.schedule"])?;
        let raw: RawConfig = ctx.deserialize()?;
        let mut plan = validate(&ctx, raw, path, text, String::new())?;
        plan.hash = plan.fingerprint();
        Ok(plan)
    }

    /// Every setting of the resolved plan, after defaults, as `(key, value)` in a fixed order:
    /// the kind, the eleven base parameters, each grid dimension and the kind's settings.
    /// Values are written by our own formatting (floats in Rust's shortest round-trip form,
    /// which is exact), not by a TOML library, so the list depends only on the values.
    /// Output settings (part sizes) shape files, not rows, and are left out.
    pub fn resolved(&self) -> Vec<(String, String)> {
        use crate::grid::Values;
        let mut v = vec![("kind".to_string(), self.task.kind().to_string())];
        let base = self.grid.base.values();
        for (name, value) in model::PARAM_NAMES.iter().zip(base) {
            v.push((format!("params.{name}"), value.to_string()));
        }
        for (i, d) in self.grid.dims.iter().enumerate() {
            for (name, values) in &d.axes {
                let text = match values {
                    Values::List(xs) => {
                        let xs: Vec<String> = xs.iter().map(|x| x.to_string()).collect();
                        format!("list [{}]", xs.join(", "))
                    }
                    Values::Linspace { a, b, n } => format!("linspace [{a}, {b}, {n}]"),
                    Values::Logspace { a, b, n } => format!("logspace [{a}, {b}, {n}]"),
                };
                v.push((format!("grid.{i}.{name}"), text));
            }
        }
        let kind = self.task.kind();
        v.extend(
            self.task
                .describe()
                .into_iter()
                .map(|(k, val)| (format!("{kind}.{k}"), val)),
        );
        v
    }

    /// The resolved plan as text, one `key = value` line per setting (stored in datasets).
    pub fn resolved_text(&self) -> String {
        self.resolved()
            .iter()
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect()
    }

    /// `fnv1a64:…` of [`Plan::resolved_text`].
    pub fn fingerprint(&self) -> String {
        format!("fnv1a64:{:016x}", fnv1a64(self.resolved_text().as_bytes()))
    }

    /// The stem of the config file name (default output directory `results/<stem>/`).
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into())
    }
}

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// What a kind's [`crate::kinds::Kind::from_config`] sees: the raw config (its sections are
/// fields named after the kinds) and, through `Deref`, the error and range helpers of
/// [`Ctx`].
pub struct KindCx<'a> {
    ctx: &'a Ctx<'a>,
    /// The whole raw config.
    pub raw: &'a RawConfig,
}

impl<'a> Deref for KindCx<'a> {
    type Target = Ctx<'a>;
    fn deref(&self) -> &Ctx<'a> {
        self.ctx
    }
}

impl KindCx<'_> {
    /// The span of `kind = "..."` (for "this kind needs a section" errors).
    pub fn kind_span(&self) -> Range<usize> {
        self.raw.kind.span()
    }

    /// Refuse a grid axis (or zip group) over parameter `name`: `why` says why this kind
    /// cannot take it.
    pub fn forbid_axis(&self, name: Param, why: &str) -> Result<(), ConfigError> {
        match grid::axis_span(self.raw.grid.as_ref(), name) {
            Some(span) => Err(self.err(
                span,
                &format!("grid.{name}"),
                format!(
                    "`{name}` cannot be a grid axis for kind = \"{}\": {why}",
                    self.raw.kind.get_ref()
                ),
            )),
            None => Ok(()),
        }
    }
}

/// The order of validation: the kind, section ownership, `[params]`, `[grid]`, the kind's
/// sections, `[output]`, the grid's size.
fn validate(
    ctx: &Ctx<'_>,
    raw: RawConfig,
    path: &Path,
    text: &str,
    hash: String,
) -> Result<Plan, ConfigError> {
    let kind = raw.kind.get_ref().as_str();
    let Some((_, own)) = SECTIONS.iter().find(|(k, _)| *k == kind) else {
        return Err(ctx.err(
            raw.kind.span(),
            "kind",
            format!("unknown kind `{kind}`: allowed are {}", quoted(KINDS)),
        ));
    };
    // sections that belong to other kinds
    for (name, span) in raw.sections() {
        if !own.contains(&name) {
            let users: Vec<&str> = SECTIONS
                .iter()
                .filter(|(_, s)| s.contains(&name))
                .map(|(k, _)| *k)
                .collect();
            return Err(ctx.err(
                span,
                name,
                format!(
                    "section [{name}] is used only by kind = {}, but kind = \"{kind}\"",
                    quoted(&users)
                ),
            ));
        }
    }
    let base = ctx.params(raw.params.as_ref())?;
    let dims = ctx.grid(raw.grid.as_ref())?;
    let cx = KindCx { ctx, raw: &raw };
    let task = match Task::from_config(kind, &cx) {
        Some(t) => t?,
        None => unreachable_kind(ctx, &raw)?,
    };
    let output = output(ctx, raw.output.as_ref())?;
    let grid = Grid::new(base, dims).ok_or_else(|| {
        ctx.err(
            raw.grid.as_ref().map_or(0..0, |g| g.span()),
            "grid",
            "the grid has more than 2^64 points",
        )
    })?;
    Ok(Plan {
        path: path.to_path_buf(),
        text: text.to_string(),
        hash,
        description: raw.description,
        grid,
        task,
        output,
    })
}

/// `SECTIONS` and `Task::from_config` come from the same registry, so a kind found in one is
/// found in the other; this reports the impossible case as a config error, not a panic.
fn unreachable_kind(ctx: &Ctx<'_>, raw: &RawConfig) -> Result<Task, ConfigError> {
    Err(ctx.err(
        raw.kind.span(),
        "kind",
        format!(
            "kind `{}` is registered without settings",
            raw.kind.get_ref()
        ),
    ))
}

fn output(cx: &Ctx<'_>, raw: Option<&Spanned<RawOutput>>) -> Result<OutputOptions, ConfigError> {
    let d = OutputOptions::default();
    let Some(raw) = raw else { return Ok(d) };
    let r = raw.get_ref();
    Ok(OutputOptions {
        row_group_rows: cx.int(
            &r.row_group_rows,
            "output.row_group_rows",
            d.row_group_rows as u64,
            1,
            MAX_ROW_GROUP as i64,
        )? as usize,
        part_rows: cx.int(
            &r.part_rows,
            "output.part_rows",
            d.part_rows as u64,
            1,
            i64::from(u32::MAX),
        )? as usize,
        part_seconds: cx.float(
            &r.part_seconds,
            "output.part_seconds",
            d.part_seconds,
            Check::PositiveUpTo(MAX_PART_SECONDS),
        )?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinds::eigen;
    use model::Params;

    fn plan(text: &str) -> Result<Plan, ConfigError> {
        Plan::from_str(Path::new("t.toml"), text)
    }

    /// `check(config, line, key path)`: the config is refused at that line and key.
    fn check(text: &str, line: usize, path: &str) {
        let e = plan(text).expect_err(text);
        assert_eq!((e.line, e.path.as_str()), (line, path), "{e}");
        assert!(e.to_string().starts_with(&format!("t.toml:{line}:")), "{e}");
    }

    #[test]
    fn defaults_are_the_papers_and_one_job() {
        let p = plan("kind = \"eigen\"\n").unwrap();
        assert_eq!(p.grid.total, 1);
        assert_eq!(p.grid.point(0), Params::paper());
        assert_eq!(p.task, Task::Eigen(eigen::Settings::eigen_default()));
        assert_eq!(p.output, OutputOptions::default());
    }

    #[test]
    fn integers_are_numbers_and_axes_keep_the_parameter_order() {
        let p =
            plan("kind = \"points\"\n[params]\nn0 = 2\n[grid]\nt1 = [1, 2]\nkc1 = 3\n").unwrap();
        assert_eq!(p.grid.base.n0, 2.0);
        let names: Vec<_> = p.grid.varied().collect();
        assert_eq!(
            names,
            [Param::Kc1, Param::T1],
            "PARAM_NAMES order, not file order"
        );
        assert_eq!(p.grid.total, 2);
        assert_eq!((p.grid.point(1).kc1, p.grid.point(1).t1), (3.0, 2.0));
    }

    #[test]
    fn logspace_takes_values_not_exponents() {
        let p = plan("kind = \"points\"\n[grid]\nvs = { logspace = [0.01, 1, 3] }\n").unwrap();
        let v: Vec<f64> = (0..3).map(|i| p.grid.point(i).vs).collect();
        assert_eq!(v[0], 0.01);
        assert!((v[1] - 0.1).abs() < 1e-15);
        assert_eq!(v[2], 1.0);
    }

    #[test]
    fn zips_are_one_dimension_after_the_axes() {
        let p = plan(
            "kind = \"points\"\n[grid]\nkc1 = [0, 1]\n[[grid.zip]]\nvb = [0.1, 0.2, 0.3]\nn0 = [1, 2, 3]\n",
        )
        .unwrap();
        assert_eq!(p.grid.total, 6);
        let q = p.grid.point(4);
        assert_eq!((q.kc1, q.vb, q.n0), (1.0, 0.2, 2.0));
    }

    #[test]
    fn the_fingerprint_sees_defaults_resolved_not_how_they_are_written() {
        // A default written out equals the default left implicit; a changed default does not.
        let d = model::simulation::SimulationOptions::default();
        let implicit = plan("kind = \"simulate\"\n[grid]\nkc1 = [1, 2]\n").unwrap();
        let explicit = plan(&format!(
            "kind = \"simulate\"\n[grid]\nkc1 = [1.0, 2.0]\n[simulate]\nrtol = {:e}\n",
            d.rtol
        ))
        .unwrap();
        let changed = plan(&format!(
            "kind = \"simulate\"\n[grid]\nkc1 = [1, 2]\n[simulate]\nrtol = {:e}\n",
            d.rtol * 2.0
        ))
        .unwrap();
        assert_eq!(implicit.hash, explicit.hash);
        assert_ne!(implicit.hash, changed.hash);
        let lines = implicit.resolved_text();
        assert!(lines.contains("params.kc1 = "), "{lines}");
        assert!(lines.contains("grid.0.kc1 = list [1, 2]"), "{lines}");
        assert!(lines.contains("simulate.rtol = "), "{lines}");
        // Output settings do not change rows.
        let parts =
            plan("kind = \"simulate\"\n[grid]\nkc1 = [1, 2]\n[output]\npart_rows = 7\n").unwrap();
        assert_eq!(parts.hash, implicit.hash);
    }

    #[test]
    fn the_hash_ignores_comments_and_layout_but_not_values() {
        let a = plan("kind = \"eigen\"\n[grid]\nkc1 = [1, 2]\n")
            .unwrap()
            .hash;
        let b = plan("# hi\nkind   = \"eigen\"\n\n[grid]\nkc1 = [ 1, 2 ] # gains\n")
            .unwrap()
            .hash;
        let c = plan("kind = \"eigen\"\n[grid]\nkc1 = [1, 3]\n")
            .unwrap()
            .hash;
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn schedules_are_sorted_changes_of_named_parameters() {
        let p = plan(
            "kind = \"simulate\"\n[simulate]\nt_end = 100\n[[simulate.schedule]]\nt = 10\nkc1 = 2\nt1 = 0.5\n[[simulate.schedule]]\nt = 20\nkc1 = 3\n",
        )
        .unwrap();
        let Task::Simulate(s) = p.task else {
            panic!("kind")
        };
        assert_eq!(
            s.schedule,
            vec![
                (10.0, Param::Kc1, 2.0),
                (10.0, Param::T1, 0.5),
                (20.0, Param::Kc1, 3.0)
            ]
        );
        assert_eq!(s.settle, 80.0, "default settle inside a short run");
    }

    #[test]
    fn errors_name_line_and_key() {
        check("kind = \"eigen\"\n[grid]\nkc1 = []\n", 3, "grid.kc1");
        check("kind = \"eigen\"\n\n[params]\nmu_k = 0\n", 4, "params.mu_k");
        check(
            "kind = \"eigen\"\n[[grid.zip]]\nkc1 = [1]\nt1 = [1, 2]\n",
            4,
            "grid.zip[0].t1",
        );
        check(
            "kind = \"simulate\"\n[simulate]\nt_end = inf\n",
            3,
            "simulate.t_end",
        );
        // the model's option ranges, reported at the key
        check(
            "kind = \"simulate\"\n[simulate]\natol = 0\n",
            3,
            "simulate.atol",
        );
        check(
            "kind = \"continuation\"\n[simulate]\nstick_tol = -1\n",
            3,
            "simulate.stick_tol",
        );
        check("kind = \"eigen\"\nbogus = 1\n", 2, "bogus");
        check("kind = \"eigen\"\n[[grid.zip]]\n", 2, "grid.zip[0]");
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        let e = plan("kind = \"eigen\"\n# σ0 …\n[params]\nσ = 1\n").expect_err("unknown key");
        assert_eq!(e.line, 4);
        assert_eq!(e.column, 1);
    }
}
