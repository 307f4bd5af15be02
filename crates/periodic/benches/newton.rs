//! Cost of the collocation Newton step and of the Floquet multipliers at the mesh of the
//! DDE-BIFTOOL comparison (L = 80 intervals, degree m = 4, d = 3, one delay).
//!
//! `correct/L80_m4_d3` corrects a solution perturbed by 1e-6: one Newton iteration (one
//! assembly with exact Jacobian, the symbolic and numeric sparse LU, one solve) and the
//! residual check at the new point; quadratic convergence makes the confirming second
//! iteration unnecessary (it is still counted in the reported 2). `floquet/L80_m4_d3` computes
//! all multipliers.

use criterion::{Criterion, criterion_group, criterion_main};
use normal_form::Scalar;
use periodic::{AutoDiffProblem, GenericProblem, Mesh, Options, Orbit, correct, floquet};
use std::hint::black_box;

/// The circle `x' = J R(τ) x(t − τ) − (|x|² − 1) x` with a third, slaved component
/// `z' = −3 z + x_1(t − τ)²`.
struct Circle3 {
    tau: f64,
}

impl GenericProblem for Circle3 {
    fn dim(&self) -> usize {
        3
    }
    fn n_delays(&self) -> usize {
        1
    }
    fn delays(&self, _p: f64, tau: &mut [f64], dt: &mut [f64]) {
        tau[0] = self.tau;
        dt[0] = 0.0;
    }
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]) {
        let (c, s) = (self.tau.cos(), self.tau.sin());
        let r = (x[0] * x[0] + x[1] * x[1] - 1.0) * p;
        f[0] = -(xd[0] * s + xd[1] * c) - r * x[0];
        f[1] = xd[0] * c - xd[1] * s - r * x[1];
        f[2] = -(x[2] * 3.0) + xd[0] * xd[0];
    }
}

fn bench(c: &mut Criterion) {
    let prob = AutoDiffProblem(Circle3 { tau: 0.75 });
    let mesh = Mesh::uniform(80, 4);
    let profile = (0..mesh.nodes())
        .flat_map(|g| {
            let t = 2.0 * std::f64::consts::PI * mesh.node_time(g);
            [t.cos(), t.sin(), 1.0 / 6.0]
        })
        .collect();
    let guess = Orbit {
        mesh,
        profile,
        dim: 3,
        period: 6.3,
        param: 1.0,
    };
    let opts = Options::default();
    let sol = correct(&prob, &guess, &opts).expect("converges").orbit;
    let mut perturbed = sol.clone();
    for (i, v) in perturbed.profile.iter_mut().enumerate() {
        *v += 1e-6 * ((i as f64) * 0.7).sin();
    }
    let it = correct(&prob, &perturbed, &opts)
        .expect("converges")
        .iterations;
    eprintln!("Newton iterations from a 1e-6 perturbation: {it}");
    c.bench_function("correct/L80_m4_d3", |b| {
        b.iter(|| correct(&prob, black_box(&perturbed), &opts).map(|c| c.iterations))
    });
    c.bench_function("floquet/L80_m4_d3", |b| {
        b.iter(|| floquet(&prob, black_box(&sol)).map(|f| f.multipliers.len()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
