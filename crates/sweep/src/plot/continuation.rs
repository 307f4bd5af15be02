//! `continuation`: oscillation amplitude against the continued parameter (v_b), the up branch
//! and the down branch, one panel per job (gain K_c1) — the paper's Figs. 4–5. Filled markers
//! are stick-slip runs (`stick`), hollow ones pure slip; crosses mark the Hopf points, from a
//! `critical_velocity` or `criticality` dataset given with `--with` (a `criticality` one marks
//! each point sub- or supercritical), else where `decayed` flips along a branch. The `--with`
//! rows of the panel's gain and of the delay nearest the panel's T₁ (within 2 %) are used; a
//! delay that is not exactly T₁ is named in the legend. An up/down difference is hysteresis
//! (coexisting attractors: a subcritical Hopf point).

use super::{PlotError, Table, distinct, num};
use crate::kinds::Task;
use figures::{Figure, Series, SeriesStyle};

/// One legend entry of Hopf marks: label, colour, points (at amplitude 0).
pub(crate) type Mark = (String, usize, Vec<(f64, f64)>);

/// The Hopf points of a `--with` dataset: `critical_velocity` (unlabelled) or `criticality`
/// (labelled by its `criticality` column).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct HopfMarks {
    /// Gain of each row.
    pub kc1: Vec<f64>,
    /// Delay of each row.
    pub t1: Vec<f64>,
    /// The Hopf point (NaN: none, or a failed row).
    pub vb_crit: Vec<f64>,
    /// `criticality` of each row ("" for a `critical_velocity` dataset or a null).
    pub class: Vec<String>,
    /// `true` for a `criticality` dataset.
    pub labelled: bool,
}

impl HopfMarks {
    /// Read a `critical_velocity` or `criticality` dataset; another kind is refused.
    pub fn read(w: &Table) -> Result<Self, PlotError> {
        let labelled = match w.kind.as_str() {
            "critical_velocity" => false,
            "criticality" => true,
            other => {
                return Err(PlotError::With {
                    dir: w.dir.clone(),
                    why: format!(
                        "is a `{other}` dataset; this figure takes a `critical_velocity` or \
                         `criticality` one"
                    ),
                });
            }
        };
        let ok = w.ok()?;
        let mut vb_crit = w.f64("vb_crit")?;
        for (v, ok) in vb_crit.iter_mut().zip(&ok) {
            if !ok {
                *v = f64::NAN;
            }
        }
        let class = if labelled {
            w.str("criticality")?
        } else {
            vec![String::new(); vb_crit.len()]
        };
        Ok(Self {
            kc1: w.f64("kc1")?,
            t1: w.f64("t1")?,
            vb_crit,
            class,
            labelled,
        })
    }

    /// The marks of the panel `(kc1, t1)`, `(legend label, colour, points at amplitude 0)` per
    /// class (colours fixed per class, so panels agree):
    /// rows of the same gain at the delay nearest `t1` (within 2 %), none if there is no such
    /// delay; a delay other than exactly `t1` is named in the labels.
    pub fn marks(&self, kc1: f64, t1: f64) -> Vec<Mark> {
        let same_k = |i: usize| (self.kc1[i] - kc1).abs() <= 1e-12 * kc1.abs().max(1.0);
        let Some(t_near) = (0..self.kc1.len())
            .filter(|&i| same_k(i) && self.t1[i].is_finite())
            .map(|i| self.t1[i])
            .min_by(|a, b| (a - t1).abs().total_cmp(&(b - t1).abs()))
            .filter(|t| (t - t1).abs() <= 0.02 * t1.abs().max(1.0))
        else {
            return Vec::new();
        };
        let delay = if t_near == t1 {
            String::new()
        } else {
            format!(", at T₁ = {} ≠ {}", num(t_near), num(t1))
        };
        let mut out: Vec<Mark> = Vec::new();
        for i in (0..self.kc1.len())
            .filter(|&i| same_k(i) && self.t1[i] == t_near && self.vb_crit[i].is_finite())
        {
            let (label, color) = match (self.labelled, self.class[i].as_str()) {
                (false, _) => (format!("Hopf point (linear{delay})"), 3),
                (true, "") => (format!("Hopf point (l1 unknown{delay})"), 5),
                (true, c) => (
                    format!("Hopf point, {c}{delay}"),
                    match c {
                        "subcritical" => 3,
                        "supercritical" => 2,
                        _ => 6,
                    },
                ),
            };
            match out.iter_mut().find(|(l, _, _)| *l == label) {
                Some((_, _, pts)) => pts.push((self.vb_crit[i], 0.0)),
                None => out.push((label, color, vec![(self.vb_crit[i], 0.0)])),
            }
        }
        out
    }
}

