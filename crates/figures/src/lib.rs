//! # figures — charts from plain columns, to PNG or SVG
//!
//! A [`Figure`] is one or more [`Panel`]s side by side; a panel is an [`XyChart`] (lines,
//! dashed lines and markers, shaded rectangles, vertical marker lines, text notes) or a
//! [`Heatmap`] (a value over a rectilinear grid with a diverging colour map and its zero
//! contour traced by marching squares). [`render`] writes the figure to a `.png` or `.svg`
//! file. A DejaVu Sans font is embedded, so rendering needs no system fonts or libraries.
//!
//! The crate knows nothing of friction, datasets or Parquet: the sweep runner turns a dataset
//! into a figure specification and calls [`render`].
//!
//! ```no_run
//! use figures::{Figure, Panel, Series, SeriesStyle, XyChart, render};
//! let chart = XyChart {
//!     title: "x(τ)".into(),
//!     x_label: "τ".into(),
//!     y_label: "x".into(),
//!     series: vec![Series::line("x", (0..100).map(|i| (i as f64, (i as f64 / 10.0).sin())).collect(), 0)],
//!     ..XyChart::default()
//! };
//! render(&Figure::single(Panel::Xy(chart)), std::path::Path::new("x.png")).unwrap();
//! ```
#![warn(missing_docs)]

mod contour;

pub use contour::zero_contour;

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The output file's extension is neither `.png` nor `.svg`.
    #[error("cannot tell the image format of `{0}`: use a .png or .svg file name")]
    UnknownFormat(String),
    /// A panel has nothing to draw.
    #[error("nothing to plot in panel `{0}`: no finite data")]
    Empty(String),
    /// A heat map's values do not match its axes.
    #[error("heat map `{title}`: {got} values for a {nx} x {ny} grid")]
    GridMismatch {
        /// Panel title.
        title: String,
        /// Number of values given.
        got: usize,
        /// Grid columns.
        nx: usize,
        /// Grid rows.
        ny: usize,
    },
    /// The drawing backend failed (e.g. the file could not be written).
    #[error("drawing `{path}` failed: {message}")]
    Backend {
        /// Output path.
        path: String,
        /// The backend's message.
        message: String,
    },
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A solid polyline; NaN points break the line.
    Line,
    /// A dashed polyline; NaN points break the line.
    Dashed,
    /// Filled circles.
    Points,
    /// Hollow circles.
    HollowPoints,
    /// Crosses (e.g. Hopf points).
    Crosses,
    /// Filled triangles (e.g. folds).
    Triangles,
    /// Hollow squares (e.g. period doublings).
    Squares,
    /// A thin, pale polyline (context, e.g. the parts of a curve off the boundary).
    Faint,
}

/// One data series of an [`XyChart`].
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label; `None` keeps the series out of the legend.
    pub label: Option<String>,
    /// The points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// How to draw them.
    pub style: SeriesStyle,
    /// Index into the palette.
    pub color: usize,
}

impl Series {
    /// A solid line.
    pub fn line(label: &str, points: Vec<(f64, f64)>, color: usize) -> Self {
        Self {
            label: Some(label.into()),
            points,
            style: SeriesStyle::Line,
            color,
        }
    }

    /// Markers.
    pub fn points(label: &str, points: Vec<(f64, f64)>, color: usize) -> Self {
        Self {
            label: Some(label.into()),
            points,
            style: SeriesStyle::Points,
            color,
        }
    }

    /// The same series with another style.
    pub fn with_style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// The same series without a legend entry.
    pub fn unlabelled(mut self) -> Self {
        self.label = None;
        self
    }
}

/// A shaded rectangle `[x0, x1] × [y0, y1]` (e.g. a stable or unstable region).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Top edge.
    pub y1: f64,
    /// Palette index.
    pub color: usize,
    /// Opacity in (0, 1].
    pub opacity: f64,
}

