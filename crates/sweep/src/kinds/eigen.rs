//! `eigen`: the rightmost characteristic roots of the sliding equilibrium (spectral method of
//! Breda–Maset–Vermiglio 2005 with Newton refinement, in `model::charts::point_stability`).

use super::{Kind, kv};
use crate::config::{Check, ConfigError, KindCx};
use crate::plot::FigureFn;
use crate::table::Output;
use model::Params;
use model::charts::{ChartWorkspace, SpectralOptions, point_stability_with};
use serde::Deserialize;
use std::cell::RefCell;
use toml::Spanned;

thread_local! {
    /// Scratch of the spectral method, one per worker thread: the hot loop does not allocate it
    /// per job.
    static WORKSPACE: RefCell<ChartWorkspace> = RefCell::new(ChartWorkspace::new());
}

/// Spectral accuracy settings (`[eigen]`, `[critical_velocity.spectral]`, `[hopf_curve.spectral]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Fixed number of Chebyshev nodes; `None` chooses it from `tol`.
    pub nodes: Option<usize>,
    /// Requested absolute accuracy of the rightmost roots.
    pub tol: f64,
    /// Largest N tried adaptively.
    pub max_nodes: usize,
}

/// The raw `[eigen]` section (and every `.spectral` subsection).
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawSpectral {
    nodes: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    max_nodes: Option<Spanned<i64>>,
}

impl Default for Settings {
    fn default() -> Self {
        let d = SpectralOptions::default();
        Self {
            nodes: d.nodes,
            tol: d.tol,
            max_nodes: d.max_nodes,
        }
    }
}

/// `max_nodes` of the `eigen` kind when the config gives none: large enough for a strongly
/// unstable equilibrium with a long delay (a rightmost root at Re s = 46 with t1 = 5 needs
/// N = 315, the adaptive test asking `|s| t1 ≤ N`), where the `.spectral` subsections of the
/// scanning kinds keep the model's 200 (their scans take the sign of the rightmost root).
/// Points that converge at fewer nodes stop there; a near-degenerate delay term (`kc1`
/// below about 1e-11 at t1 = 5, whose delay roots lie beyond what double precision
/// resolves) runs to the end, in about 1.5 s.
pub const EIGEN_MAX_NODES: usize = 1000;

impl Settings {
    /// The `eigen` kind's defaults: the model's, with `max_nodes` = [`EIGEN_MAX_NODES`].
    pub fn eigen_default() -> Self {
        Self {
            max_nodes: EIGEN_MAX_NODES,
            ..Self::default()
        }
    }

    /// The model's options.
    #[allow(clippy::needless_update)] // forward-compatible with fields the model adds
    pub fn options(&self) -> SpectralOptions {
        SpectralOptions {
            nodes: self.nodes,
            tol: self.tol,
            max_nodes: self.max_nodes,
            // fields the model may add keep their defaults
            ..Default::default()
        }
    }

    /// "N = 20" or "N ≤ 200 adaptive to tol 1e-10".
    pub fn describe_nodes(&self) -> String {
        match self.nodes {
            Some(n) => format!("N = {n}"),
            None => format!("N ≤ {} adaptive to tol {:e}", self.max_nodes, self.tol),
        }
    }

    /// Validate a spectral section at key path `path` (`eigen`, `hopf_curve.spectral`, …),
    /// the keys it leaves out taking their values from `d`.
    pub fn from_raw(
        cx: &KindCx<'_>,
        raw: Option<&Spanned<RawSpectral>>,
        path: &str,
        d: Self,
    ) -> Result<Self, ConfigError> {
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        let max_nodes = cx.int(
            &r.max_nodes,
            &format!("{path}.max_nodes"),
            d.max_nodes as u64,
            2,
            10_000,
        )? as usize;
        let nodes = match &r.nodes {
            None => None,
            Some(_) => Some(cx.int(&r.nodes, &format!("{path}.nodes"), 0, 2, 10_000)? as usize),
        };
        let tol = cx.float(
            &r.tol,
            &format!("{path}.tol"),
            d.tol,
            Check::Within(model::charts::SPECTRAL_TOL_MIN, model::charts::SPECTRAL_TOL_MAX),
        )?;
        Ok(Self {
            nodes,
            tol,
            max_nodes,
        })
    }

    /// (key, value) pairs under `prefix`.
    pub fn describe_as(&self, prefix: &str) -> Vec<(String, String)> {
        vec![
            kv(
                format!("{prefix}nodes"),
                self.nodes.map_or("auto".into(), |n| n.to_string()),
            ),
            kv(format!("{prefix}tol"), self.tol),
            kv(format!("{prefix}max_nodes"), self.max_nodes),
        ]
    }
}

crate::record! {
    /// re1, im1, re2, im2, n_unstable, stable, nodes, residual.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct EigenRow {
        /// Real part of the rightmost root.
        pub re1: Option<f64>,
        /// Its imaginary part.
        pub im1: Option<f64>,
        /// Real part of the next root.
        pub re2: Option<f64>,
        /// Its imaginary part.
        pub im2: Option<f64>,
        /// Number of unstable roots.
        pub n_unstable: Option<u32>,
        /// `n_unstable == 0`.
        pub stable: Option<bool>,
        /// Chebyshev nodes N used.
        pub nodes: Option<u32>,
        /// Residual of the refined roots.
        pub residual: Option<f64>,
    }
}

