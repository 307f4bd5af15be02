//! Accuracy and work of the two benchmark runs of `docs/perf/integrator.md`, and the tight
//! reference trajectories that `scripts/bench/integrator_jitcdde.py` compares against.
//!
//! ```text
//! cargo run --release -p model --example integrator_bench [out_dir]
//! ```
//!
//! For each case (kc1 = 2, vb = 0.18: stick-slip; kc1 = 9, vb = 0.1: small pure-slip cycle;
//! t1 = 0.75, paper parameters otherwise; history = equilibrium + (0.01, 0, 0)) it integrates
//! [0, 1000] at rtol = atol = 1e-12 (reference, written to `out_dir/reference_<case>.csv` as
//! t, x, u, z every 0.5) and at rtol = atol = 1e-8 (and 3e-9), and prints steps, RHS evaluations, the
//! max error of x over the samples with t ≥ 1 (as the jitcdde script), and the medians of
//! 11 runs of the wall time and of the thread's CPU time (`/proc/thread-self/schedstat`,
//! robust when other jobs share the machine).

use model::Params;
use model::simulation::{Method, SimulationOptions, simulate};
use std::io::Write;
use std::time::Instant;

fn main() -> std::io::Result<()> {
    let out_dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/bench".into());
    std::fs::create_dir_all(&out_dir)?;
    let cases = [("stickslip", 2.0, 0.18), ("pureslip", 9.0, 0.1)];
    for (name, kc1, vb) in cases {
        let p = Params {
            kc1,
            vb,
            ..Params::paper()
        };
        let opts = |tol: f64, method| SimulationOptions {
            t_end: 1000.0,
            settle: 500.0,
            rtol: tol,
            atol: tol,
            method,
            output_interval: Some(0.5),
            ..SimulationOptions::default()
        };
        let reference = simulate(&p, &[], &opts(1e-12, Method::Explicit));
        assert!(reference.status.is_ok(), "{}", reference.status);
        let mut f = std::fs::File::create(format!("{out_dir}/reference_{name}.csv"))?;
        for r in &reference.timeseries {
            writeln!(f, "{:.17e},{:.17e},{:.17e},{:.17e}", r[0], r[1], r[2], r[3])?;
        }
        let runs = [
            (Method::Auto, 1e-8),
            (Method::Explicit, 1e-8),
            (Method::Rosenbrock, 1e-8),
            (Method::Auto, 3e-9),
            (Method::Explicit, 3e-9),
        ];
        for (method, tol) in runs {
            let o = opts(tol, method);
            let sim = simulate(&p, &[], &o);
            assert!(sim.status.is_ok(), "{}", sim.status);
            let err = sim
                .timeseries
                .iter()
                .zip(&reference.timeseries)
                .filter(|(a, _)| a[0] >= 1.0)
                .map(|(a, b)| (a[1] - b[1]).abs())
                .fold(0.0, f64::max);
            let (mut wall, mut cpu): (Vec<f64>, Vec<f64>) = (0..11)
                .map(|_| {
                    let (t0, c0) = (Instant::now(), cpu_seconds());
                    let s = simulate(&p, &[], &o);
                    std::hint::black_box(&s);
                    (t0.elapsed().as_secs_f64(), cpu_seconds() - c0)
                })
                .unzip();
            wall.sort_by(f64::total_cmp);
            cpu.sort_by(f64::total_cmp);
            println!(
                "{name} {method:?} rtol=atol={tol:e}: method {} steps {} rejected {} rhs {} jac {} max|x err| {err:.3e} median wall {:.2} ms cpu {:.2} ms; summary {:?}",
                sim.method,
                sim.steps,
                sim.rejected,
                sim.rhs_evals,
                sim.jac_evals,
                wall[5] * 1e3,
                cpu[5] * 1e3,
                sim.summary
            );
        }
        println!(
            "{name} reference (rtol = atol = 1e-12): steps {} rhs {}",
            reference.steps, reference.rhs_evals
        );
    }
    Ok(())
}

/// CPU time of this thread in seconds (first field of `/proc/thread-self/schedstat`, in ns);
/// NaN where that file does not exist.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}
