//! `stickslip plot`: the figure that fits a dataset's kind, drawn with the `figures` crate.
//!
//! [`plot`] reads the dataset's main table ([`Table`]), looks at the kind recorded in its
//! footer metadata and hands the table to one module per kind, which builds a
//! [`figures::Figure`] from the columns (the paper's figures: Fig. 2 from `hopf_curve`, Fig. 3
//! from `critical_velocity`, Figs. 4–5 from `continuation`, Fig. 6 from `simulate`, a heat
//! map of the rightmost root from `eigen`). Every failure — an empty dataset, a kind without a
//! figure, a missing column — is a [`PlotError`] naming the directory and the reason.
//!
//! A kind's figure is its [`crate::kinds::Kind::FIGURE`]: a function of type [`FigureFn`]
//! (here one module per kind), found by the kind's name.

pub(crate) mod continuation;
pub(crate) mod critical_velocity;
pub(crate) mod criticality;
pub(crate) mod eigen;
pub(crate) mod fold_curve;
pub(crate) mod hopf_curve;
pub(crate) mod periodic_orbit;
pub(crate) mod simulate;

use crate::dataset::{self, DatasetError, keys};
use arrow::array::{Array, BooleanArray, RecordBatch, StringArray};
use arrow::datatypes::DataType;
use figures::{Corner, Figure, Panel, Series, XyChart};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A kind's figure: the main table of a dataset and an optional second dataset (`--with`).
pub type FigureFn = fn(&Table, Option<&Table>) -> Result<Figure, PlotError>;

/// Why a dataset could not be plotted.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The path is not a directory.
    #[error("{0} is not a dataset directory")]
    NotADir(PathBuf),
    /// Listing or reading the dataset failed.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// No complete part file.
    #[error("{dir}: empty dataset (no complete part files)")]
    Empty {
        /// The dataset.
        dir: PathBuf,
    },
    /// Nothing usable in the rows.
    #[error("{dir}: nothing to plot: {why}")]
    NoData {
        /// The dataset.
        dir: PathBuf,
        /// What is missing.
        why: String,
    },
    /// A kind without a figure.
    #[error("{dir}: cannot plot datasets of kind `{kind}` (plottable kinds: {})", crate::kinds::plottable().join(", "))]
    UnknownKind {
        /// The dataset.
        dir: PathBuf,
        /// Its kind.
        kind: String,
    },
    /// A column the figure needs is absent.
    #[error("{dir}: missing column `{column}` (a `{kind}` dataset needs it)")]
    MissingColumn {
        /// The dataset.
        dir: PathBuf,
        /// Its kind.
        kind: String,
        /// The column.
        column: String,
    },
    /// `--with` names a dataset this figure cannot use.
    #[error("--with {dir}: {why}")]
    With {
        /// The extra dataset.
        dir: PathBuf,
        /// Why it does not fit.
        why: String,
    },
    /// The data do not fit the figure (e.g. not two varied axes).
    #[error("{dir}: {why}")]
    Unfit {
        /// The dataset.
        dir: PathBuf,
        /// Why.
        why: String,
    },
    /// A part file could not be decoded.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
    /// Drawing failed.
    #[error(transparent)]
    Figure(#[from] figures::FigureError),
}

/// One table of a dataset (the main rows, or a side table), read whole.
#[derive(Debug)]
pub struct Table {
    /// The dataset directory.
    pub dir: PathBuf,
    /// The kind from the footer metadata.
    pub kind: String,
    /// The footer metadata of the first part.
    pub meta: BTreeMap<String, String>,
    batches: Vec<RecordBatch>,
}

fn read_parts(parts: &[dataset::PartInfo]) -> Result<Vec<RecordBatch>, PlotError> {
    let mut out = Vec::new();
    for p in parts {
        let err = |e: String| PlotError::Read {
            path: p.path.clone(),
            message: e,
        };
        let file = std::fs::File::open(&p.path).map_err(|e| err(e.to_string()))?;
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .and_then(|b| b.build())
            .map_err(|e| err(e.to_string()))?;
        for b in reader {
            out.push(b.map_err(|e| err(e.to_string()))?);
        }
    }
    Ok(out)
}

impl Table {
    /// Read the main table of `dir`.
    pub fn open(dir: &Path) -> Result<Self, PlotError> {
        Self::open_table(dir, None)
    }