/// The figure.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    let marks = match with {
        None => None,
        Some(w) => Some(HopfMarks::read(w)?),
    };
    let param = match t.plan().map(|p| p.task) {
        Some(Task::Continuation(c)) => c.param.name(),
        _ => "vb",
    };
    let pname = super::eigen::symbol(param)
        .split(' ')
        .next()
        .unwrap_or(param)
        .to_string();
    let job = t.f64("job_id")?;
    let (kc1, t1) = (t.f64("kc1")?, t.f64("t1")?);
    let p = t.f64(param)?;
    let amp = t.f64("amplitude")?;
    let dir = t.str("direction")?;
    let stick = t.bool("stick")?;
    let decayed = t.bool("decayed")?;
    let ok = t.ok()?;
    let jobs = distinct(&job);
    let mut panels = Vec::new();
    for &j in &jobs {
        let rows: Vec<usize> = (0..job.len()).filter(|&i| job[i] == j).collect();
        let (k, tt) = (kc1[rows[0]], t1[rows[0]]);
        let mut series = Vec::new();
        for (c, d) in ["up", "down"].iter().enumerate() {
            let mut r: Vec<usize> = rows.iter().copied().filter(|&i| dir[i] == *d).collect();
            r.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
            let line: Vec<(f64, f64)> = r
                .iter()
                .map(|&i| (p[i], if ok[i] { amp[i] } else { f64::NAN }))
                .collect();
            let style = if c == 0 {
                SeriesStyle::Line
            } else {
                SeriesStyle::Dashed
            };
            series.push(Series::line(d, line, c).with_style(style));
            let pick = |want: bool| -> Vec<(f64, f64)> {
                r.iter()
                    .filter(|&&i| ok[i] && (stick[i] == Some(true)) == want)
                    .map(|&i| (p[i], amp[i]))
                    .collect()
            };
            series.push(Series::points("", pick(true), c).unlabelled());
            series.push(
                Series::points("", pick(false), c)
                    .with_style(SeriesStyle::HollowPoints)
                    .unlabelled(),
            );
        }
        series.push(Series::points("stick-slip", vec![], 6));
        series.push(Series::points("pure slip", vec![], 6).with_style(SeriesStyle::HollowPoints));
        // Hopf points
        match &marks {
            Some(m) => {
                for (label, color, pts) in m.marks(k, tt) {
                    series
                        .push(Series::points(&label, pts, color).with_style(SeriesStyle::Crosses));
                }
            }
            None => {
                let mut r: Vec<usize> = rows
                    .iter()
                    .copied()
                    .filter(|&i| dir[i] == "up" && ok[i] && decayed[i].is_some())
                    .collect();
                r.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
                let flips: Vec<(f64, f64)> = r
                    .windows(2)
                    .filter(|w| decayed[w[0]] != decayed[w[1]])
                    .map(|w| (0.5 * (p[w[0]] + p[w[1]]), 0.0))
                    .collect();
                if !flips.is_empty() {
                    series.push(
                        Series::points("decay flips (≈ Hopf)", flips, 3)
                            .with_style(SeriesStyle::Crosses),
                    );
                }
            }
        }
        if series
            .iter()
            .all(|s| s.points.iter().all(|q| !q.1.is_finite()))
        {
            continue;
        }
        panels.push(super::amplitude_panel(
            series,
            format!("K_c1 = {}, T₁ = {}", num(k), num(tt)),
            &pname,
        ));
    }
    if panels.is_empty() {
        return Err(t.no_data("no ok continuation rows"));
    }
    Ok(super::panel_grid(panels))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn marks(labelled: bool, rows: &[(f64, f64, f64, &str)]) -> HopfMarks {
        HopfMarks {
            kc1: rows.iter().map(|r| r.0).collect(),
            t1: rows.iter().map(|r| r.1).collect(),
            vb_crit: rows.iter().map(|r| r.2).collect(),
            class: rows.iter().map(|r| r.3.to_string()).collect(),
            labelled,
        }
    }

    #[test]
    fn criticality_marks_are_labelled_by_class() {
        let m = marks(
            true,
            &[
                (1.0, 0.75, 0.0042, "supercritical"),
                (1.0, 0.75, 0.1956, "subcritical"),
                (1.0, 0.5, 0.3, "supercritical"),
                (9.0, 0.75, 0.1359, "supercritical"),
                (1.0, 0.75, f64::NAN, ""),
            ],
        );
        let got = m.marks(1.0, 0.75);
        assert_eq!(
            got,
            vec![
                (
                    "Hopf point, supercritical".to_string(),
                    2,
                    vec![(0.0042, 0.0)]
                ),
                (
                    "Hopf point, subcritical".to_string(),
                    3,
                    vec![(0.1956, 0.0)]
                ),
            ]
        );
        assert!(m.marks(5.0, 0.75).is_empty(), "no rows of that gain");
    }

    #[test]
    fn a_delay_other_than_the_panels_is_named_and_a_far_one_is_not_used() {
        let m = marks(false, &[(9.0, 0.74, 0.136, ""), (9.0, 0.5, 0.2, "")]);
        assert_eq!(
            m.marks(9.0, 0.75),
            vec![(
                "Hopf point (linear, at T₁ = 0.74 ≠ 0.75)".to_string(),
                3,
                vec![(0.136, 0.0)]
            )]
        );
        assert_eq!(m.marks(9.0, 0.5)[0].0, "Hopf point (linear)");
        assert!(m.marks(9.0, 1.0).is_empty(), "0.74 is 26 % from 1.0");
    }
}
