//! One rightmost-root evaluation (accuracy 1e-10) of the LuGre linearisation at the paper's
//! parameters (μs 0.3, μk 0.1, vs 0.1, ξ 0.05, n0 1, σ0 100, σ1 10, σ2 0, vb 0.18) with
//! kc1 = 2 and t1 ∈ {0.75, 4}.
//!
//! `stability` must not depend on `model`, not even as a dev-dependency, so `L` and `R` of
//! eq. (8) (corrected, see `crates/model/src/linearization.rs`) are written out here; the
//! numpy peer `scripts/bench/stability_numpy.py` builds the same matrices.
//!
//! Run: `cargo bench -p stability --bench rightmost`.

#[path = "../tests/common.rs"]
mod common;
use common::paper_dde;
use criterion::{Criterion, criterion_group, criterion_main};
use stability::{
    Discretisation, Eigensolver, Options, Spectrum, Workspace, dense_eigenvalues, generator_matrix,
    rightmost_roots_with,
};
use std::hint::black_box;
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let mut ws = Workspace::new();
    let mut sp = Spectrum::default();
    for t1 in [0.75, 4.0] {
        let dde = paper_dde(2.0, t1);
        // warm starts: the roots of this point, as a sweep would pass those of its neighbour
        let guesses: Vec<_> = stability::rightmost_roots(&dde, &Options::default())
            .expect("solves")
            .roots
            .iter()
            .map(|r| r.value)
            .collect();
        let cases = [
            ("adaptive_reduced", Options::default()),
            (
                "adaptive_reduced_dense",
                Options {
                    fast: false,
                    ..Options::default()
                },
            ),
            (
                "adaptive_reduced_warm",
                Options {
                    guesses: guesses.clone(),
                    ..Options::default()
                },
            ),
            (
                "adaptive_reduced_1root",
                Options {
                    roots: 1,
                    ..Options::default()
                },
            ),
            (
                "adaptive_reduced_1root_dense",
                Options {
                    roots: 1,
                    fast: false,
                    ..Options::default()
                },
            ),
            (
                "adaptive_reduced_1root_warm",
                Options {
                    roots: 1,
                    guesses: guesses[..1].to_vec(),
                    ..Options::default()
                },
            ),
            (
                "adaptive_reduced_1root_min4",
                Options {
                    roots: 1,
                    min_nodes: 4,
                    ..Options::default()
                },
            ),
            (
                "adaptive_reduced_faer",
                Options {
                    eigensolver: Eigensolver::Faer,
                    ..Options::default()
                },
            ),
            (
                "adaptive_full",
                Options {
                    discretisation: Discretisation::Full,
                    ..Options::default()
                },
            ),
        ];
        for (name, opts) in cases {
            rightmost_roots_with(&dde, &opts, &mut ws, &mut sp).expect("solves");
            eprintln!(
                "t1 = {t1} {name}: N = {}, solves = {} (dense {}), residual = {:.1e}, spurious = {}, roots = {:?}",
                sp.nodes,
                sp.solves,
                sp.dense_solves,
                sp.residual,
                sp.spurious,
                sp.roots.iter().map(|r| r.value).collect::<Vec<_>>()
            );
            // load-robust second opinion: best mean over batches of 50 calls (a batch is far
            // shorter than a scheduler slice, so the best one ran undisturbed)
            let best = (0..300)
                .map(|_| {
                    let t = Instant::now();
                    for _ in 0..50 {
                        rightmost_roots_with(black_box(&dde), &opts, &mut ws, &mut sp)
                            .expect("solves");
                    }
                    t.elapsed().as_secs_f64() / 50.0
                })
                .fold(f64::INFINITY, f64::min);
            eprintln!("t1 = {t1} {name}: best batch mean {:.2} us", best * 1e6);
            c.bench_function(&format!("rightmost/t1={t1}/{name}"), |b| {
                b.iter(|| {
                    rightmost_roots_with(black_box(&dde), &opts, &mut ws, &mut sp).expect("solves");
                    black_box(sp.spectral_abscissa())
                })
            });
        }
    }
}

/// The dense eigenvalue solvers alone on the reduced generator (dimension N + 3).
fn eig(c: &mut Criterion) {
    let dde = paper_dde(2.0, 0.75);
    for n in [8usize, 18, 40] {
        let a = generator_matrix(&dde, n, Discretisation::Reduced);
        for (name, solver) in [
            ("faer", Eigensolver::Faer),
            ("francis", Eigensolver::Francis),
        ] {
            c.bench_function(&format!("eig/dim={}/{name}", n + 3), |b| {
                b.iter(|| dense_eigenvalues(black_box(a.as_ref()), solver).expect("converges"))
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(3));
    targets = bench, eig
}
criterion_main!(benches);
