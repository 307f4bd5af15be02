//! The collocation equations of a periodic solution and their exact Jacobian.
//!
//! Unknowns `y = (u, T, p)`: the profile `u` (node values, see [`crate::mesh`]), the period
//! `T` and the parameter `p`. Equations, in this row order:
//!
//! ```text
//! collocation  (L m d rows):  u'(c) − T f(u(c), u((c − τ_1(p)/T) mod 1), …, p) = 0
//!                             at the m Gauss points c of every interval;
//! periodicity  (d rows):      u(1) − u(0) = 0.
//! ```
//!
//! The delayed values come from the same periodic polynomial, wrapped into `[0, 1)` (a delay
//! may exceed the period: the wrap count is kept, which the Floquet operator needs). With
//! `s_k = c − τ_k/T`, `∂u(s_k)/∂T = u'(s_k) τ_k/T²` and `∂u(s_k)/∂p = −u'(s_k) τ_k'(p)/T`.

use crate::mesh::Mesh;
use crate::problem::Problem;

/// One Jacobian entry; `wrap ≤ 0` is the period of the delayed point (`0` for everything that
/// is not a delayed-state entry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Entry {
    pub row: u32,
    pub col: u32,
    pub val: f64,
    pub wrap: i32,
}

/// Sizes and positions of the unknowns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub d: usize,
    pub n_profile: usize,
}

impl Layout {
    pub fn new(mesh: &Mesh, d: usize) -> Self {
        Self {
            d,
            n_profile: mesh.nodes() * d,
        }
    }
    /// Column of `T`.
    pub fn col_t(&self) -> usize {
        self.n_profile
    }
    /// Column of `p`.
    pub fn col_p(&self) -> usize {
        self.n_profile + 1
    }
    /// Unknowns `n_profile + 2`.
    pub fn n(&self) -> usize {
        self.n_profile + 2
    }
}

/// Scratch memory of [`assemble`].
pub(crate) struct Scratch {
    x: Vec<f64>,
    xd: Vec<f64>,
    dxd: Vec<f64>,
    f: Vec<f64>,
    jx: Vec<f64>,
    jd: Vec<f64>,
    jp: Vec<f64>,
    tau: Vec<f64>,
    dtau: Vec<f64>,
    /// (interval, wrap, ℓ, ℓ') of each delayed point
    delayed: Vec<(usize, i32, Vec<f64>, Vec<f64>)>,
}

impl Scratch {
    pub fn new(d: usize, k: usize, m: usize) -> Self {
        Self {
            x: vec![0.0; d],
            xd: vec![0.0; d * k],
            dxd: vec![0.0; d * k],
            f: vec![0.0; d],
            jx: vec![0.0; d * d],
            jd: vec![0.0; d * d * k],
            jp: vec![0.0; d],
            tau: vec![0.0; k],
            dtau: vec![0.0; k],
            delayed: (0..k)
                .map(|_| (0, 0, vec![0.0; m + 1], vec![0.0; m + 1]))
                .collect(),
        }
    }
}

/// Why the equations could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AssembleError {
    /// The right-hand side or a delay was not finite, or a delay was ≤ 0.
    NotFinite,
    /// The period is not finite and positive.
    BadPeriod,
}

/// `s` as `sm + w` with `sm ∈ [0, 1)` and `w` whole: the point in the period and its wrap.
#[inline]
pub(crate) fn wrap(s: f64) -> (f64, f64) {
    let mut w = s.floor();
    let mut sm = s - w;
    if sm >= 1.0 {
        sm -= 1.0;
        w += 1.0;
    }
    (sm, w)
}