/// A text note at data coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Note {
    /// x position.
    pub x: f64,
    /// y position.
    pub y: f64,
    /// The text.
    pub text: String,
}

/// Where a chart's legend sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Corner {
    /// Top right (the default).
    #[default]
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

/// A line/point chart.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct XyChart {
    /// Legend corner.
    pub legend: Corner,
    /// Panel title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The data.
    pub series: Vec<Series>,
    /// Shaded rectangles, drawn first.
    pub bands: Vec<Band>,
    /// Vertical lines at these x (e.g. schedule switch times).
    pub vlines: Vec<f64>,
    /// Text notes.
    pub notes: Vec<Note>,
    /// Fixed x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
}

/// A value over a rectilinear grid.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Heatmap {
    /// Panel title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Grid x values, increasing.
    pub xs: Vec<f64>,
    /// Grid y values, increasing.
    pub ys: Vec<f64>,
    /// Values row-major over (y, x): `values[j * xs.len() + i]` at `(xs[i], ys[j])`; NaN = none.
    pub values: Vec<f64>,
    /// What the colour means (shown in the title line).
    pub value_label: String,
    /// Trace the zero contour.
    pub zero_contour: bool,
    /// Series drawn on top (e.g. Hopf curves).
    pub overlay: Vec<Series>,
}

/// A chart panel.
#[derive(Clone, Debug, PartialEq)]
pub enum Panel {
    /// Line/point chart.
    Xy(XyChart),
    /// Heat map.
    Heatmap(Heatmap),
}

/// One or more panels, in rows of `columns` panels.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Panels, left to right, then top to bottom.
    pub panels: Vec<Panel>,
    /// Width in pixels of one panel.
    pub panel_width: u32,
    /// Height in pixels of one row of panels.
    pub height: u32,
    /// Panels per row; 0 puts them all in one row.
    pub columns: usize,
}

impl Figure {
    /// A one-panel figure of 900 × 600 pixels.
    pub fn single(panel: Panel) -> Self {
        Self {
            panels: vec![panel],
            panel_width: 900,
            height: 600,
            columns: 0,
        }
    }

    /// Panels side by side, 700 × 560 pixels each.
    pub fn row(panels: Vec<Panel>) -> Self {
        Self {
            panels,
            panel_width: 700,
            height: 560,
            columns: 0,
        }
    }

    /// Panels in a grid of `columns` per row, 520 × 400 pixels each.
    pub fn grid(panels: Vec<Panel>, columns: usize) -> Self {
        Self {
            panels,
            panel_width: 520,
            height: 400,
            columns: columns.max(1),
        }
    }

    /// (rows, columns) of the layout.
    pub fn layout(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = if self.columns == 0 {
            n
        } else {
            self.columns.min(n)
        };
        (n.div_ceil(cols), cols)
    }
}

/// A colour-blind-friendly qualitative palette (Okabe–Ito), cycled by index.
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    P[i % P.len()]
}

const FONT: &str = "sans-serif";
static FONT_ONCE: Once = Once::new();

fn register_font() {
    FONT_ONCE.call_once(|| {
        // The embedded font is a valid TrueType file; failure would only drop text.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        );
    });
}

/// Draw `fig` into `path` (`.png` or `.svg`, by extension).
pub fn render(fig: &Figure, path: &Path) -> Result<(), FigureError> {
    register_font();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let (rows, cols) = fig.layout();
    let size = (fig.panel_width * cols as u32, fig.height * rows as u32);
    let shown = path.display().to_string();
    let backend_err = |e: String| FigureError::Backend {
        path: shown.clone(),
        message: e,
    };
    match ext.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw_panels(fig, &root).map_err(backend_err)?;
            root.present().map_err(|e| backend_err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw_panels(fig, &root).map_err(backend_err)?;
            root.present().map_err(|e| backend_err(e.to_string()))
        }
        _ => Err(FigureError::UnknownFormat(shown)),
    }
}

