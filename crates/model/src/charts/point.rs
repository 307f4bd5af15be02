//! The rightmost characteristic roots of the sliding equilibrium at one parameter point.

use super::*;
use dde::Status;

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
    point_stability_with(p, opts, &mut ChartWorkspace::new())
}

/// [`point_stability`] with reusable scratch (only the returned root list allocates).
pub fn point_stability_with(
    p: &Params,
    opts: &SpectralOptions,
    ws: &mut ChartWorkspace,
) -> Result<PointStability, ChartError> {
    let dde = Linearization::new(p)?.linear_dde();
    rightmost_roots_with(&dde, &opts.to_stability(), &mut ws.ws, &mut ws.sp)?;
    let sp = &ws.sp;
    match &sp.status {
        Status::Ok => {}
        // (the error's own text says "no convergence")
        Status::NoConvergence { what } => return Err(ChartError::NoConvergence(what.clone())),
        other => return Err(ChartError::NoConvergence(other.to_string())),
    }
    Ok(PointStability {
        roots: sp.roots.iter().map(|r| r.value).collect(),
        n_unstable: sp.n_unstable,
        nodes: sp.nodes,
        residual: sp.residual,
        spurious: sp.spurious,
    })
}