    /// Read `dir`'s main table (`sub = None`) or its side table `sub`; an absent side table is
    /// [`PlotError::NoData`].
    pub fn open_table(dir: &Path, sub: Option<&str>) -> Result<Self, PlotError> {
        if !dir.is_dir() {
            return Err(PlotError::NotADir(dir.to_path_buf()));
        }
        let scan = dataset::scan(dir)?;
        let Some(first) = scan.parts.first() else {
            return Err(PlotError::Empty {
                dir: dir.to_path_buf(),
            });
        };
        let kind = first
            .meta
            .get(keys::KIND)
            .cloned()
            .unwrap_or_else(|| "?".into());
        let none = Vec::new();
        let parts = match sub {
            None => &scan.parts,
            Some(name) => scan.side.get(name).unwrap_or(&none),
        };
        if parts.is_empty() {
            return Err(PlotError::NoData {
                dir: dir.to_path_buf(),
                why: format!("no {}/ table", sub.unwrap_or("main")),
            });
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            kind,
            meta: first.meta.clone(),
            batches: read_parts(parts)?,
        })
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.batches.iter().map(|b| b.num_rows()).sum()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn columns(&self, name: &str) -> Result<Vec<&dyn Array>, PlotError> {
        let missing = || PlotError::MissingColumn {
            dir: self.dir.clone(),
            kind: self.kind.clone(),
            column: name.into(),
        };
        if self.batches.is_empty() {
            return Err(missing());
        }
        self.batches
            .iter()
            .map(|b| {
                b.column_by_name(name)
                    .map(|c| c.as_ref())
                    .ok_or_else(missing)
            })
            .collect()
    }

    fn bad_type(&self, name: &str, dt: &DataType) -> PlotError {
        PlotError::Unfit {
            dir: self.dir.clone(),
            why: format!("column `{name}` has type {dt}, not the expected one"),
        }
    }

    /// A numeric column as f64 (null = NaN).
    pub fn f64(&self, name: &str) -> Result<Vec<f64>, PlotError> {
        let mut out = Vec::with_capacity(self.len());
        for c in self.columns(name)? {
            let cast = arrow::compute::cast(c, &DataType::Float64)
                .map_err(|_| self.bad_type(name, c.data_type()))?;
            let a = cast
                .as_any()
                .downcast_ref::<arrow::array::Float64Array>()
                .ok_or_else(|| self.bad_type(name, c.data_type()))?;
            out.extend((0..a.len()).map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) }));
        }
        Ok(out)
    }

    /// A boolean column (null = `None`).
    pub fn bool(&self, name: &str) -> Result<Vec<Option<bool>>, PlotError> {
        let mut out = Vec::with_capacity(self.len());
        for c in self.columns(name)? {
            let a = c
                .as_any()
                .downcast_ref::<BooleanArray>()
                .ok_or_else(|| self.bad_type(name, c.data_type()))?;
            out.extend((0..a.len()).map(|i| (!a.is_null(i)).then(|| a.value(i))));
        }
        Ok(out)
    }

    /// A string column (null = "").
    pub fn str(&self, name: &str) -> Result<Vec<String>, PlotError> {
        let mut out = Vec::with_capacity(self.len());
        for c in self.columns(name)? {
            let cast = arrow::compute::cast(c, &DataType::Utf8)
                .map_err(|_| self.bad_type(name, c.data_type()))?;
            let a = cast
                .as_any()
                .downcast_ref::<StringArray>()
                .ok_or_else(|| self.bad_type(name, c.data_type()))?;
            out.extend((0..a.len()).map(|i| {
                if a.is_null(i) {
                    String::new()
                } else {
                    a.value(i).to_string()
                }
            }));
        }
        Ok(out)
    }

    /// `status == "ok"` per row.
    pub fn ok(&self) -> Result<Vec<bool>, PlotError> {
        Ok(self.str("status")?.iter().map(|s| s == "ok").collect())
    }

    /// The config stored in the footer, parsed (None if absent or no longer valid).
    pub fn plan(&self) -> Option<crate::config::Plan> {
        let text = self.meta.get(keys::CONFIG)?;
        let file = self
            .meta
            .get(keys::CONFIG_FILE)
            .cloned()
            .unwrap_or_else(|| "dataset.toml".into());
        crate::config::Plan::from_str(Path::new(&file), text).ok()
    }

    /// The error for "no usable rows".
    pub fn no_data(&self, why: &str) -> PlotError {
        PlotError::NoData {
            dir: self.dir.clone(),
            why: why.into(),
        }
    }
}