fn draw_panels<DB: DrawingBackend>(
    fig: &Figure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly(fig.layout());
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        match panel {
            Panel::Xy(c) => draw_xy(c, area)?,
            Panel::Heatmap(h) => draw_heatmap(h, area)?,
        }
    }
    Ok(())
}

/// Finite bounds of some values, padded by 5 % (or ±0.5 when flat).
fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        return Some((lo - 0.5, hi + 0.5));
    }
    let pad = 0.05 * (hi - lo);
    Some((lo - pad, hi + pad))
}

/// Three significant digits, fixed-point in [1e-3, 1e4), scientific outside.
fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        let decimals = (2 - v.abs().log10().floor() as i32).clamp(0, 5) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}

/// Caption font size: `base`, or smaller so that `title` fits the panel's width (DejaVu Sans
/// averages ≈ 0.45 em per character in these titles), never below 11.
fn caption_size<DB: DrawingBackend>(title: &str, area: &DrawingArea<DB, Shift>, base: u32) -> u32 {
    let width = area.dim_in_pixel().0 as f64 - 24.0;
    let chars = title.chars().count().max(1) as f64;
    let fit = (width / (0.45 * chars)).floor();
    (fit.clamp(11.0, base as f64)) as u32
}

/// Split a polyline at non-finite points and clip it to the box `x ∈ xr`, `y ∈ yr`: a segment
/// that leaves the box ends at the crossing and the line resumes where it re-enters, so no
/// stretch outside the axes is drawn (plotters would clamp it onto the frame).
fn clipped_runs(points: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    for run in runs(points) {
        if let [p] = run[..] {
            if inside(p, xr, yr) {
                out.push(vec![p]);
            }
            continue;
        }
        let mut cur: Vec<(f64, f64)> = Vec::new();
        for w in run.windows(2) {
            match clip_segment(w[0], w[1], xr, yr) {
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        if cur.len() > 1 {
                            out.push(std::mem::take(&mut cur));
                        }
                        cur.clear();
                        cur.push(a);
                    }
                    cur.push(b);
                }
                None => {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                }
            }
        }
        if cur.len() > 1 {
            out.push(cur);
        }
    }
    out
}

fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
    (xr.0..=xr.1).contains(&p.0) && (yr.0..=yr.1).contains(&p.1)
}

