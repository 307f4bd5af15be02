//! The piecewise-polynomial representation of a periodic profile on `[0, 1]` (time scaled by
//! the period): a mesh `0 = t_0 < … < t_L = 1`, on each interval a polynomial of degree `m`
//! given by its values at `m + 1` equidistant nodes (Lagrange basis), continuous across mesh
//! points, and the `m` Gauss–Legendre points of each interval where the DDE is collocated
//! (as DDE-BIFTOOL's `psol` and knut do; Engelborghs, Luzyanina, in 't Hout & Roose 2000).
//!
//! Node `g = i·m + j` (`j = 0..=m`) is `t_i + j h_i / m`; there are `L m + 1` nodes, the last
//! one at `s = 1` (equal to node 0 through the periodicity condition). A profile is stored
//! node-major: `u[g·d + c]` is component `c` at node `g`.

/// Polynomial data of degree `m` on the reference interval `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Basis {
    pub m: usize,
    /// Equidistant nodes `j/m`.
    pub nodes: Vec<f64>,
    /// Gauss–Legendre points on `[0, 1]`.
    pub gauss: Vec<f64>,
    /// Gauss–Legendre weights on `[0, 1]` (sum 1).
    pub weights: Vec<f64>,
    /// `ℓ_j(c_q)` at `[q·(m+1) + j]`.
    pub l_gauss: Vec<f64>,
    /// `ℓ_j'(c_q)` at `[q·(m+1) + j]`.
    pub dl_gauss: Vec<f64>,
    /// Barycentric weights of the nodes.
    bary: Vec<f64>,
}

impl Basis {
    pub fn new(m: usize) -> Self {
        let nodes: Vec<f64> = (0..=m).map(|j| j as f64 / m as f64).collect();
        let bary: Vec<f64> = (0..=m)
            .map(|j| {
                1.0 / (0..=m)
                    .filter(|&k| k != j)
                    .map(|k| nodes[j] - nodes[k])
                    .product::<f64>()
            })
            .collect();
        let (gauss, weights) = gauss_legendre(m);
        let mut b = Self {
            m,
            nodes,
            gauss,
            weights,
            l_gauss: Vec::new(),
            dl_gauss: Vec::new(),
            bary,
        };
        let mut l = vec![0.0; m + 1];
        let mut dl = vec![0.0; m + 1];
        for q in 0..m {
            b.eval(b.gauss[q], &mut l, &mut dl);
            b.l_gauss.extend_from_slice(&l);
            b.dl_gauss.extend_from_slice(&dl);
        }
        b
    }

    /// `ℓ_j(θ)` and `ℓ_j'(θ)` for every `j` (product form; exact at the nodes too).
    pub fn eval(&self, theta: f64, l: &mut [f64], dl: &mut [f64]) {
        let n = self.m + 1;
        for j in 0..n {
            let mut val = self.bary[j];
            let mut der = 0.0;
            // ℓ_j = w_j Π_{k≠j}(θ − θ_k); derivative by the product rule, accumulated
            for k in 0..n {
                if k == j {
                    continue;
                }
                let f = theta - self.nodes[k];
                der = der * f + val;
                val *= f;
            }
            l[j] = val;
            dl[j] = der;
        }
    }

    /// `ℓ_j(θ)` for every `j` over any scalar (for derivatives with respect to `θ`).
    pub fn eval_generic<T: normal_form::Scalar>(&self, theta: T, l: &mut [T]) {
        let n = self.m + 1;
        for (j, lj) in l.iter_mut().enumerate().take(n) {
            let mut val = T::cst(self.bary[j]);
            for k in 0..n {
                if k != j {
                    val = val * (theta - self.nodes[k]);
                }
            }
            *lj = val;
        }
    }

    /// `ℓ_j(θ)`, `ℓ_j'(θ)`, `ℓ_j''(θ)` for every `j`.
    pub fn eval2(&self, theta: f64, l: &mut [f64], dl: &mut [f64], d2l: &mut [f64]) {
        let n = self.m + 1;
        for j in 0..n {
            let (mut v, mut d1, mut d2) = (self.bary[j], 0.0, 0.0);
            for k in 0..n {
                if k == j {
                    continue;
                }
                let f = theta - self.nodes[k];
                d2 = d2 * f + 2.0 * d1;
                d1 = d1 * f + v;
                v *= f;
            }
            l[j] = v;
            dl[j] = d1;
            d2l[j] = d2;
        }
    }
}

