//! Accuracy and work of the two benchmark runs of `docs/perf/integrator.md`, and the tight
//! reference trajectories that `scripts/bench/integrator_jitcdde.py` compares against.
//!
//! ```text
//! cargo run --release -p model --example integrator_bench [out_dir]
//! ```
//!
//! Environment: `BENCH_RUNS` (timed runs, default 21), `BENCH_ONLY` (`Auto`, `Explicit`,
//! `Rosenbrock` or `Explicit8`: only that method), `BENCH_NO_REF=1` (no reference run, errors
//! NaN), for profiles and instruction counts; `BENCH_EXTRA=Explicit8@1e-9,Auto@1e-7` adds
//! runs (method@tolerance).
//!
//! For each case (kc1 = 2, vb = 0.18: stick-slip; kc1 = 9, vb = 0.1: small pure-slip cycle;
//! t1 = 0.75, paper parameters otherwise; history = equilibrium + (0.01, 0, 0)) it integrates
//! [0, 1000] at rtol = atol = 1e-12 (reference, written to `out_dir/reference_<case>.csv` as
//! t, x, u, z every 0.5) and at rtol = atol = 1e-8 (and 3e-9), and prints steps, RHS evaluations, the
//! max error of x over the samples with t ≥ 1 (as the jitcdde script), the median wall time
//! of 21 runs and the mean of the thread's CPU time over them (`/proc/thread-self/schedstat`,
//! robust when other jobs share the machine; tick-quantised per run, hence the mean).

use model::Params;
use model::simulation::{Method, SimulationOptions, simulate};
use std::io::Write;
use std::time::Instant;

/// Timed repetitions per configuration.
const RUNS: usize = 21;

fn main() -> std::io::Result<()> {
    let out_dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/bench".into());
    std::fs::create_dir_all(&out_dir)?;
    // for profiling and instruction counts: fewer timed runs, one method only
    let timed = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(RUNS);
    let only = std::env::var("BENCH_ONLY").ok();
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
        let no_ref = std::env::var_os("BENCH_NO_REF").is_some();
        let reference = simulate(
            &p,
            &[],
            &opts(if no_ref { 1e-3 } else { 1e-12 }, Method::Explicit),
        );
        assert!(reference.status.is_ok(), "{}", reference.status);
        if !no_ref {
            let mut f = std::fs::File::create(format!("{out_dir}/reference_{name}.csv"))?;
            for r in &reference.timeseries {
                writeln!(f, "{:.17e},{:.17e},{:.17e},{:.17e}", r[0], r[1], r[2], r[3])?;
            }
        }
        let extra: Vec<(Method, f64)> = std::env::var("BENCH_EXTRA")
            .ok()
            .map(|v| {
                v.split(',')
                    .filter_map(|r| {
                        let (m, tol) = r.split_once('@')?;
                        let m = match m {
                            "Auto" => Method::Auto,
                            "Explicit" => Method::Explicit,
                            "Rosenbrock" => Method::Rosenbrock,
                            "Explicit8" => Method::Explicit8,
                            "Auto8" => Method::Auto8,
                            _ => return None,
                        };
                        Some((m, tol.parse().ok()?))
                    })
                    .collect()
            })
            .unwrap_or_default();
        let mut runs = vec![
            (Method::Auto, 1e-8),
            (Method::Explicit, 1e-8),
            (Method::Rosenbrock, 1e-8),
            (Method::Explicit8, 1e-8),
            (Method::Auto, 3e-9),
            (Method::Explicit, 3e-9),
        ];
        runs.extend(extra);
        for (method, tol) in runs {
            let o = opts(tol, method);
            let sim = simulate(&p, &[], &o);
            assert!(sim.status.is_ok(), "{}", sim.status);
            // the issue's measure (t ≥ 1) and the error before phase drift accumulates
            let err_over = |t_max: f64| {
                let e = sim
                    .timeseries
                    .iter()
                    .zip(&reference.timeseries)
                    .filter(|(a, _)| a[0] >= 1.0 && a[0] <= t_max)
                    .map(|(a, b)| (a[1] - b[1]).abs())
                    .fold(0.0, f64::max);
                if no_ref { f64::NAN } else { e }
            };
            let (err, err100) = (err_over(f64::INFINITY), err_over(100.0));
            if only.as_ref().is_some_and(|m| *m != format!("{method:?}")) {
                continue;
            }
            let (mut wall, cpu): (Vec<f64>, Vec<f64>) = (0..timed)
                .map(|_| {
                    let (t0, c0) = (Instant::now(), cpu_seconds());
                    let s = simulate(&p, &[], &o);
                    std::hint::black_box(&s);
                    (t0.elapsed().as_secs_f64(), cpu_seconds() - c0)
                })
                .unzip();
            wall.sort_by(f64::total_cmp);
            // the scheduler accounts CPU time in ticks (4 ms here), so a single run's figure
            // is quantised: the mean over all runs is unbiased, a median is not
            let cpu_mean = cpu.iter().sum::<f64>() / timed as f64;
            println!(
                "{name} {method:?} rtol=atol={tol:e}: method {} steps {} rejected {} rhs {} jac {} max|x err| {err:.3e} (t <= 100: {err100:.3e}) median wall {:.2} ms mean cpu {:.2} ms; summary {:?}",
                sim.method,
                sim.steps,
                sim.rejected,
                sim.rhs_evals,
                sim.jac_evals,
                wall.get(timed / 2).map_or(f64::NAN, |w| w * 1e3),
                cpu_mean * 1e3,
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