/// The part of the segment `a → b` inside the box (Liang–Barsky), if any.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    xr: (f64, f64),
    yr: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - xr.0),
        (dx, xr.1 - a.0),
        (-dy, a.1 - yr.0),
        (dy, yr.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Split a polyline at non-finite points.
fn runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(last) = out.last_mut() {
                last.push((x, y));
            }
        } else if out.last().is_some_and(|l| !l.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

fn draw_xy<DB: DrawingBackend>(c: &XyChart, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let all = || c.series.iter().flat_map(|s| s.points.iter().copied());
    let xr = c
        .x_range
        .or_else(|| bounds(all().map(|p| p.0).chain(c.vlines.iter().copied())))
        .ok_or_else(|| FigureError::Empty(c.title.clone()).to_string())?;
    let yr = c
        .y_range
        .or_else(|| bounds(all().map(|p| p.1)))
        .ok_or_else(|| FigureError::Empty(c.title.clone()).to_string())?;
    let mut chart = ChartBuilder::on(area)
        .caption(&c.title, (FONT, caption_size(&c.title, area, 22)))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| e.to_string())?;
    for b in &c.bands {
        let color = palette(b.color).mix(b.opacity.clamp(0.02, 1.0)).filled();
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.x0, b.y0), (b.x1, b.y1)],
                color,
            )))
            .map_err(|e| e.to_string())?;
    }
    for &x in &c.vlines {
        let style = RGBColor(120, 120, 120).stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x, yr.0), (x, yr.1)],
                6,
                4,
                style,
            ))
            .map_err(|e| e.to_string())?;
    }
    let mut labelled = false;
    for s in &c.series {
        let color = palette(s.color);
        let label = s.label.clone();
        labelled |= label.is_some();
        let style = s.style;
        let legend = move |(x, y): (i32, i32)| -> DynElement<'static, DB, (i32, i32)> {
            match style {
                SeriesStyle::Points => Circle::new((x + 10, y), 4, color.filled()).into_dyn(),
                SeriesStyle::HollowPoints => {
                    Circle::new((x + 10, y), 4, color.stroke_width(2)).into_dyn()
                }
                SeriesStyle::Crosses => {
                    Cross::new((x + 10, y), 6, color.stroke_width(2)).into_dyn()
                }
                SeriesStyle::Triangles => {
                    TriangleMarker::new((x + 10, y), 6, color.filled()).into_dyn()
                }
                SeriesStyle::Squares => {
                    Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], color.stroke_width(2))
                        .into_dyn()
                }
                SeriesStyle::Dashed => PathElement::new(
                    vec![
                        (x, y),
                        (x + 6, y),
                        (x + 7, y),
                        (x + 13, y),
                        (x + 14, y),
                        (x + 20, y),
                    ],
                    color.stroke_width(2),
                )
                .into_dyn(),
                SeriesStyle::Faint => {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.mix(0.4).stroke_width(1))
                        .into_dyn()
                }
                SeriesStyle::Line => {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)).into_dyn()
                }
            }
        };
        match s.style {
            SeriesStyle::Line | SeriesStyle::Dashed | SeriesStyle::Faint => {
                let mut clipped = clipped_runs(&s.points, xr, yr);
                if clipped.is_empty() && label.is_some() {
                    // nothing inside the axes: the legend entry stays (an empty series)
                    clipped.push(Vec::new());
                }
                for (k, run) in clipped.into_iter().enumerate() {
                    let anno = if s.style == SeriesStyle::Line {
                        chart.draw_series(LineSeries::new(run, color.stroke_width(2)))
                    } else if s.style == SeriesStyle::Faint {
                        chart.draw_series(LineSeries::new(run, color.mix(0.4).stroke_width(1)))
                    } else {
                        chart.draw_series(DashedLineSeries::new(run, 8, 5, color.stroke_width(2)))
                    }
                    .map_err(|e| e.to_string())?;
                    if let (0, Some(l)) = (k, &label) {
                        anno.label(l.as_str()).legend(legend);
                    }
                }
            }
            SeriesStyle::Squares => {
                let pts = s.points.iter().copied().filter(|&p| inside(p, xr, yr));
                let anno = chart
                    .draw_series(pts.map(move |p| {
                        EmptyElement::at(p)
                            + Rectangle::new([(-5, -5), (5, 5)], color.stroke_width(2))
                    }))
                    .map_err(|e| e.to_string())?;
                if let Some(l) = &label {
                    anno.label(l.as_str()).legend(legend);
                }
            }
            SeriesStyle::Points
            | SeriesStyle::HollowPoints
            | SeriesStyle::Crosses
            | SeriesStyle::Triangles => {
                let pts = s.points.iter().copied().filter(|&p| inside(p, xr, yr));
                let anno = chart
                    .draw_series(pts.map(move |p| -> DynElement<'static, DB, (f64, f64)> {
                        match style {
                            SeriesStyle::Points => Circle::new(p, 3, color.filled()).into_dyn(),
                            SeriesStyle::HollowPoints => {
                                Circle::new(p, 3, color.stroke_width(1)).into_dyn()
                            }
                            SeriesStyle::Triangles => {
                                TriangleMarker::new(p, 6, color.filled()).into_dyn()
                            }
                            _ => Cross::new(p, 6, color.stroke_width(2)).into_dyn(),
                        }
                    }))
                    .map_err(|e| e.to_string())?;
                if let Some(l) = &label {
                    anno.label(l.as_str()).legend(legend);
                }
            }
        }
    }
    for n in &c.notes {
        chart
            .draw_series(std::iter::once(Text::new(
                n.text.clone(),
                (n.x, n.y),
                (FONT, 18),
            )))
            .map_err(|e| e.to_string())?;
    }
    if labelled {
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(match c.legend {
                Corner::UpperRight => SeriesLabelPosition::UpperRight,
                Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                Corner::LowerRight => SeriesLabelPosition::LowerRight,
                Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
            })
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Diverging colour: blue (negative) – white (0) – red (positive), `t ∈ [−1, 1]`.
fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if t < 0.0 {
        let s = -t;
        RGBColor(
            lerp(247.0, 33.0, s),
            lerp(247.0, 102.0, s),
            lerp(247.0, 172.0, s),
        )
    } else {
        RGBColor(
            lerp(247.0, 178.0, t),
            lerp(247.0, 24.0, t),
            lerp(247.0, 43.0, t),
        )
    }
}