/// Gauss–Legendre points and weights of order `m` on `[0, 1]` (Newton on `P_m`).
pub(crate) fn gauss_legendre(m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = Vec::with_capacity(m);
    let mut w = Vec::with_capacity(m);
    for i in 0..m {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=m {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pm = if m == 0 { 1.0 } else { p1 };
            let pm1 = if m <= 1 { 1.0 } else { p0 };
            dp = m as f64 * (z * pm - pm1) / (z * z - 1.0);
            let dz = pm / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x.push(0.5 * (1.0 - z));
        w.push(1.0 / ((1.0 - z * z) * dp * dp));
    }
    let mut pairs: Vec<(f64, f64)> = x.into_iter().zip(w).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs.into_iter().unzip()
}

/// A mesh of `[0, 1]` with piecewise polynomials of degree `m`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    t: Vec<f64>,
    pub(crate) basis: Basis,
}

impl Mesh {
    /// `intervals` equal intervals, degree `degree` (both ≥ 1; checked by the callers that
    /// take options).
    pub fn uniform(intervals: usize, degree: usize) -> Self {
        let t = (0..=intervals)
            .map(|i| i as f64 / intervals as f64)
            .collect();
        Self {
            t,
            basis: Basis::new(degree),
        }
    }

    /// The equidistribution monitor of a profile: per interval, `h_i ρ_i` with
    /// `ρ_i = θ_i^{1/(m+1)}`, `θ_i` an estimate of the largest scaled `(m+1)`-th derivative
    /// (differences of the piecewise-constant `m`-th derivatives of neighbouring intervals,
    /// each component divided by its range, so thin layers of small components count), with a
    /// floor of 1 % of the mean so smooth stretches keep some intervals.
    fn monitor(&self, u: &[f64], d: usize) -> Vec<f64> {
        let theta = self.monitor_raw(u, d);
        let mean = theta
            .iter()
            .enumerate()
            .map(|(i, r)| r * self.h(i))
            .sum::<f64>();
        let floor = 0.01 * mean.max(1e-300);
        theta.iter().map(|r| r.max(floor)).collect()
    }

    /// `ρ_i` of [`Mesh::monitor`] without the floor.
    fn monitor_raw(&self, u: &[f64], d: usize) -> Vec<f64> {
        let m = self.basis.m;
        let l = self.intervals();
        let fact: f64 = (1..=m).map(|k| k as f64).product();
        let n = self.nodes();
        let mut scale = vec![0.0; d];
        for (c, sc) in scale.iter_mut().enumerate() {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for g in 0..n {
                lo = lo.min(u[g * d + c]);
                hi = hi.max(u[g * d + c]);
            }
            *sc = hi - lo;
        }
        let smax = scale.iter().fold(0.0f64, |a, b| a.max(*b)).max(1e-300);
        // m-th derivative per interval and component
        let mut dm = vec![0.0; l * d];
        for i in 0..l {
            let hm = self.h(i).powi(m as i32);
            for c in 0..d {
                let s: f64 = (0..=m)
                    .map(|j| self.basis.bary[j] * u[(i * m + j) * d + c])
                    .sum();
                dm[i * d + c] = fact * s / hm / scale[c].max(1e-6 * smax);
            }
        }
        let mut theta = vec![0.0; l];
        for i in 0..l {
            let ip = (i + 1) % l;
            let im = (i + l - 1) % l;
            let mut t: f64 = 0.0;
            for c in 0..d {
                let e1 = (dm[i * d + c] - dm[im * d + c]).abs() / (0.5 * (self.h(i) + self.h(im)));
                let e2 = (dm[ip * d + c] - dm[i * d + c]).abs() / (0.5 * (self.h(i) + self.h(ip)));
                t = t.max(0.5 * (e1 + e2));
            }
            theta[i] = t.powf(1.0 / (m as f64 + 1.0));
        }
        theta
    }

