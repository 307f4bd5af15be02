//! Configs: TOML → raw structs (`deny_unknown_fields`, with spans) → a validated [`Plan`].
//!
//! Everything a user can get wrong is caught here, before the first job runs, and reported as
//! a [`ConfigError`] naming the file, line, column, key path and what is allowed.
//! See `docs/config.md` for every key.

use crate::grid::{Dimension, Grid, Values};
use crate::kinds::{
    Task, continuation, critical_velocity, criticality, eigen, hopf_curve, simulate,
};
use model::{PARAM_NAMES, Params};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The kinds accepted by `kind = "..."`.
pub const KINDS: [&str; 7] = [
    "eigen",
    "critical_velocity",
    "criticality",
    "hopf_curve",
    "simulate",
    "continuation",
    "points",
];

/// Largest row group (rows).
pub const MAX_ROW_GROUP: usize = 131_072;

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
    /// Hash of the canonical form of the config (comments and layout do not count).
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
        let raw: RawConfig = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            ctx.err(
                span.clone(),
                &key_path_at(text, span.start),
                plain_types(e.message().trim()),
            )
        })?;
        let canonical: toml::Table = toml::from_str(text)
            .map_err(|e| ctx.err(e.span().unwrap_or(0..0), "<toml>", e.message().to_string()))?;
        let hash = fnv1a64(toml::to_string(&canonical).unwrap_or_default().as_bytes());
        ctx.validate(raw, path, text, format!("fnv1a64:{hash:016x}"))
    }

    /// The stem of the config file name (default output directory `results/<stem>/`).
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into())
    }
}

/// The dotted key (`section.key`) written on the line that holds byte `at`: the key before `=`
/// on that line and the last `[section]` / `[[section]]` header above it; `<toml>` when the line
/// holds no key (a syntax error elsewhere, a value continued from an earlier line).
fn key_path_at(text: &str, at: usize) -> String {
    let at = (0..=at.min(text.len()))
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    let key = line.split_once('=').map(|(k, _)| k.trim()).filter(|k| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_.-\"".contains(c))
    });
    let header = |l: &str| {
        let l = l.trim();
        l.strip_prefix("[[")
            .and_then(|h| h.strip_suffix("]]"))
            .or_else(|| l.strip_prefix('[').and_then(|h| h.strip_suffix(']')))
            .map(|h| h.trim().to_string())
    };
    if let Some(h) = header(line) {
        // the header line itself is wrong (an unknown section)
        return h;
    }
    // the innermost header above; `[[a.b]]` becomes `a.b[i]`, i counting its earlier copies
    let above: Vec<&str> = text[..start].lines().collect();
    let section = above.iter().enumerate().rev().find_map(|(i, l)| {
        let h = header(l)?;
        if l.trim_start().starts_with("[[") {
            let copies = above[..i]
                .iter()
                .filter(|m| header(m).as_ref() == Some(&h) && m.trim_start().starts_with("[["))
                .count();
            Some(format!("{h}[{copies}]"))
        } else {
            Some(h)
        }
    });
    match (section, key) {
        (Some(s), Some(k)) => format!("{s}.{}", k.trim_matches('"')),
        (None, Some(k)) => k.trim_matches('"').to_string(),
        _ => "<toml>".to_string(),
    }
}

