//! Wall time of the two 1000-time-unit LuGre runs of `docs/perf/integrator.md` at
//! rtol = atol = 1e-8 (Radau also at 3e-7) (t1 = 0.75, paper parameters otherwise, history = equilibrium +
//! (0.01, 0, 0), samples every 0.5, summaries over [500, 1000]):
//! (kc1 = 2, vb = 0.18) stick-slip and (kc1 = 9, vb = 0.1) small pure-slip cycle.
//! Errors and work counts come from `cargo run --release -p model --example integrator_bench`.
//!
//! ```text
//! cargo bench -p model --bench integrator
//! ```

use criterion::{Criterion, criterion_group, criterion_main};
use model::Params;
use model::simulation::{Method, SimulationOptions, simulate};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("lugre_1000");
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    for (name, kc1, vb) in [("stickslip", 2.0, 0.18), ("pureslip", 9.0, 0.1)] {
        let p = Params {
            kc1,
            vb,
            ..Params::paper()
        };
        for (method, tol) in [
            (Method::Auto, 1e-8),
            (Method::Explicit, 1e-8),
            (Method::Explicit8, 1e-8),
            (Method::Auto8, 1e-8),
            (Method::Radau, 1e-8),
            // the tolerance at which Radau meets jitcdde's error at 1e-8 on both runs
            (Method::Radau, 3e-7),
        ] {
            let opts = SimulationOptions {
                t_end: 1000.0,
                settle: 500.0,
                rtol: tol,
                atol: tol,
                method,
                output_interval: Some(0.5),
                ..SimulationOptions::default()
            };
            g.bench_function(format!("{name}/{method:?}@{tol:e}"), |b| {
                b.iter(|| black_box(simulate(black_box(&p), &[], &opts)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