/// Distinct values in first-seen order (NaN skipped).
pub(crate) fn distinct(v: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &x in v {
        if x.is_finite() && !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// A short number for labels: `0.18`, `4.2`, `1e-3`.
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e4 {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.2e}")
    }
}

/// A panel of oscillation amplitude against the continued parameter (the `continuation` and
/// `periodic_orbit` figures): the amplitude axis from 0 (Hopf crosses sit there), the legend in
/// the emptier top corner.
pub(crate) fn amplitude_panel(series: Vec<Series>, title: String, x_label: &str) -> Panel {
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|q| q.0.is_finite() && q.1.is_finite())
    };
    let ymax = pts().map(|q| q.1).fold(0.0f64, f64::max).max(1e-3);
    let (x0, x1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
        (a.min(q.0), b.max(q.0))
    });
    let xm = 0.5 * (x0 + x1);
    let crowd = |right: bool| {
        pts()
            .filter(|q| q.1 > 0.6 * ymax && (q.0 > xm) == right)
            .count()
    };
    let legend = if crowd(true) > crowd(false) {
        Corner::UpperLeft
    } else {
        Corner::UpperRight
    };
    Panel::Xy(XyChart {
        y_range: Some((-0.04 * ymax, 1.45 * ymax)),
        title,
        x_label: x_label.to_string(),
        y_label: "amplitude (x_max − x_min)/2".into(),
        series,
        legend,
        ..XyChart::default()
    })
}

/// With more than two panels, one legend: every entry of every panel in the first panel's
/// legend (an entry missing there is added as an empty series), none in the others.
pub(crate) fn shared_legend(panels: &mut [Panel]) {
    if panels.len() <= 2 {
        return;
    }
    let mut entries: Vec<Series> = Vec::new();
    for panel in panels.iter_mut() {
        if let Panel::Xy(c) = panel {
            for s in &c.series {
                if s.label.is_some() && !entries.iter().any(|e| e.label == s.label) {
                    entries.push(Series {
                        points: Vec::new(),
                        ..s.clone()
                    });
                }
            }
        }
    }
    for (k, panel) in panels.iter_mut().enumerate() {
        if let Panel::Xy(c) = panel {
            if k == 0 {
                for e in &entries {
                    if !c.series.iter().any(|s| s.label == e.label) {
                        c.series.push(e.clone());
                    }
                }
            } else {
                for s in &mut c.series {
                    s.label = None;
                }
            }
        }
    }
}

/// One panel alone, up to four in two columns, more in four smaller columns.
pub(crate) fn panel_grid(mut panels: Vec<Panel>) -> Figure {
    match panels.len() {
        1 => Figure::single(panels.remove(0)),
        n => {
            let mut f = Figure::grid(panels, if n <= 4 { n.min(2) } else { 4 });
            if n > 4 {
                (f.panel_width, f.height) = (430, 330);
            }
            f
        }
    }
}

/// The figure for a table, by its kind ([`crate::kinds::figure`]).
pub fn figure_for(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    match crate::kinds::figure(&t.kind) {
        Some(f) => f(t, with),
        None => Err(PlotError::UnknownKind {
            dir: t.dir.clone(),
            kind: t.kind.clone(),
        }),
    }
}

/// Reject `--with` for figures that take none.
pub(crate) fn no_with(with: Option<&Table>) -> Result<(), PlotError> {
    match with {
        None => Ok(()),
        Some(w) => Err(PlotError::With {
            dir: w.dir.clone(),
            why: "this figure takes no second dataset".into(),
        }),
    }
}

/// Require `--with` to be of `kind`.
pub(crate) fn with_kind<'a>(
    with: Option<&'a Table>,
    kind: &str,
) -> Result<Option<&'a Table>, PlotError> {
    match with {
        Some(w) if w.kind != kind => Err(PlotError::With {
            dir: w.dir.clone(),
            why: format!(
                "is a `{}` dataset; this figure takes a `{kind}` one",
                w.kind
            ),
        }),
        w => Ok(w),
    }
}

/// Plot `dir` (with an optional second dataset) into `out` [default `dir/plot.png`]; returns
/// the file written.
pub fn plot(dir: &Path, out: Option<&Path>, with: Option<&Path>) -> Result<PathBuf, PlotError> {
    let t = Table::open(dir)?;
    let w = with.map(Table::open).transpose()?;
    let fig = figure_for(&t, w.as_ref())?;
    let out = out.map_or_else(|| dir.join("plot.png"), Path::to_path_buf);
    figures::render(&fig, &out)?;
    Ok(out)
}