    /// An estimate of the largest relative interpolation error of the profile `u`: over the
    /// intervals, `W (h_i ρ_i)^(m+1) / (m+1)!` — the interpolation error
    /// `h^(m+1) |u^(m+1)| |ω(θ)| / (m+1)!` of degree `m` on equidistant nodes, with
    /// `W = max |ω(θ)|`, `ω(θ) = Π_j (θ − j/m)` on `[0, 1]`, and the monitor's estimate of the
    /// `(m+1)`-th derivative, each component scaled by its range. It falls like `L^-(m+1)`
    /// on a fixed profile.
    pub fn error_estimate(&self, u: &[f64], d: usize) -> f64 {
        let m = self.basis.m;
        let fact: f64 = (1..=m + 1).map(|k| k as f64).product();
        let w = (0..=1000)
            .map(|k| {
                let th = k as f64 / 1000.0;
                self.basis
                    .nodes
                    .iter()
                    .map(|x| th - x)
                    .product::<f64>()
                    .abs()
            })
            .fold(0.0, f64::max);
        self.monitor_raw(u, d)
            .iter()
            .enumerate()
            .map(|(i, r)| w * (r * self.h(i)).powi(m as i32 + 1) / fact)
            .fold(0.0, f64::max)
    }

    /// Ratio of the largest to the mean local error indicator `h_i ρ_i` (1 = equidistributed).
    pub fn equidistribution_ratio(&self, u: &[f64], d: usize) -> f64 {
        let rho = self.monitor(u, d);
        let e: Vec<f64> = rho.iter().enumerate().map(|(i, r)| r * self.h(i)).collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        e.iter().fold(0.0f64, |a, b| a.max(*b)) / mean.max(1e-300)
    }

    /// A mesh with the same number of intervals that equidistributes the monitor of `u`,
    /// with neighbouring interval lengths within a factor `max_ratio` (≥ 1.1).
    pub fn adapted(&self, u: &[f64], d: usize, max_ratio: f64) -> Mesh {
        self.adapted_to(u, d, max_ratio, self.intervals())
    }