/// serde's Rust type names in a TOML error, in words.
fn plain_types(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected an integer")
        .replace("expected u64", "expected a non-negative integer")
        .replace("as i128, ", "")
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

// ---------------------------------------------------------------- raw structs

macro_rules! with_params {
    ($(#[$m:meta])* struct $name:ident<$t:ty> { $($(#[$fm:meta])* $extra:ident : $ety:ty,)* }) => {
        $(#[$m])*
        #[derive(Deserialize, Default, Debug)]
        #[serde(deny_unknown_fields, default)]
        struct $name {
            kc1: Option<$t>, t1: Option<$t>, vb: Option<$t>, n0: Option<$t>, xi: Option<$t>,
            sigma0: Option<$t>, sigma1: Option<$t>, sigma2: Option<$t>, mu_s: Option<$t>,
            mu_k: Option<$t>, vs: Option<$t>,
            $($(#[$fm])* $extra: $ety,)*
        }
        impl $name {
            fn params(&self) -> [(&'static str, &Option<$t>); 11] {
                [("kc1", &self.kc1), ("t1", &self.t1), ("vb", &self.vb), ("n0", &self.n0),
                 ("xi", &self.xi), ("sigma0", &self.sigma0), ("sigma1", &self.sigma1),
                 ("sigma2", &self.sigma2), ("mu_s", &self.mu_s), ("mu_k", &self.mu_k),
                 ("vs", &self.vs)]
            }
        }
    };
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    kind: Spanned<String>,
    description: Option<String>,
    params: Option<Spanned<RawParams>>,
    grid: Option<Spanned<RawGrid>>,
    eigen: Option<Spanned<RawSpectral>>,
    critical_velocity: Option<Spanned<RawCritical>>,
    criticality: Option<Spanned<RawCriticality>>,
    hopf_curve: Option<Spanned<RawHopf>>,
    simulate: Option<Spanned<RawSimulate>>,
    continuation: Option<Spanned<RawContinuation>>,
    output: Option<Spanned<RawOutput>>,
}

with_params!(struct RawParams<Spanned<f64>> {});
with_params!(struct RawGrid<Spanned<toml::Value>> { zip: Vec<Spanned<RawZip>>, });
with_params!(struct RawZip<Spanned<toml::Value>> {});
with_params!(struct RawChange<Spanned<f64>> { t: Option<Spanned<f64>>, });

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawSpectral {
    nodes: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    max_nodes: Option<Spanned<i64>>,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawCritical {
    vb_min: Option<Spanned<f64>>,
    vb_max: Option<Spanned<f64>>,
    points: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    spectral: Option<Spanned<RawSpectral>>,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawCriticality {
    vb_min: Option<Spanned<f64>>,
    vb_max: Option<Spanned<f64>>,
    points: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    spectral: Option<Spanned<RawSpectral>>,
    degenerate_rel_tol: Option<Spanned<f64>>,
}

/// The vb-search keys shared by `[critical_velocity]` and `[criticality]`.
struct VbSearch<'a> {
    vb_min: &'a Option<Spanned<f64>>,
    vb_max: &'a Option<Spanned<f64>>,
    points: &'a Option<Spanned<i64>>,
    tol: &'a Option<Spanned<f64>>,
    spectral: Option<&'a Spanned<RawSpectral>>,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawHopf {
    t1_max: Option<Spanned<f64>>,
    kc1_max: Option<Spanned<f64>>,
    samples: Option<Spanned<i64>>,
    spectral: Option<Spanned<RawSpectral>>,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawSimulate {
    t_end: Option<Spanned<f64>>,
    settle: Option<Spanned<f64>>,
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    method: Option<Spanned<String>>,
    max_steps: Option<Spanned<i64>>,
    stick_tol: Option<Spanned<f64>>,
    perturbation: Option<Spanned<Vec<f64>>>,
    output_interval: Option<Spanned<f64>>,
    segment_settle: Option<Spanned<f64>>,
    schedule: Vec<Spanned<RawChange>>,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawContinuation {
    param: Option<Spanned<String>>,
    values: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
struct RawOutput {
    row_group_rows: Option<Spanned<i64>>,
    part_rows: Option<Spanned<i64>>,
    part_seconds: Option<Spanned<f64>>,
}

// ---------------------------------------------------------------- validation

struct Ctx<'a> {
    file: String,
    text: &'a str,
}

type R<T> = Result<T, ConfigError>;

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, path: &str, message: impl Into<String>) -> ConfigError {
        let at = span.start.min(self.text.len());
        let mut at = at;
        while !self.text.is_char_boundary(at) {
            at -= 1;
        }
        let before = &self.text[..at];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ConfigError {
            file: self.file.clone(),
            line,
            column,
            path: path.to_string(),
            message: message.into(),
        }
    }

    fn float(&self, v: &Option<Spanned<f64>>, path: &str, default: f64, ok: Check) -> R<f64> {
        match v {
            None => Ok(default),
            Some(s) => {
                let x = *s.get_ref();
                if ok.accepts(x) {
                    Ok(x)
                } else {
                    Err(self.err(
                        s.span(),
                        path,
                        format!("{x} is not allowed: must be {}", ok.describe()),
                    ))
                }
            }
        }
    }

    fn int(
        &self,
        v: &Option<Spanned<i64>>,
        path: &str,
        default: u64,
        min: i64,
        max: i64,
    ) -> R<u64> {
        match v {
            None => Ok(default),
            Some(s) => {
                let x = *s.get_ref();
                if (min..=max).contains(&x) {
                    Ok(x as u64)
                } else {
                    Err(self.err(
                        s.span(),
                        path,
                        format!("{x} is not allowed: must be an integer in [{min}, {max}]"),
                    ))
                }
            }
        }
    }

    fn validate(&self, raw: RawConfig, path: &Path, text: &str, hash: String) -> R<Plan> {
        let kind = raw.kind.get_ref().as_str();
        if !KINDS.contains(&kind) {
            return Err(self.err(
                raw.kind.span(),
                "kind",
                format!("unknown kind `{kind}`: allowed are {}", quoted(&KINDS)),
            ));
        }
        // sections that belong to other kinds
        type Section<'a> = (&'a str, Option<Range<usize>>, &'a [&'a str]);
        let sections: [Section; 6] = [
            ("eigen", raw.eigen.as_ref().map(|s| s.span()), &["eigen"]),
            (
                "critical_velocity",
                raw.critical_velocity.as_ref().map(|s| s.span()),
                &["critical_velocity"],
            ),
            (
                "criticality",
                raw.criticality.as_ref().map(|s| s.span()),
                &["criticality"],
            ),
            (
                "hopf_curve",
                raw.hopf_curve.as_ref().map(|s| s.span()),
                &["hopf_curve"],
            ),
            (
                "simulate",
                raw.simulate.as_ref().map(|s| s.span()),
                &["simulate", "continuation"],
            ),
            (
                "continuation",
                raw.continuation.as_ref().map(|s| s.span()),
                &["continuation"],
            ),
        ];
        for (name, span, users) in sections {
            if let Some(span) = span
                && !users.contains(&kind)
            {
                return Err(self.err(
                    span,
                    name,
                    format!(
                        "section [{name}] is used only by kind = {}, but kind = \"{kind}\"",
                        quoted(users)
                    ),
                ));
            }
        }

        let base = self.params(raw.params.as_ref())?;
        let mut dims = self.grid(raw.grid.as_ref())?;
        let grid_span = |name: &str| -> Option<Range<usize>> {
            let g = raw.grid.as_ref()?;
            let axis = g
                .get_ref()
                .params()
                .into_iter()
                .find(|(n, _)| *n == name)?
                .1
                .as_ref()
                .map(|v| v.span());
            axis.or_else(|| {
                g.get_ref()
                    .zip
                    .iter()
                    .find(|z| {
                        z.get_ref()
                            .params()
                            .iter()
                            .any(|(n, v)| *n == name && v.is_some())
                    })
                    .map(|z| z.span())
            })
        };
        let forbid = |name: &str, why: &str| -> R<()> {
            match grid_span(name) {
                Some(span) => Err(self.err(
                    span,
                    &format!("grid.{name}"),
                    format!("`{name}` cannot be a grid axis for kind = \"{kind}\": {why}"),
                )),
                None => Ok(()),
            }
        };

        let task = match kind {
            "points" => Task::Points,
            "eigen" => Task::Eigen(self.spectral(raw.eigen.as_ref(), "eigen")?),
            "critical_velocity" => {
                forbid(
                    "vb",
                    "it is searched over [critical_velocity] vb_min … vb_max",
                )?;
                Task::CriticalVelocity(self.critical(raw.critical_velocity.as_ref())?)
            }
            "criticality" => {
                forbid(
                    "vb",
                    "the Hopf points are searched over [criticality] vb_min … vb_max",
                )?;
                Task::Criticality(self.criticality(raw.criticality.as_ref())?)
            }
            "hopf_curve" => {
                forbid("kc1", "the curves are traced in the (t1, kc1) plane")?;
                forbid("t1", "the curves are traced in the (t1, kc1) plane")?;
                Task::HopfCurve(self.hopf(raw.hopf_curve.as_ref())?)
            }
            "simulate" => Task::Simulate(self.simulate(raw.simulate.as_ref())?),
            _ => {
                let sim = self.simulate(raw.simulate.as_ref())?;
                if let Some(s) = raw
                    .simulate
                    .as_ref()
                    .and_then(|s| s.get_ref().output_interval.as_ref())
                {
                    return Err(self.err(s.span(), "simulate.output_interval", "time series are not written for kind = \"continuation\"; use kind = \"simulate\""));
                }
                if let Some(s) = raw
                    .simulate
                    .as_ref()
                    .and_then(|s| s.get_ref().segment_settle.as_ref())
                {
                    return Err(self.err(s.span(), "simulate.segment_settle", "segment summaries are not written for kind = \"continuation\"; use kind = \"simulate\""));
                }
                let (param, values) = self.continuation(raw.continuation.as_ref(), &raw.kind)?;
                forbid(
                    param,
                    "it is the continued parameter ([continuation] param)",
                )?;
                let changes = raw.simulate.as_ref().map(|s| &s.get_ref().schedule);
                for (k, c) in changes.into_iter().flatten().enumerate() {
                    if let Some((_, Some(v))) =
                        c.get_ref().params().into_iter().find(|(n, _)| *n == param)
                    {
                        return Err(self.err(
                            v.span(),
                            &format!("simulate.schedule[{k}].{param}"),
                            format!("`{param}` is the continued parameter ([continuation] param): a schedule must not change it"),
                        ));
                    }
                }
                Task::Continuation(continuation::Settings { param, values, sim })
            }
        };
        let output = self.output(raw.output.as_ref())?;
        let grid = Grid::new(base, std::mem::take(&mut dims)).ok_or_else(|| {
            self.err(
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

    fn params(&self, raw: Option<&Spanned<RawParams>>) -> R<Params> {
        let mut p = Params::paper();
        if let Some(raw) = raw {
            for (name, v) in raw.get_ref().params() {
                if let Some(v) = v {
                    let x = *v.get_ref();
                    if let Err(allowed) = param_check(name, x) {
                        return Err(self.err(
                            v.span(),
                            &format!("params.{name}"),
                            format!("{x} is out of range: `{name}` must be {allowed}"),
                        ));
                    }
                    p.set(name, x);
                }
            }
        }
        Ok(p)
    }

    fn grid(&self, raw: Option<&Spanned<RawGrid>>) -> R<Vec<Dimension>> {
        let Some(raw) = raw else {
            return Ok(Vec::new());
        };
        let g = raw.get_ref();
        let mut dims = Vec::new();
        let mut used: Vec<&'static str> = Vec::new();
        for (name, v) in g.params() {
            if let Some(v) = v {
                let values = self.axis(v, &format!("grid.{name}"), name)?;
                used.push(name);
                dims.push(Dimension {
                    len: values.len(),
                    axes: vec![(name, values)],
                });
            }
        }
        for (k, z) in g.zip.iter().enumerate() {
            let mut axes = Vec::new();
            let mut len: Option<(u64, &'static str)> = None;
            for (name, v) in z.get_ref().params() {
                let Some(v) = v else { continue };
                let path = format!("grid.zip[{k}].{name}");
                if used.contains(&name) {
                    return Err(self.err(v.span(), &path, format!("`{name}` is already varied elsewhere in [grid]; each parameter may vary in one place only")));
                }
                let values = self.axis(v, &path, name)?;
                if let Some((n, first)) = len
                    && n != values.len()
                {
                    return Err(self.err(v.span(), &path, format!("zip lists must have equal lengths: `{name}` has {} values but `{first}` has {n}", values.len())));
                }
                len.get_or_insert((values.len(), name));
                used.push(name);
                axes.push((name, values));
            }
            let Some((len, _)) = len else {
                return Err(self.err(
                    z.span(),
                    &format!("grid.zip[{k}]"),
                    format!(
                        "an empty [[grid.zip]] table: give lists for some of {}",
                        quoted(&PARAM_NAMES)
                    ),
                ));
            };
            dims.push(Dimension { axes, len });
        }
        Ok(dims)
    }

    /// An axis: number, list, { linspace = [a, b, n] } or { logspace = [a, b, n] }.
    fn axis(&self, v: &Spanned<toml::Value>, path: &str, name: &str) -> R<Values> {
        let allowed =
            "a number, a list of numbers, { linspace = [a, b, n] } or { logspace = [a, b, n] }";
        let span = v.span();
        let num = |x: &toml::Value| -> Option<f64> {
            match x {
                toml::Value::Integer(i) => Some(*i as f64),
                toml::Value::Float(f) => Some(*f),
                _ => None,
            }
        };
        let in_range = |x: f64| -> R<f64> {
            match param_check(name, x) {
                Ok(()) => Ok(x),
                Err(allowed) => Err(self.err(
                    span.clone(),
                    path,
                    format!("value {x} is out of range: `{name}` must be {allowed}"),
                )),
            }
        };
        let values = match v.get_ref() {
            x @ (toml::Value::Integer(_) | toml::Value::Float(_)) => {
                Values::List(vec![in_range(num(x).unwrap_or(f64::NAN))?])
            }
            toml::Value::Array(items) => {
                if items.is_empty() {
                    return Err(self.err(span, path, "empty axis: give at least one value"));
                }
                let mut out = Vec::with_capacity(items.len());
                for it in items {
                    let x = num(it).ok_or_else(|| {
                        self.err(
                            span.clone(),
                            path,
                            format!("expected a list of numbers, found {}", it.type_str()),
                        )
                    })?;
                    out.push(in_range(x)?);
                }
                Values::List(out)
            }
            toml::Value::Table(t) => {
                let (key, spec) = match (t.len(), t.iter().next()) {
                    (1, Some((k, s))) if k == "linspace" || k == "logspace" => (k.as_str(), s),
                    _ => return Err(self.err(span, path, format!("expected {allowed}; a table must have exactly one key, `linspace` or `logspace`"))),
                };
                let arr = spec.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                    self.err(
                        span.clone(),
                        path,
                        format!(
                            "`{key}` takes [a, b, n]: first value, last value, number of values"
                        ),
                    )
                })?;
                let (a, b) = match (num(&arr[0]), num(&arr[1])) {
                    (Some(a), Some(b)) => (a, b),
                    _ => {
                        return Err(self.err(
                            span,
                            path,
                            format!("`{key}` = [a, b, n]: a and b must be numbers"),
                        ));
                    }
                };
                let n = match &arr[2] {
                    toml::Value::Integer(n) if *n >= 1 => *n as u64,
                    _ => return Err(self.err(
                        span,
                        path,
                        format!(
                            "`{key}` = [a, b, n]: n must be an integer >= 1 (the number of values)"
                        ),
                    )),
                };
                let (a, b) = (in_range(a)?, in_range(b)?);
                if key == "linspace" {
                    Values::Linspace { a, b, n }
                } else {
                    if a <= 0.0 || b <= 0.0 {
                        return Err(self.err(span, path, "`logspace` = [a, b, n]: a and b are the first and last VALUES (not exponents) and must be > 0"));
                    }
                    Values::Logspace { a, b, n }
                }
            }
            other => {
                return Err(self.err(
                    span,
                    path,
                    format!("expected {allowed}, found {}", other.type_str()),
                ));
            }
        };
        Ok(values)
    }

    fn spectral(&self, raw: Option<&Spanned<RawSpectral>>, path: &str) -> R<eigen::Settings> {
        let d = eigen::Settings::default();
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        let max_nodes = self.int(
            &r.max_nodes,
            &format!("{path}.max_nodes"),
            d.max_nodes as u64,
            2,
            10_000,
        )? as usize;
        let nodes = match &r.nodes {
            None => None,
            Some(_) => Some(self.int(&r.nodes, &format!("{path}.nodes"), 0, 2, 10_000)? as usize),
        };
        let tol = self.float(&r.tol, &format!("{path}.tol"), d.tol, Check::Positive)?;
        Ok(eigen::Settings {
            nodes,
            tol,
            max_nodes,
        })
    }

    fn critical(&self, raw: Option<&Spanned<RawCritical>>) -> R<critical_velocity::Settings> {
        let Some(raw) = raw else {
            return Ok(critical_velocity::Settings::default());
        };
        let r = raw.get_ref();
        let keys = VbSearch {
            vb_min: &r.vb_min,
            vb_max: &r.vb_max,
            points: &r.points,
            tol: &r.tol,
            spectral: r.spectral.as_ref(),
        };
        self.vb_search(&keys, raw.span(), "critical_velocity")
    }

    fn criticality(&self, raw: Option<&Spanned<RawCriticality>>) -> R<criticality::Settings> {
        let d = criticality::Settings::default();
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        let keys = VbSearch {
            vb_min: &r.vb_min,
            vb_max: &r.vb_max,
            points: &r.points,
            tol: &r.tol,
            spectral: r.spectral.as_ref(),
        };
        Ok(criticality::Settings {
            search: self.vb_search(&keys, raw.span(), "criticality")?,
            degenerate_rel_tol: self.float(
                &r.degenerate_rel_tol,
                "criticality.degenerate_rel_tol",
                d.degenerate_rel_tol,
                Check::Positive,
            )?,
        })
    }

    fn vb_search(
        &self,
        r: &VbSearch,
        span: Range<usize>,
        section: &str,
    ) -> R<critical_velocity::Settings> {
        let d = critical_velocity::Settings::default();
        let vb_min = self.float(
            r.vb_min,
            &format!("{section}.vb_min"),
            d.vb_min,
            Check::Positive,
        )?;
        let vb_max = self.float(
            r.vb_max,
            &format!("{section}.vb_max"),
            d.vb_max,
            Check::Positive,
        )?;
        if vb_max <= vb_min {
            let span = r
                .vb_max
                .as_ref()
                .or(r.vb_min.as_ref())
                .map_or(span, |s| s.span());
            return Err(self.err(
                span,
                &format!("{section}.vb_max"),
                format!("vb_max = {vb_max} must be > vb_min = {vb_min}"),
            ));
        }
        Ok(critical_velocity::Settings {
            vb_min,
            vb_max,
            points: self.int(
                r.points,
                &format!("{section}.points"),
                d.points as u64,
                2,
                1_000_000,
            )? as usize,
            tol: self.float(r.tol, &format!("{section}.tol"), d.tol, Check::Positive)?,
            spectral: self.spectral(r.spectral, &format!("{section}.spectral"))?,
        })
    }

    fn hopf(&self, raw: Option<&Spanned<RawHopf>>) -> R<hopf_curve::Settings> {
        let d = hopf_curve::Settings::default();
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        Ok(hopf_curve::Settings {
            // bounded so that the scan (50 × samples frequencies, one branch per 2π/(ω_hi t1_max))
            // stays finite and in memory
            t1_max: self.float(
                &r.t1_max,
                "hopf_curve.t1_max",
                d.t1_max,
                Check::PositiveUpTo(MAX_T1_MAX),
            )?,
            kc1_max: self.float(
                &r.kc1_max,
                "hopf_curve.kc1_max",
                d.kc1_max,
                Check::PositiveUpTo(MAX_KC1_MAX),
            )?,
            samples: self.int(
                &r.samples,
                "hopf_curve.samples",
                d.samples as u64,
                2,
                MAX_HOPF_SAMPLES,
            )? as usize,
            spectral: self.spectral(r.spectral.as_ref(), "hopf_curve.spectral")?,
        })
    }

    fn simulate(&self, raw: Option<&Spanned<RawSimulate>>) -> R<simulate::Settings> {
        let d = simulate::Settings::default();
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        let t_end = self.float(&r.t_end, "simulate.t_end", d.t_end, Check::Positive)?;
        let settle_default = if d.settle < t_end {
            d.settle
        } else {
            0.8 * t_end
        };
        let settle = self.float(
            &r.settle,
            "simulate.settle",
            settle_default,
            Check::NonNegative,
        )?;
        if settle >= t_end {
            let span = r
                .settle
                .as_ref()
                .or(r.t_end.as_ref())
                .map_or(raw.span(), |s| s.span());
            return Err(self.err(
                span,
                "simulate.settle",
                format!(
                    "settle = {settle} must be < t_end = {t_end} (summaries use [settle, t_end])"
                ),
            ));
        }
        let method = match &r.method {
            None => d.method,
            Some(m) => *simulate::METHODS
                .iter()
                .find(|x| **x == m.get_ref())
                .ok_or_else(|| {
                    self.err(
                        m.span(),
                        "simulate.method",
                        format!(
                            "unknown method `{}`: allowed are {}",
                            m.get_ref(),
                            quoted(&simulate::METHODS)
                        ),
                    )
                })?,
        };
        let perturbation = match &r.perturbation {
            None => d.perturbation,
            Some(p) => {
                let v = p.get_ref();
                match v.as_slice() {
                    [a, b, c] if v.iter().all(|x| x.is_finite()) => [*a, *b, *c],
                    _ => {
                        return Err(self.err(
                            p.span(),
                            "simulate.perturbation",
                            "must be three finite numbers [dx, du, dz]",
                        ));
                    }
                }
            }
        };
        let output_interval = match &r.output_interval {
            None => None,
            Some(_) => {
                let h = self.float(
                    &r.output_interval,
                    "simulate.output_interval",
                    0.0,
                    Check::Positive,
                )?;
                if t_end / h > 1e8 {
                    return Err(self.err(
                        r.output_interval.as_ref().map_or(raw.span(), |s| s.span()),
                        "simulate.output_interval",
                        format!("{h} gives more than 10^8 samples per job over t_end = {t_end}"),
                    ));
                }
                Some(h)
            }
        };
        let mut schedule = Vec::new();
        let mut last_t = 0.0;
        for (k, c) in r.schedule.iter().enumerate() {
            let path = format!("simulate.schedule[{k}]");
            let ch = c.get_ref();
            let Some(t) = &ch.t else {
                return Err(self.err(
                    c.span(),
                    &path,
                    "missing `t`: each change is { t = switch time, <param> = new value, … }",
                ));
            };
            let tv = self.float(&ch.t, &format!("{path}.t"), 0.0, Check::NonNegative)?;
            if tv < last_t || tv > t_end {
                return Err(self.err(t.span(), &format!("{path}.t"), format!("t = {tv} must lie in [{last_t}, t_end = {t_end}]: changes are sorted by time")));
            }
            last_t = tv;
            let mut any = false;
            for (name, v) in ch.params() {
                let Some(v) = v else { continue };
                let x = *v.get_ref();
                if let Err(allowed) = param_check(name, x) {
                    return Err(self.err(
                        v.span(),
                        &format!("{path}.{name}"),
                        format!("{x} is out of range: `{name}` must be {allowed}"),
                    ));
                }
                schedule.push((tv, name, x));
                any = true;
            }
            if !any {
                return Err(self.err(
                    c.span(),
                    &path,
                    format!(
                        "a schedule change sets no parameter: add one of {}",
                        quoted(&PARAM_NAMES)
                    ),
                ));
            }
        }
        let segment_settle = match &r.segment_settle {
            None => None,
            Some(s) => {
                let x = self.float(
                    &r.segment_settle,
                    "simulate.segment_settle",
                    0.0,
                    Check::NonNegative,
                )?;
                self.segment_settle_fits(x, s.span(), &schedule, t_end)?;
                Some(x)
            }
        };
        Ok(simulate::Settings {
            t_end,
            settle,
            rtol: self.float(&r.rtol, "simulate.rtol", d.rtol, Check::Positive)?,
            atol: self.float(&r.atol, "simulate.atol", d.atol, Check::Positive)?,
            method,
            max_steps: self.int(&r.max_steps, "simulate.max_steps", d.max_steps, 1, i64::MAX)?,
            stick_tol: self.float(
                &r.stick_tol,
                "simulate.stick_tol",
                d.stick_tol,
                Check::NonNegative,
            )?,
            perturbation,
            output_interval,
            schedule,
            segment_settle,
        })
    }

    /// Every stretch between schedule changes (and 0, t_end) must be longer than
    /// `segment_settle`, or its summary window would be empty.
    fn segment_settle_fits(
        &self,
        x: f64,
        span: Range<usize>,
        schedule: &[(f64, &str, f64)],
        t_end: f64,
    ) -> R<()> {
        let mut cuts: Vec<f64> = vec![0.0];
        cuts.extend(
            schedule
                .iter()
                .map(|c| c.0)
                .filter(|&t| t > 0.0 && t < t_end),
        );
        cuts.push(t_end);
        cuts.dedup();
        let (k, len) = cuts.windows(2).map(|w| w[1] - w[0]).enumerate().fold(
            (0, f64::INFINITY),
            |m, (k, l)| if l < m.1 { (k, l) } else { m },
        );
        if x >= len {
            return Err(self.err(
                span,
                "simulate.segment_settle",
                format!(
                    "{x} is not allowed: must be < the shortest stretch between schedule changes \
                     (segment {k}: [{}, {}], length {len}), or that segment's summary window is empty",
                    cuts[k],
                    cuts[k + 1]
                ),
            ));
        }
        Ok(())
    }

    fn continuation(
        &self,
        raw: Option<&Spanned<RawContinuation>>,
        kind: &Spanned<String>,
    ) -> R<(&'static str, Values)> {
        let Some(raw) = raw else {
            return Err(self.err(
                kind.span(),
                "continuation",
                "kind = \"continuation\" needs a [continuation] section with `param` and `values`",
            ));
        };
        let r = raw.get_ref();
        let Some(param) = &r.param else {
            return Err(self.err(
                raw.span(),
                "continuation.param",
                format!(
                    "missing: the continued parameter, one of {}",
                    quoted(&PARAM_NAMES)
                ),
            ));
        };
        let name = PARAM_NAMES
            .iter()
            .find(|n| **n == param.get_ref())
            .ok_or_else(|| {
                self.err(
                    param.span(),
                    "continuation.param",
                    format!(
                        "unknown parameter `{}`: allowed are {}",
                        param.get_ref(),
                        quoted(&PARAM_NAMES)
                    ),
                )
            })?;
        let Some(values) = &r.values else {
            return Err(self.err(
                raw.span(),
                "continuation.values",
                "missing: the values of the continued parameter (a list, linspace or logspace)",
            ));
        };
        let v = self.axis(values, "continuation.values", name)?;
        let increasing = (1..v.len()).all(|i| v.get(i) > v.get(i - 1));
        if !increasing {
            return Err(self.err(values.span(), "continuation.values", "must be strictly increasing: they are swept up in this order, then down in reverse"));
        }
        if v.len() > u32::MAX as u64 {
            return Err(self.err(values.span(), "continuation.values", "too many values"));
        }
        Ok((name, v))
    }

    fn output(&self, raw: Option<&Spanned<RawOutput>>) -> R<OutputOptions> {
        let d = OutputOptions::default();
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        Ok(OutputOptions {
            row_group_rows: self.int(
                &r.row_group_rows,
                "output.row_group_rows",
                d.row_group_rows as u64,
                1,
                MAX_ROW_GROUP as i64,
            )? as usize,
            part_rows: self.int(
                &r.part_rows,
                "output.part_rows",
                d.part_rows as u64,
                1,
                i64::from(u32::MAX),
            )? as usize,
            part_seconds: self.float(
                &r.part_seconds,
                "output.part_seconds",
                d.part_seconds,
                Check::PositiveUpTo(MAX_PART_SECONDS),
            )?,
        })
    }
}

/// Largest `[hopf_curve] t1_max`.
const MAX_T1_MAX: f64 = 1e3;
/// Largest `[hopf_curve] kc1_max`.
const MAX_KC1_MAX: f64 = 1e6;
/// Largest `[hopf_curve] samples` (the scan holds 50 × samples frequencies).
const MAX_HOPF_SAMPLES: i64 = 100_000;
/// Largest `[output] part_seconds` (about 30 years).
const MAX_PART_SECONDS: f64 = 1e9;

/// Whether `x` is allowed for parameter `name`; `Err(allowed range in words)` if not.
fn param_check(name: &str, x: f64) -> Result<(), &'static str> {
    match Params::range_of(name) {
        Some(r) if r.contains(x) => Ok(()),
        Some(r) => Err(r.describe()),
        None if x.is_finite() => Ok(()),
        None => Err("finite"),
    }
}

#[derive(Clone, Copy)]
enum Check {
    NonNegative,
    Positive,
    /// `0 < x ≤ max`
    PositiveUpTo(f64),
}

impl Check {
    fn accepts(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Check::NonNegative => x >= 0.0,
                Check::Positive => x > 0.0,
                Check::PositiveUpTo(max) => x > 0.0 && x <= max,
            }
    }
    fn describe(self) -> String {
        match self {
            Check::NonNegative => "finite and >= 0".into(),
            Check::Positive => "finite and > 0".into(),
            Check::PositiveUpTo(max) => format!("> 0 and <= {max:e}"),
        }
    }
}

fn quoted(items: &[&str]) -> String {
    items
        .iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(p.task, Task::Eigen(eigen::Settings::default()));
        assert_eq!(p.output, OutputOptions::default());
    }

    #[test]
    fn integers_are_numbers_and_axes_keep_the_parameter_order() {
        let p =
            plan("kind = \"points\"\n[params]\nn0 = 2\n[grid]\nt1 = [1, 2]\nkc1 = 3\n").unwrap();
        assert_eq!(p.grid.base.n0, 2.0);
        let names: Vec<_> = p.grid.varied().collect();
        assert_eq!(names, ["kc1", "t1"], "PARAM_NAMES order, not file order");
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
            "kind = \"simulate\"\n[simulate]\nt_end = 100\n[[simulate.schedule]]\nt = 10\nkc1 = 2\nt1 = 0.5\n[[simulate.schedule]]\nt = 10\nkc1 = 3\n",
        )
        .unwrap();
        let Task::Simulate(s) = p.task else {
            panic!("kind")
        };
        assert_eq!(
            s.schedule,
            vec![(10.0, "kc1", 2.0), (10.0, "t1", 0.5), (10.0, "kc1", 3.0)]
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
