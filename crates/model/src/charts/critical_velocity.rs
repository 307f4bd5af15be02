//! The critical belt velocities (Fig. 3): crossings of the imaginary axis in vb.

use super::*;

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

impl CriticalVelocityOptions {
    /// Check the search options (the spectral options are checked by the spectral method):
    /// the first violation as [`ChartError::InvalidOption`].
    pub fn validate(&self) -> Result<(), ChartError> {
        let vb = crate::Param::Vb.range();
        check_range(
            "vb_min",
            self.vb_min,
            vb.contains(self.vb_min),
            vb.describe(),
        )?;
        check_range(
            "vb_max",
            self.vb_max,
            self.vb_max > self.vb_min && vb.contains(self.vb_max),
            "> vb_min and in [1e-12, 1e12]",
        )?;
        check_range("points", self.points as f64, self.points >= 2, ">= 2")?;
        check_range("tol", self.tol, self.tol > 0.0, "finite and > 0")
    }
}

/// The vb in `[vb_min, vb_max]` at which the rightmost real part crosses zero, as far as the
/// bracket grid resolves them, for the other parameters of `p` (its vb is ignored), sorted
/// by vb.
///
/// The bracket grid is geometric in vb (`points` points), so small critical velocities such
/// as the lower `(vbo)_l ≈ 0.004` at kc1 = 0 are resolved as well as the upper one. A cell
/// whose number of unstable roots changes by more than one crossing explains is subdivided;
/// two crossings in one cell that leave that number unchanged are missed. Each bracket is
/// refined by Newton on `Δ(iω; vb) = 0` in `(ω, vb)` to `opts.tol`
/// ([`stability::rightmost_crossings`]).
pub fn critical_velocities(
    p: &Params,
    opts: &CriticalVelocityOptions,
) -> Result<Vec<CriticalVelocity>, ChartError> {
    opts.validate()?;
    Params {
        vb: opts.vb_min,
        ..*p
    }
    .validate()?;
    let ratio = (opts.vb_max / opts.vb_min).ln();
    let mut grid: Vec<f64> = (0..opts.points)
        .map(|i| opts.vb_min * (ratio * i as f64 / (opts.points - 1) as f64).exp())
        .collect();
    if let Some(last) = grid.last_mut() {
        *last = opts.vb_max;
    }
    let family = |vb: f64| {
        Linearization::new(&Params { vb, ..*p })
            .ok()
            .map(|l| l.linear_dde())
    };
    let copts = CrossingOptions {
        tol: opts.tol,
        spectral: Options {
            roots: opts.spectral.roots.max(2),
            ..opts.spectral.to_stability()
        },
        ..CrossingOptions::default()
    };
    let found = rightmost_crossings(&family, &grid, &copts)?;
    Ok(found
        .into_iter()
        .map(|c| CriticalVelocity {
            vb_crit: c.p,
            omega: c.omega,
            crossing: match c.direction {
                Direction::Destabilising => Crossing::Destabilising,
                Direction::Stabilising => Crossing::Stabilising,
            },
        })
        .collect())
}