/// Residual rows (collocation, periodicity) into `res` (length `n_profile`) and, when `jac` is
/// given, the Jacobian entries (with respect to `u`, `T`, `p`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble<P: Problem + ?Sized>(
    prob: &P,
    mesh: &Mesh,
    u: &[f64],
    period: f64,
    p: f64,
    res: &mut [f64],
    mut jac: Option<&mut Vec<Entry>>,
    sc: &mut Scratch,
) -> Result<(), AssembleError> {
    if !(period.is_finite() && period > 0.0) {
        return Err(AssembleError::BadPeriod);
    }
    let d = prob.dim();
    let k = prob.n_delays();
    let m = mesh.degree();
    let nl = mesh.intervals();
    let lay = Layout::new(mesh, d);
    prob.delays(p, &mut sc.tau, &mut sc.dtau);
    if sc.tau.iter().any(|t| !(t.is_finite() && *t > 0.0)) || sc.dtau.iter().any(|v| !v.is_finite())
    {
        return Err(AssembleError::NotFinite);
    }
    if let Some(j) = jac.as_deref_mut() {
        j.clear();
    }
    let b = &mesh.basis;
    for i in 0..nl {
        let h = mesh.h(i);
        let t0 = mesh.points()[i];
        for q in 0..m {
            let c = t0 + h * b.gauss[q];
            let lq = &b.l_gauss[q * (m + 1)..(q + 1) * (m + 1)];
            let dlq = &b.dl_gauss[q * (m + 1)..(q + 1) * (m + 1)];
            // current state and derivative
            sc.x.fill(0.0);
            let row0 = (i * m + q) * d;
            res[row0..row0 + d].fill(0.0);
            for j in 0..=m {
                let g = i * m + j;
                for cc in 0..d {
                    sc.x[cc] += lq[j] * u[g * d + cc];
                    res[row0 + cc] += dlq[j] / h * u[g * d + cc];
                }
            }
            // delayed states
            for kk in 0..k {
                let (sm, w) = wrap(c - sc.tau[kk] / period);
                let (id, th) = mesh.locate(sm);
                let hd = mesh.h(id);
                let entry = &mut sc.delayed[kk];
                b.eval(th, &mut entry.2, &mut entry.3);
                entry.0 = id;
                entry.1 = w as i32;
                for cc in 0..d {
                    let (mut v, mut dv) = (0.0, 0.0);
                    for j in 0..=m {
                        let ug = u[(id * m + j) * d + cc];
                        v += entry.2[j] * ug;
                        dv += entry.3[j] / hd * ug;
                    }
                    sc.xd[kk * d + cc] = v;
                    sc.dxd[kk * d + cc] = dv;
                }
            }
            if jac.is_some() {
                prob.derivatives(
                    &sc.x, &sc.xd, p, &mut sc.f, &mut sc.jx, &mut sc.jd, &mut sc.jp,
                );
            } else {
                prob.rhs(&sc.x, &sc.xd, p, &mut sc.f);
            }
            for cc in 0..d {
                if !sc.f[cc].is_finite() {
                    return Err(AssembleError::NotFinite);
                }
                res[row0 + cc] -= period * sc.f[cc];
            }
            let Some(jac) = jac.as_deref_mut() else {
                continue;
            };
            for r in 0..d {
                let row = (row0 + r) as u32;
                // own interval
                for j in 0..=m {
                    let g = i * m + j;
                    for a in 0..d {
                        let mut v = -period * sc.jx[r * d + a] * lq[j];
                        if a == r {
                            v += dlq[j] / h;
                        }
                        jac.push(Entry {
                            row,
                            col: (g * d + a) as u32,
                            val: v,
                            wrap: 0,
                        });
                    }
                }
                // delayed intervals
                let mut dt = -sc.f[r];
                let mut dp = -period * sc.jp[r];
                for kk in 0..k {
                    let (id, w, ref ld, _) = sc.delayed[kk];
                    let blk = &sc.jd[kk * d * d + r * d..kk * d * d + (r + 1) * d];
                    let bdx: f64 = blk
                        .iter()
                        .zip(&sc.dxd[kk * d..(kk + 1) * d])
                        .map(|(b, v)| b * v)
                        .sum();
                    dt -= bdx * sc.tau[kk] / period;
                    dp += bdx * sc.dtau[kk];
                    for (a, ba) in blk.iter().enumerate() {
                        if *ba == 0.0 {
                            continue;
                        }
                        for (j, lj) in ld.iter().enumerate() {
                            jac.push(Entry {
                                row,
                                col: ((id * m + j) * d + a) as u32,
                                val: -period * ba * lj,
                                wrap: w,
                            });
                        }
                    }
                }
                jac.push(Entry {
                    row,
                    col: lay.col_t() as u32,
                    val: dt,
                    wrap: 0,
                });
                jac.push(Entry {
                    row,
                    col: lay.col_p() as u32,
                    val: dp,
                    wrap: 0,
                });
            }
        }
    }
    // periodicity u(1) − u(0)
    let last = mesh.nodes() - 1;
    let row0 = nl * m * d;
    for c in 0..d {
        res[row0 + c] = u[last * d + c] - u[c];
        if let Some(jac) = jac.as_deref_mut() {
            jac.push(Entry {
                row: (row0 + c) as u32,
                col: (last * d + c) as u32,
                val: 1.0,
                wrap: 0,
            });
            jac.push(Entry {
                row: (row0 + c) as u32,
                col: c as u32,
                val: -1.0,
                wrap: 0,
            });
        }
    }
    Ok(())
}

/// The phase-condition row `Ψ(u) = ∫_0^1 ⟨u(s), ũ'(s)⟩ ds` against a reference profile `ũ` (on
/// the same mesh): `Ψ` is linear, `Ψ(u) = Σ_g ⟨row_g, u_g⟩`; Gauss quadrature with `m` points
/// is exact for the degree-`2m − 1` integrand.
pub(crate) fn phase_row(mesh: &Mesh, d: usize, reference: &[f64]) -> Vec<f64> {
    let m = mesh.degree();
    let b = &mesh.basis;
    let mut row = vec![0.0; mesh.nodes() * d];
    let mut dref = vec![0.0; d];
    for i in 0..mesh.intervals() {
        let h = mesh.h(i);
        for q in 0..m {
            let lq = &b.l_gauss[q * (m + 1)..(q + 1) * (m + 1)];
            let dlq = &b.dl_gauss[q * (m + 1)..(q + 1) * (m + 1)];
            dref.fill(0.0);
            for j in 0..=m {
                for c in 0..d {
                    dref[c] += dlq[j] / h * reference[(i * m + j) * d + c];
                }
            }
            let w = b.weights[q] * h;
            for j in 0..=m {
                for c in 0..d {
                    row[(i * m + j) * d + c] += w * lq[j] * dref[c];
                }
            }
        }
    }
    row
}