/// Cell edges around sorted centres.
fn edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => Vec::new(),
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - 0.5 * (c[1] - c[0]));
            for w in c.windows(2) {
                e.push(0.5 * (w[0] + w[1]));
            }
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    }
}

fn draw_heatmap<DB: DrawingBackend>(
    h: &Heatmap,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let (nx, ny) = (h.xs.len(), h.ys.len());
    if h.values.len() != nx * ny {
        return Err(FigureError::GridMismatch {
            title: h.title.clone(),
            got: h.values.len(),
            nx,
            ny,
        }
        .to_string());
    }
    let scale = h
        .values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if nx == 0 || ny == 0 || scale == 0.0 && h.values.iter().all(|v| !v.is_finite()) {
        return Err(FigureError::Empty(h.title.clone()).to_string());
    }
    let (ex, ey) = (edges(&h.xs), edges(&h.ys));
    let title = if h.value_label.is_empty() {
        h.title.clone()
    } else {
        format!(
            "{}  (colour: {}, |max| = {})",
            h.title,
            h.value_label,
            short(scale)
        )
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&title, (FONT, caption_size(&title, area, 20)))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(ex[0]..ex[nx], ey[0]..ey[ny])
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&h.x_label)
        .y_desc(&h.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| e.to_string())?;
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let cells = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .filter_map(|(i, j)| {
            let v = h.values[j * nx + i];
            v.is_finite().then(|| {
                // signed square root spreads small values near the boundary
                let t = (v / scale).signum() * (v.abs() / scale).sqrt();
                Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    diverging(t).filled(),
                )
            })
        });
    chart.draw_series(cells).map_err(|e| e.to_string())?;
    if h.zero_contour {
        let segs = zero_contour(&h.xs, &h.ys, &h.values);
        chart
            .draw_series(
                segs.into_iter()
                    .map(|(a, b)| PathElement::new(vec![a, b], BLACK.stroke_width(2))),
            )
            .map_err(|e| e.to_string())?
            .label(format!("{} = 0", h.value_label))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
    }
    for s in &h.overlay {
        let color = palette(s.color);
        for run in clipped_runs(&s.points, (ex[0], ex[nx]), (ey[0], ey[ny])) {
            chart
                .draw_series(LineSeries::new(run, color.stroke_width(2)))
                .map_err(|e| e.to_string())?;
        }
    }
    if h.zero_contour {
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("figures-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn polylines_are_clipped_to_the_axes_box() {
        let (xr, yr) = ((0.0, 1.0), (0.0, 1.0));
        // in, out above, back in; a NaN break; a segment crossing the box; one far outside
        let pts = [
            (0.1, 0.1),
            (0.5, 0.5),
            (0.5, 2.0),
            (0.9, 0.5),
            (f64::NAN, 0.0),
            (-1.0, 0.5),
            (2.0, 0.5),
            (f64::NAN, 0.0),
            (3.0, 3.0),
            (4.0, 4.0),
        ];
        let r = clipped_runs(&pts, xr, yr);
        assert_eq!(r.len(), 3, "{r:?}");
        assert_eq!(r[0], vec![(0.1, 0.1), (0.5, 0.5), (0.5, 1.0)]);
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() + (a.1 - b.1).abs() < 1e-12;
        // re-entry on y = 1 between (0.5, 2) and (0.9, 0.5): t = 2/3, x = 0.5 + 0.4·2/3
        assert!(close(r[1][0], (0.5 + 0.4 * 2.0 / 3.0, 1.0)), "{r:?}");
        assert!(close(r[1][1], (0.9, 0.5)));
        assert_eq!(r[2], vec![(0.0, 0.5), (1.0, 0.5)]);
        // every drawn point is inside
        assert!(r.iter().flatten().all(|&p| inside(p, xr, yr)));
    }

    fn sample_chart() -> XyChart {
        XyChart {
            title: "test".into(),
            x_label: "t1".into(),
            y_label: "kc1".into(),
            series: vec![
                Series::line(
                    "a",
                    (0..50)
                        .map(|i| (i as f64, (i as f64 * 0.2).sin()))
                        .collect(),
                    0,
                ),
                Series::points("b", vec![(1.0, 0.5), (f64::NAN, 1.0), (3.0, -0.5)], 1)
                    .with_style(SeriesStyle::Crosses),
            ],
            bands: vec![Band {
                x0: 0.0,
                x1: 10.0,
                y0: -1.0,
                y1: 0.0,
                color: 2,
                opacity: 0.2,
            }],
            vlines: vec![25.0],
            notes: vec![Note {
                x: 5.0,
                y: 0.5,
                text: "A".into(),
            }],
            ..XyChart::default()
        }
    }

    #[test]
    fn renders_png_and_svg() {
        for name in ["xy.png", "xy.svg"] {
            let p = tmp(name);
            render(&Figure::single(Panel::Xy(sample_chart())), &p).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert!(bytes.len() > 1000, "{name} is {} bytes", bytes.len());
            if name.ends_with("png") {
                assert_eq!(&bytes[1..4], b"PNG");
            } else {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.contains("<svg") && text.contains("kc1"));
            }
        }
    }

    #[test]
    fn renders_heatmap_with_contour() {
        let xs: Vec<f64> = (0..20).map(|i| i as f64 / 19.0).collect();
        let ys = xs.clone();
        let values: Vec<f64> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| x + y - 1.0))
            .collect();
        let h = Heatmap {
            title: "re1".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            xs,
            ys,
            values,
            value_label: "re1".into(),
            zero_contour: true,
            overlay: vec![],
        };
        let p = tmp("heat.png");
        render(
            &Figure::row(vec![Panel::Heatmap(h), Panel::Xy(sample_chart())]),
            &p,
        )
        .unwrap();
        assert!(std::fs::metadata(&p).unwrap().len() > 1000);
    }

    #[test]
    fn errors_are_values() {
        let e = render(
            &Figure::single(Panel::Xy(sample_chart())),
            Path::new("x.jpg"),
        )
        .unwrap_err();
        assert!(matches!(e, FigureError::UnknownFormat(_)));
        let empty = XyChart {
            title: "nothing".into(),
            ..XyChart::default()
        };
        let e = render(&Figure::single(Panel::Xy(empty)), &tmp("e.png")).unwrap_err();
        assert!(e.to_string().contains("nothing to plot"), "{e}");
        let bad = Heatmap {
            title: "bad".into(),
            xs: vec![0.0, 1.0],
            ys: vec![0.0],
            values: vec![1.0],
            ..Heatmap::default()
        };
        let e = render(&Figure::single(Panel::Heatmap(bad)), &tmp("b.png")).unwrap_err();
        assert!(e.to_string().contains("1 values for a 2 x 1 grid"), "{e}");
    }
}