impl Kind for Settings {
    const NAME: &'static str = "eigen";
    const SECTIONS: &'static [&'static str] = &["eigen"];
    type Section = RawSpectral;
    type Row = EigenRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        Self::from_raw(cx, cx.raw.eigen.as_ref(), "eigen", Self::eigen_default())
    }

    fn run(&self, p: &Params) -> Output<EigenRow> {
        let result =
            WORKSPACE.with(|ws| point_stability_with(p, &self.options(), &mut ws.borrow_mut()));
        match result {
            Ok(r) => {
                let root = |k: usize| r.roots.get(k).copied();
                Output::single(
                    p,
                    EigenRow {
                        re1: root(0).map(|z| z.re),
                        im1: root(0).map(|z| z.im),
                        re2: root(1).map(|z| z.re),
                        im2: root(1).map(|z| z.im),
                        n_unstable: Some(r.n_unstable as u32),
                        stable: Some(r.n_unstable == 0),
                        nodes: Some(r.nodes as u32),
                        residual: Some(r.residual),
                    },
                )
            }
            Err(e) => Output::failed(p, e.class(), e.to_string()),
        }
    }

    fn cost_per_job(&self) -> String {
        format!("1 spectral eigenvalue solve ({})", self.describe_nodes())
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::eigen::figure);

    fn describe(&self) -> Vec<(String, String)> {
        self.describe_as("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::linearization::Linearization;

    /// A strongly unstable equilibrium with a long delay (a random point of the sweep box):
    /// its rightmost root, real and near 45.8, lies outside the disc `|s| t1 ≤ 200` that the
    /// model's default `max_nodes` resolves.
    fn strongly_unstable() -> Params {
        Params {
            kc1: 4.103432880909305,
            t1: 4.993767748137307,
            vb: 0.2135385601884902,
            n0: 2.65880620488437,
            xi: 0.05823333168278308,
            sigma0: 17.74560598694587,
            sigma1: 24.29370018107366,
            sigma2: 0.06946796683060141,
            mu_s: 0.35664537603480895,
            mu_k: 0.10226382828242746,
            vs: 0.19471301870682706,
        }
    }

    /// The rightmost real zero of `det(s I − A0)`, the characteristic function without its
    /// delayed term, by Newton on the cubic from far right (the route independent of the
    /// spectral method; at Re s t1 ≈ 229 the delayed term is `e^{−229}` smaller).
    fn rightmost_real_root_without_delay(p: &Params) -> f64 {
        let dde = Linearization::new(p).unwrap().linear_dde();
        let a = dde.a0();
        let m = |i, j| a.get(i, j);
        // s³ − tr s² + (sum of principal 2 × 2 minors) s − det
        let tr = m(0, 0) + m(1, 1) + m(2, 2);
        let minors = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0) + m(0, 0) * m(2, 2)
            - m(0, 2) * m(2, 0)
            + m(1, 1) * m(2, 2)
            - m(1, 2) * m(2, 1);
        let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
            - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
            + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
        let mut s = 1e4;
        for _ in 0..200 {
            let f = ((s - tr) * s + minors) * s - det;
            let df = (3.0 * s - 2.0 * tr) * s + minors;
            s -= f / df;
        }
        s
    }

    #[test]
    fn the_eigen_default_resolves_a_large_unstable_root_with_a_long_delay() {
        let p = strongly_unstable();
        let out = Settings::eigen_default().run(&p);
        assert!(out.is_ok(), "{:?}", out.rows);
        let row = &out.rows[0].cells;
        let re1 = row.re1.unwrap();
        let expected = rightmost_real_root_without_delay(&p);
        assert!(expected > 45.0, "{expected}");
        assert!(
            (re1 - expected).abs() <= 1e-9 * expected,
            "{re1} against {expected}"
        );
        assert_eq!(row.im1, Some(0.0));
        // the second root is a root of the DDE proper (its delayed term matters): its residual
        let dde = Linearization::new(&p).unwrap().linear_dde();
        let s2 = dde::Complex64::new(row.re2.unwrap(), row.im2.unwrap());
        let r2 = dde.characteristic_determinant(s2).norm() / dde.determinant_scale(s2);
        assert!(r2 < 1e-10, "residual {r2} at {s2}");
        assert!(row.re2.unwrap() > 0.0 && row.re2.unwrap() < re1);
        assert_eq!(row.n_unstable, Some(2));
        assert!(row.nodes.unwrap() > 229, "{:?}", row.nodes);
    }

    #[test]
    fn an_unresolved_root_fails_with_the_nodes_it_needs() {
        let s = Settings {
            max_nodes: 200,
            ..Settings::eigen_default()
        };
        let out = s.run(&strongly_unstable());
        let head = &out.rows[0].head;
        assert_eq!(head.status, "no_convergence");
        assert!(head.message.contains("asks N ≥ 229"), "{}", head.message);
        assert_eq!(
            head.message.matches("no convergence").count(),
            1,
            "{}",
            head.message
        );
    }
}
