//! Stability charts of the LuGre oscillator — CONTRACT SKELETON (filled by the stability issue).
//!
//! The types and signatures below are the interface the sweep runner codes against; the
//! stability issue implements the bodies with the spectral method of `crates/stability`.

use crate::{ParamError, Params};
use num_complex::Complex64;

/// Why a chart computation failed (becomes a row status + message in a sweep).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChartError {
    /// A parameter was out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// An option was out of range.
    #[error("option `{name}` = {value} is out of range: must be {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Allowed range in words.
        allowed: &'static str,
    },
    /// The spectral method or a Newton refinement did not reach the requested accuracy.
    #[error("no convergence: {0}")]
    NoConvergence(String),
    /// Not implemented yet (skeleton).
    #[error("not implemented yet: {0}")]
    NotImplemented(&'static str),
}

/// Options of the spectral eigenvalue computation.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectralOptions {
    /// Fixed number of Chebyshev nodes N; `None` chooses N from `tol`.
    pub nodes: Option<usize>,
    /// Requested accuracy of the rightmost roots (absolute), default 1e-10.
    pub tol: f64,
    /// Largest N tried when choosing N adaptively, default 200.
    pub max_nodes: usize,
}

impl Default for SpectralOptions {
    fn default() -> Self {
        Self {
            nodes: None,
            tol: 1e-10,
            max_nodes: 200,
        }
    }
}

/// Rightmost characteristic roots of the sliding equilibrium at one parameter point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointStability {
    /// Rightmost roots, one per conjugate pair (im ≥ 0), real part descending.
    pub roots: Vec<Complex64>,
    /// Number of roots with positive real part (conjugates counted twice).
    pub n_unstable: usize,
    /// Chebyshev nodes N used.
    pub nodes: usize,
    /// Largest relative residual |det Δ(s)| / scale over the reported roots.
    pub residual: f64,
    /// Discretisation eigenvalues dropped as spurious.
    pub spurious: usize,
}

/// Rightmost roots at `p`.
pub fn point_stability(p: &Params, opts: &SpectralOptions) -> Result<PointStability, ChartError> {
    p.validate()?;
    let _ = opts;
    Err(ChartError::NotImplemented("point_stability"))
}

/// Options for sampling the Hopf curves in the (t1, kc1) plane.
#[derive(Clone, Debug, PartialEq)]
pub struct HopfCurveOptions {
    /// Largest delay t1 on the curves.
    pub t1_max: f64,
    /// Largest gain kc1 kept (points above are dropped).
    pub kc1_max: f64,
    /// Number of frequency samples per curve.
    pub samples: usize,
    /// Spectral options for the on-boundary check.
    pub spectral: SpectralOptions,
}

impl Default for HopfCurveOptions {
    fn default() -> Self {
        Self {
            t1_max: 3.0,
            kc1_max: 20.0,
            samples: 200,
            spectral: SpectralOptions::default(),
        }
    }
}

/// One sample of a Hopf curve (eq. 15).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfCurvePoint {
    /// Branch n = 0, 1, … of the delay.
    pub branch: u32,
    /// Frequency ω of the imaginary root.
    pub omega: f64,
    /// Gain on the curve.
    pub kc1: f64,
    /// Delay on the curve.
    pub t1: f64,
    /// True when every other root lies in the open left half-plane (the point is on the
    /// true stability boundary).
    pub on_boundary: bool,
}

/// The Hopf curves at fixed (vb, n0, …) of `p`, every branch up to `opts.t1_max`.
pub fn hopf_curves(p: &Params, opts: &HopfCurveOptions) -> Result<Vec<HopfCurvePoint>, ChartError> {
    p.validate()?;
    let _ = opts;
    Err(ChartError::NotImplemented("hopf_curves"))
}

/// Options of the critical-belt-velocity search.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalVelocityOptions {
    /// Lower end of the vb range (> 0).
    pub vb_min: f64,
    /// Upper end of the vb range.
    pub vb_max: f64,
    /// Grid points used to bracket crossings.
    pub points: usize,
    /// Tolerance of the refined vb (default 1e-10).
    pub tol: f64,
    /// Spectral options.
    pub spectral: SpectralOptions,
}

impl Default for CriticalVelocityOptions {
    fn default() -> Self {
        Self {
            vb_min: 1e-3,
            vb_max: 1.0,
            points: 200,
            tol: 1e-10,
            spectral: SpectralOptions::default(),
        }
    }
}

/// Direction of a stability change as vb increases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// A root pair crosses into the right half-plane as vb increases.
    Destabilising,
    /// A root pair crosses into the left half-plane as vb increases.
    Stabilising,
}

impl Crossing {
    /// `"destabilising"` or `"stabilising"` (the `crossing` column).
    pub fn as_str(self) -> &'static str {
        match self {
            Crossing::Destabilising => "destabilising",
            Crossing::Stabilising => "stabilising",
        }
    }
}

/// A critical belt velocity: Hopf point of the sliding equilibrium in vb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CriticalVelocity {
    /// The critical belt velocity.
    pub vb_crit: f64,
    /// Frequency of the crossing root pair.
    pub omega: f64,
    /// Direction of the crossing as vb increases.
    pub crossing: Crossing,
}

/// Every vb in `[vb_min, vb_max]` at which the rightmost real part crosses zero, for the
/// other parameters of `p` (its vb is ignored), sorted by vb.
pub fn critical_velocities(
    p: &Params,
    opts: &CriticalVelocityOptions,
) -> Result<Vec<CriticalVelocity>, ChartError> {
    let _ = opts;
    let _ = p;
    Err(ChartError::NotImplemented("critical_velocities"))
}
