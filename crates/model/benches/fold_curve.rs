//! Cost of fold-of-cycles curve points of eq. (7) in (vb, kc1) at t1 = 0.75, ε = 1e-4, on the
//! mesh of the DDE-BIFTOOL comparison (L = 80 intervals, degree m = 4, mesh adaptation on,
//! no Floquet multipliers):
//!
//! * `fold_curve/21_points_L80_m4`: the curve from the kc1 = 5 fold towards larger kc1, 21
//!   points (the start corrected at kc1 = 5, then 20 continuation steps: predictor, Newton on
//!   the minimally augmented system, tangent); divide by 21 for the cost per point;
//! * `fold_point/correct_L80_m4`: one fold corrected at kc1 = 5.05 from the kc1 = 5 fold
//!   (kc1 fixed, vb free).
//!
//! `cargo bench -p model --bench fold_curve`
use criterion::{Criterion, criterion_group, criterion_main};
use model::Params;
use model::fold_curve::LuGreFold;
use model::periodic_orbit::{PeriodicOrbitOptions, Start, periodic_orbit_branches};
use periodic::{FoldOptions, SpecialKind, continue_fold, correct_fold};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let p = Params {
        kc1: 5.0,
        t1: 0.75,
        ..Params::paper()
    };
    let numerics = periodic::Options {
        intervals: 80,
        degree: 4,
        multipliers: false,
        ..Default::default()
    };
    let opts = PeriodicOrbitOptions {
        range: (0.12, 0.2),
        start: Start::Upper,
        smoothing: 1e-4,
        numerics: numerics.clone(),
        ..Default::default()
    };
    let b = periodic_orbit_branches(&p, &opts).expect("the kc1 = 5 branch");
    let fold = b[0]
        .branch
        .special
        .iter()
        .find(|s| s.kind == SpecialKind::Fold)
        .and_then(|s| s.orbit.clone())
        .expect("the upper fold");
    let prob = LuGreFold::new(p, "vb", "kc1", 1e-4).expect("problem");
    let fo = FoldOptions {
        numerics: periodic::Options {
            range: (0.12, 0.2),
            max_points: 21,
            ..numerics
        },
        range2: (3.0, 9.0),
        ..FoldOptions::default()
    };
    let curve = continue_fold(&prob, &fold, 5.0, 1.0, &fo).expect("curve");
    eprintln!(
        "fold at vb = {:.10}; 21-point curve to kc1 = {:.4}: end {}, {:?}",
        fold.param,
        curve.points.last().map(|p| p.param2).unwrap_or(f64::NAN),
        curve.end.class(),
        curve.stats
    );
    let one = correct_fold(&prob, &fold, 5.05, &fo).expect("fold at 5.05");
    eprintln!(
        "fold at kc1 = 5.05: vb = {:.10}, {} Newton iterations",
        one.orbit.param, one.newton_iterations
    );
    let mut g = c.benchmark_group("fold");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("fold_curve/21_points_L80_m4", |bch| {
        bch.iter(|| continue_fold(&prob, black_box(&fold), 5.0, 1.0, &fo).map(|c| c.points.len()))
    });
    g.bench_function("fold_point/correct_L80_m4", |bch| {
        bch.iter(|| correct_fold(&prob, black_box(&fold), 5.05, &fo).map(|c| c.newton_iterations))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
