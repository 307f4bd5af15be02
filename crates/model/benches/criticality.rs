//! Cost of one criticality row: the normal form at a known Hopf point, and the self-contained
//! upper-Hopf search + normal form (continuation from kc1 = 0).
//!
//! `cargo bench -p model --bench criticality`
use criterion::{Criterion, criterion_group, criterion_main};
use model::Params;
use model::criticality::{
    CriticalityOptions, UpperHopfOptions, first_lyapunov, upper_hopf_criticality, upper_hopf_point,
};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let opts = UpperHopfOptions::default();
    let p = Params {
        kc1: 9.0,
        ..Params::paper()
    };
    let loc = upper_hopf_point(&p, &opts).expect("upper Hopf point at kc1 = 9");
    let at = Params { vb: loc.vb, ..p };
    c.bench_function("first_lyapunov (LuGre, kc1 = 9, t1 = 0.75)", |b| {
        b.iter(|| first_lyapunov(black_box(&at), black_box(loc.omega)))
    });
    c.bench_function("upper_hopf_criticality (kc1 = 9, from kc1 = 0)", |b| {
        b.iter(|| upper_hopf_criticality(black_box(&p), &opts, &CriticalityOptions::default()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