    /// [`Mesh::adapted`] onto `intervals` intervals (≥ 2) instead of this mesh's number.
    pub fn adapted_to(&self, u: &[f64], d: usize, max_ratio: f64, intervals: usize) -> Mesh {
        let l = self.intervals();
        let n_new = intervals.max(2);
        let mut rho = self.monitor(u, d);
        // bound the ratio of neighbouring densities (periodic sweeps)
        let r = max_ratio.max(1.1);
        for _ in 0..l {
            let mut changed = false;
            for i in 0..l {
                let nb = rho[(i + 1) % l].max(rho[(i + l - 1) % l]) / r;
                if rho[i] < nb {
                    rho[i] = nb;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let mut cum = vec![0.0; l + 1];
        for i in 0..l {
            cum[i + 1] = cum[i] + rho[i] * self.h(i);
        }
        let total = cum[l];
        let mut t = Vec::with_capacity(n_new + 1);
        t.push(0.0);
        let mut i = 0;
        for k in 1..n_new {
            let target = total * k as f64 / n_new as f64;
            while i < l - 1 && cum[i + 1] < target {
                i += 1;
            }
            let frac = (target - cum[i]) / (cum[i + 1] - cum[i]).max(1e-300);
            t.push(self.t[i] + frac.clamp(0.0, 1.0) * self.h(i));
        }
        t.push(1.0);
        Mesh {
            t,
            basis: self.basis.clone(),
        }
    }

    /// The profile `u` (on this mesh) at the nodes of `other`.
    pub fn interpolate_onto(&self, u: &[f64], d: usize, other: &Mesh) -> Vec<f64> {
        let mut out = vec![0.0; other.nodes() * d];
        for g in 0..other.nodes() {
            let s = other.node_time(g);
            self.eval(u, d, s, &mut out[g * d..(g + 1) * d]);
        }
        out
    }

    /// The mesh points `t_0 = 0, …, t_L = 1`.
    pub fn points(&self) -> &[f64] {
        &self.t
    }

    /// Number of intervals `L`.
    pub fn intervals(&self) -> usize {
        self.t.len() - 1
    }

    /// The degree `m`.
    pub fn degree(&self) -> usize {
        self.basis.m
    }

    /// Number of nodes `L m + 1`.
    pub fn nodes(&self) -> usize {
        self.intervals() * self.basis.m + 1
    }

    /// The time of node `g`.
    pub fn node_time(&self, g: usize) -> f64 {
        let m = self.basis.m;
        let i = (g / m).min(self.intervals() - 1);
        let j = g - i * m;
        self.t[i] + (self.t[i + 1] - self.t[i]) * j as f64 / m as f64
    }

    /// Length of interval `i`.
    #[inline]
    pub(crate) fn h(&self, i: usize) -> f64 {
        self.t[i + 1] - self.t[i]
    }

    /// The interval containing `s ∈ [0, 1]` and the local coordinate `θ ∈ [0, 1]`.
    #[inline]
    pub(crate) fn locate(&self, s: f64) -> (usize, f64) {
        let l = self.intervals();
        let i = self.t.partition_point(|&ti| ti <= s).clamp(1, l) - 1;
        (i, ((s - self.t[i]) / self.h(i)).clamp(0.0, 1.0))
    }

    /// Evaluate the profile `u` (dimension `d`) at `s ∈ [0, 1]`.
    pub fn eval(&self, u: &[f64], d: usize, s: f64, out: &mut [f64]) {
        let m = self.basis.m;
        let (i, th) = self.locate(s);
        let mut l = vec![0.0; m + 1];
        let mut dl = vec![0.0; m + 1];
        self.basis.eval(th, &mut l, &mut dl);
        out[..d].fill(0.0);
        for (j, lj) in l.iter().enumerate() {
            let g = i * m + j;
            for c in 0..d {
                out[c] += lj * u[g * d + c];
            }
        }
    }

    /// `ds`-derivative of the profile at `s`.
    pub fn eval_derivative(&self, u: &[f64], d: usize, s: f64, out: &mut [f64]) {
        let m = self.basis.m;
        let (i, th) = self.locate(s);
        let mut l = vec![0.0; m + 1];
        let mut dl = vec![0.0; m + 1];
        self.basis.eval(th, &mut l, &mut dl);
        let h = self.h(i);
        out[..d].fill(0.0);
        for (j, dlj) in dl.iter().enumerate() {
            let g = i * m + j;
            for c in 0..d {
                out[c] += dlj / h * u[g * d + c];
            }
        }
    }

    /// Minimum and maximum of component `c` of the profile over `[0, 1]`: the extreme nodes,
    /// refined by Newton on the polynomial's derivative in the intervals next to them.
    pub fn extrema(&self, u: &[f64], d: usize, c: usize) -> (f64, f64) {
        let n = self.nodes();
        let (mut gmin, mut gmax) = (0, 0);
        for g in 0..n {
            if u[g * d + c] < u[gmin * d + c] {
                gmin = g;
            }
            if u[g * d + c] > u[gmax * d + c] {
                gmax = g;
            }
        }
        let lo = self.refine_extremum(u, d, c, gmin, -1.0);
        let hi = self.refine_extremum(u, d, c, gmax, 1.0);
        (lo, hi)
    }

    fn refine_extremum(&self, u: &[f64], d: usize, c: usize, g: usize, sign: f64) -> f64 {
        let m = self.basis.m;
        let l = self.intervals();
        let mut best = u[g * d + c];
        let mut cand = Vec::with_capacity(2);
        let i = (g / m).min(l - 1);
        let j = g - i * m;
        cand.push((i, j as f64 / m as f64));
        if j == 0 {
            cand.push(((i + l - 1) % l, 1.0));
        } else if j == m && i + 1 < l {
            cand.push((i + 1, 0.0));
        } else if j == m {
            cand.push((0, 0.0));
        }
        let mut lv = vec![0.0; m + 1];
        let mut dlv = vec![0.0; m + 1];
        let mut d2lv = vec![0.0; m + 1];
        for (iv, th0) in cand {
            let mut th = th0;
            for _ in 0..30 {
                self.basis.eval2(th, &mut lv, &mut dlv, &mut d2lv);
                let (mut d1, mut d2) = (0.0, 0.0);
                for jj in 0..=m {
                    let v = u[(iv * m + jj) * d + c];
                    d1 += dlv[jj] * v;
                    d2 += d2lv[jj] * v;
                }
                if d2 * sign >= 0.0 || d2 == 0.0 {
                    break;
                }
                let step = d1 / d2;
                th = (th - step).clamp(0.0, 1.0);
                if step.abs() < 1e-15 {
                    break;
                }
            }
            self.basis.eval(th, &mut lv, &mut dlv);
            let val: f64 = (0..=m).map(|jj| lv[jj] * u[(iv * m + jj) * d + c]).sum();
            if (val - best) * sign > 0.0 {
                best = val;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_degree_2m_minus_1_exactly() {
        for m in 1..=7 {
            let (x, w) = gauss_legendre(m);
            for k in 0..2 * m {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-14, "m {m} k {k}");
            }
        }
    }

    #[test]
    fn lagrange_basis_reproduces_polynomials_and_derivatives() {
        for m in 1..=6 {
            let b = Basis::new(m);
            let (mut l, mut dl, mut d2l) = (vec![0.0; m + 1], vec![0.0; m + 1], vec![0.0; m + 1]);
            for &th in &[0.0, 0.13, 0.5, 0.77, 1.0] {
                b.eval2(th, &mut l, &mut dl, &mut d2l);
                // p(θ) = θ^m: values at the nodes, derivative m θ^{m−1}
                let p: f64 = (0..=m).map(|j| l[j] * b.nodes[j].powi(m as i32)).sum();
                let dp: f64 = (0..=m).map(|j| dl[j] * b.nodes[j].powi(m as i32)).sum();
                let d2p: f64 = (0..=m).map(|j| d2l[j] * b.nodes[j].powi(m as i32)).sum();
                let mf = m as f64;
                assert!((p - th.powi(m as i32)).abs() < 1e-12);
                assert!((dp - mf * th.powi(m as i32 - 1)).abs() < 1e-11);
                let want2 = if m >= 2 {
                    mf * (mf - 1.0) * th.powi(m as i32 - 2)
                } else {
                    0.0
                };
                assert!(
                    (d2p - want2).abs() < 1e-9,
                    "m {m} th {th}: {d2p} vs {want2}"
                );
            }
        }
    }

    /// The error estimate against the true interpolation error of a smooth periodic profile
    /// with a steep but resolved pulse: both fall like `L^-(m+1)`, the estimate within a
    /// factor 10 of the truth; `adapted_to` gives the asked number of intervals, from 0 to 1.
    #[test]
    fn error_estimate_tracks_the_interpolation_error() {
        let f = |s: f64| {
            (2.0 * std::f64::consts::PI * s).sin() + 0.5 * (-((s - 0.4) / 0.05).powi(2)).exp()
        };
        let sample = |mesh: &Mesh| {
            (0..mesh.nodes())
                .map(|g| f(mesh.node_time(g)))
                .collect::<Vec<_>>()
        };
        let true_error = |mesh: &Mesh, u: &[f64]| {
            let mut out = [0.0];
            (0..4000)
                .map(|k| {
                    let s = (k as f64 + 0.5) / 4000.0;
                    mesh.eval(u, 1, s, &mut out);
                    (out[0] - f(s)).abs()
                })
                .fold(0.0, f64::max)
                / 1.5 // the profile's range, as the estimate scales by it
        };
        let m = 4;
        let mut prev: Option<(f64, f64)> = None;
        for l in [40, 80, 160] {
            let mesh = Mesh::uniform(l, m);
            let u = sample(&mesh);
            let (est, err) = (mesh.error_estimate(&u, 1), true_error(&mesh, &u));
            assert!(
                est > 0.1 * err && est < 10.0 * err,
                "L {l}: estimate {est:e}, error {err:e}"
            );
            if let Some((pe, pr)) = prev {
                // doubling L: both fall by about 2^(m+1) = 32
                assert!(
                    pe / est > 16.0 && pe / est < 64.0,
                    "estimate ratio {}",
                    pe / est
                );
                assert!(
                    pr / err > 16.0 && pr / err < 64.0,
                    "error ratio {}",
                    pr / err
                );
            }
            prev = Some((est, err));
            let finer = mesh.adapted_to(&u, 1, 4.0, 2 * l);
            assert_eq!(finer.intervals(), 2 * l);
            assert_eq!((finer.points()[0], finer.points()[2 * l]), (0.0, 1.0));
            assert!(finer.points().windows(2).all(|w| w[1] > w[0]));
        }
    }
}
