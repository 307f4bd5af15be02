//! Which integration method is fastest at equal error over the parameter ranges users sweep:
//! a measurement harness for choosing the default method (it changes nothing).
//!
//! ```text
//! cargo run --release -p model --example method_survey
//! ```
//!
//! Environment: `SURVEY_POINTS` (points per region, default 5), `SURVEY_RUNS` (timed runs per
//! configuration, median reported, default 3), `SURVEY_MAX_STEPS` (step budget per run,
//! default 2 000 000: a run that needs more is a failure), `SURVEY_TOLS` (comma-separated
//! rtol = atol values, default `1e-4,1e-5,1e-6,1e-7,1e-8,1e-9`), `SURVEY_ATOL` (a fixed atol
//! instead, e.g. the default 1e-9: then the values are rtol only), `SURVEY_METHODS`
//! (comma-separated config names, default all).
//!
//! Parameter points are drawn deterministically (a Halton sequence in bases 2, 3, 5, 7, 11)
//! from kc1 ∈ [−2, 15], t1 ∈ [0, 10], vb ∈ [0.005, 1] (log-uniform), n0 ∈ [0.2, 3],
//! sigma0 ∈ [10, 1e5] (log-uniform), the other parameters those of the paper, in five
//! regions:
//!
//! * `t1=0`: no delay (t_end 300);
//! * `soft`: sigma0 < 1e3, t1 > 0 (t_end 300);
//! * `stiff`: sigma0 ≥ 1e3, t1 > 0 (t_end 300);
//! * `short`: t_end 20 over the whole box;
//! * `schedule`: kc1 switches at t = 100 and vb at t = 200 (each switch restarts the stepper),
//!   t_end 300, over the whole box;
//! * `chain`: a continuation chain, three runs of t_end 100 at vb, 1.5 vb, 2.25 vb (capped at
//!   1), each from the final history of the previous one (the error is over all three).
//!
//! History: the sliding equilibrium + (0.01, 0, 0). Each method (auto, explicit, rosenbrock,
//! explicit8, auto8, radau) runs at each tolerance; reported per method, region
//! and tolerance, over the points where every method succeeded at that tolerance: the RHS
//! evaluations (sum), the wall and thread CPU time (sums of the per-point medians and means;
//! the CPU time is accounted in scheduler ticks, robust when the machine is shared), the error
//! max |x − x_ref| over samples every 0.1 (max and median over the points; and its max over
//! t ≤ 50, before the phase drift of a limit cycle dominates); and the failures (status not
//! ok, over all points). The reference is Radau at
//! rtol = atol = 1e-12 (Auto8 at 1e-12 where Radau fails); its own error is estimated by the
//! distance to Radau at 1e-11 and printed per region.
//!
//! Last, the comparison at equal error: per region, method and error target, the CPU time of
//! the loosest tolerance whose median error (over the region's points) meets the target.

use model::Params;
use model::simulation::{InitialHistory, Method, ScheduleChange, SimulationOptions, simulate};
use std::time::Instant;

const METHODS: [(Method, &str); 6] = [
    (Method::Auto, "auto"),
    (Method::Explicit, "explicit"),
    (Method::Rosenbrock, "rosenbrock"),
    (Method::Explicit8, "explicit8"),
    (Method::Auto8, "auto8"),
    (Method::Radau, "radau"),
];
const SAMPLE: f64 = 0.1;

/// The `k`-th element (k ≥ 1) of the van der Corput sequence in base `b`.
fn halton(mut k: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while k > 0 {
        f /= b as f64;
        r += f * (k % b) as f64;
        k /= b;
    }
    r
}

#[derive(Clone, Copy, PartialEq)]
enum Region {
    NoDelay,
    Soft,
    Stiff,
    Short,
    Schedule,
    Chain,
}

impl Region {
    fn name(self) -> &'static str {
        match self {
            Region::NoDelay => "t1=0",
            Region::Soft => "soft",
            Region::Stiff => "stiff",
            Region::Short => "short",
            Region::Schedule => "schedule",
            Region::Chain => "chain",
        }
    }
}

/// One survey case: parameters, schedule, run length.
struct Case {
    p: Params,
    schedule: Vec<ScheduleChange>,
    t_end: f64,
    /// Continuation: vb of the runs after the first (each from the previous final history).
    chain: Vec<f64>,
}

fn lerp(a: f64, b: f64, u: f64) -> f64 {
    a + (b - a) * u
}

fn log_lerp(a: f64, b: f64, u: f64) -> f64 {
    (a.ln() + (b.ln() - a.ln()) * u).exp()
}

/// Point `k` of `region` (`k` counts across regions so that no two cases share a point).
fn case(region: Region, k: u64) -> Case {
    let u: [f64; 5] = [2, 3, 5, 7, 11].map(|b| halton(k, b));
    let mut p = Params {
        kc1: lerp(-2.0, 15.0, u[0]),
        t1: lerp(0.0, 10.0, u[1]),
        vb: log_lerp(0.005, 1.0, u[2]),
        n0: lerp(0.2, 3.0, u[3]),
        sigma0: log_lerp(10.0, 1e5, u[4]),
        ..Params::paper()
    };
    let mut schedule = Vec::new();
    let mut t_end = 300.0;
    let mut chain = Vec::new();
    match region {
        Region::NoDelay => p.t1 = 0.0,
        Region::Soft => {
            p.t1 = lerp(0.05, 10.0, u[1]);
            p.sigma0 = log_lerp(10.0, 1e3, u[4]);
        }
        Region::Stiff => {
            p.t1 = lerp(0.05, 10.0, u[1]);
            p.sigma0 = log_lerp(1e3, 1e5, u[4]);
        }
        Region::Short => t_end = 20.0,
        Region::Schedule => {
            schedule.push(ScheduleChange {
                t: 100.0,
                name: "kc1".into(),
                value: lerp(-2.0, 15.0, halton(k, 13)),
            });
            schedule.push(ScheduleChange {
                t: 200.0,
                name: "vb".into(),
                value: log_lerp(0.005, 1.0, halton(k, 17)),
            });
        }
        Region::Chain => {
            t_end = 100.0;
            chain = vec![(1.5 * p.vb).min(1.0), (2.25 * p.vb).min(1.0)];
        }
    }
    Case {
        p,
        schedule,
        t_end,
        chain,
    }
}

/// A run's outcome.
struct Run {
    ok: bool,
    rhs: u64,
    /// Median wall time.
    seconds: f64,
    /// Mean CPU time of the thread (accounted in scheduler ticks, so a mean, not a median).
    cpu: f64,
    xs: Vec<[f64; 4]>,
}

/// CPU time of this thread so far (`/proc/thread-self/schedstat`, robust when other jobs
/// share the machine; NaN where it is not available).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| 1e-9 * ns)
}

fn run(c: &Case, method: Method, tol: f64, max_steps: u64, timed: usize) -> Run {
    let atol = if tol < 1e-10 {
        // the references
        tol
    } else {
        env_or("SURVEY_ATOL", tol)
    };
    let o = SimulationOptions {
        t_end: c.t_end,
        settle: 0.5 * c.t_end,
        rtol: tol,
        atol,
        method,
        max_steps,
        output_interval: Some(SAMPLE),
        initial: InitialHistory::Equilibrium {
            perturbation: [0.01, 0.0, 0.0],
        },
        ..SimulationOptions::default()
    };
    let (mut times, mut cpu) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..timed.max(1) {
        let (t0, c0) = (Instant::now(), cpu_seconds());
        let mut s = simulate(&c.p, &c.schedule, &o);
        let (mut rhs, mut xs) = (s.rhs_evals, std::mem::take(&mut s.timeseries));
        for &vb in &c.chain {
            if !s.status.is_ok() {
                break;
            }
            let p = Params { vb, ..c.p };
            let o = SimulationOptions {
                initial: InitialHistory::Previous(s.final_history.clone()),
                ..o.clone()
            };
            s = simulate(&p, &c.schedule, &o);
            rhs += s.rhs_evals;
            xs.append(&mut s.timeseries);
        }
        times.push(t0.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c0);
        let failed = !s.status.is_ok();
        last = Some((s.status.is_ok(), rhs, xs));
        if failed {
            // a failure is not timed again (it may have used the whole step budget)
            break;
        }
    }
    times.sort_by(f64::total_cmp);
    let (ok, rhs, xs) = last.expect("at least one run");
    Run {
        ok,
        rhs,
        seconds: times[times.len() / 2],
        cpu: cpu.iter().sum::<f64>() / cpu.len() as f64,
        xs,
    }
}

/// max |x − x_ref| over the common samples at `t ≤ t_max` (`NaN` if the sample times
/// differ).
fn max_err(a: &[[f64; 4]], b: &[[f64; 4]], t_max: f64) -> f64 {
    if a.len() != b.len() || a.is_empty() {
        return f64::NAN;
    }
    a.iter()
        .zip(b)
        .filter(|(a, _)| a[0] <= t_max)
        .map(|(a, b)| {
            if (a[0] - b[0]).abs() > 1e-9 {
                f64::NAN
            } else {
                (a[1] - b[1]).abs()
            }
        })
        .fold(
            0.0,
            |m: f64, e| if e.is_nan() { f64::NAN } else { m.max(e) },
        )
}

/// One method's result at one point and tolerance (`None`: the run failed).
#[derive(Clone, Copy)]
struct Outcome {
    rhs: u64,
    wall: f64,
    cpu: f64,
    /// max |x − x_ref| over the whole run and over `t ≤ EARLY`.
    err: f64,
    err_early: f64,
}

/// Horizon of the early error (before phase drift of a limit cycle dominates).
const EARLY: f64 = 50.0;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Max and median of the finite-or-infinite values (NaN: no reference, left out).
fn max_and_median(mut v: Vec<f64>) -> (f64, f64) {
    v.retain(|e| !e.is_nan());
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        (v[v.len() - 1], v[v.len() / 2])
    }
}

fn fmt_err(e: f64) -> String {
    if e.is_nan() {
        "–".into()
    } else {
        format!("{e:.1e}")
    }
}

fn main() {
    let points: u64 = env_or("SURVEY_POINTS", 5);
    let timed: usize = env_or("SURVEY_RUNS", 3);
    let max_steps: u64 = env_or("SURVEY_MAX_STEPS", 2_000_000);
    let tols: Vec<f64> = std::env::var("SURVEY_TOLS")
        .unwrap_or_else(|_| "1e-4,1e-5,1e-6,1e-7,1e-8,1e-9".into())
        .split(',')
        .filter_map(|v| v.trim().parse().ok())
        .collect();
    let only: Option<Vec<String>> = std::env::var("SURVEY_METHODS")
        .ok()
        .map(|v| v.split(',').map(|m| m.trim().to_string()).collect());
    let methods: Vec<(Method, &str)> = METHODS
        .into_iter()
        .filter(|(_, n)| only.as_ref().is_none_or(|o| o.iter().any(|m| m == n)))
        .collect();
    let regions = [
        Region::NoDelay,
        Region::Soft,
        Region::Stiff,
        Region::Short,
        Region::Schedule,
        Region::Chain,
    ];
    let started = Instant::now();
    // per region: per point, per method, per tolerance
    let mut results: Vec<Vec<Vec<Vec<Option<Outcome>>>>> = Vec::new();
    let mut ref_notes = Vec::new();
    let mut k = 0u64;
    for &region in &regions {
        let mut pts = Vec::new();
        let (mut ref_err, mut no_ref) = (0.0f64, 0usize);
        for _ in 0..points {
            k += 1;
            let c = case(region, k);
            let mut reference = run(&c, Method::Radau, 1e-12, max_steps * 10, 1);
            if !reference.ok {
                reference = run(&c, Method::Auto8, 1e-12, max_steps * 10, 1);
            }
            let check = run(&c, Method::Radau, 1e-11, max_steps * 10, 1);
            if reference.ok {
                if check.ok {
                    ref_err = ref_err.max(max_err(&check.xs, &reference.xs, f64::INFINITY));
                }
            } else {
                no_ref += 1;
            }
            let per_method: Vec<Vec<Option<Outcome>>> = methods
                .iter()
                .map(|&(method, _)| {
                    tols.iter()
                        .map(|&tol| {
                            let r = run(&c, method, tol, max_steps, timed);
                            let err = |t_max| {
                                if reference.ok {
                                    max_err(&r.xs, &reference.xs, t_max)
                                } else {
                                    f64::NAN
                                }
                            };
                            r.ok.then(|| Outcome {
                                rhs: r.rhs,
                                wall: r.seconds,
                                cpu: r.cpu,
                                err: err(f64::INFINITY),
                                err_early: err(EARLY),
                            })
                        })
                        .collect()
                })
                .collect();
            pts.push(per_method);
        }
        ref_notes.push((region.name(), ref_err, no_ref));
        results.push(pts);
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "{points} points per region, median of {timed} runs, step budget {max_steps}; \
         {:.0} s in all; load average at the end: {}",
        started.elapsed().as_secs_f64(),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!();
    println!(
        "RHS evaluations and wall time are sums over the points where every method succeeded \
         at that tolerance (`common`); errors are over the same points; failures count all \
         points."
    );
    println!();
    for (ti, tol) in tols.iter().enumerate() {
        println!("### rtol = atol = {tol:e}");
        println!();
        println!(
            "| region | common | method | RHS evals | wall ms | CPU ms | max err | median err \
             | max err t≤{EARLY} | failures |"
        );
        println!("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|");
        for (ri, &region) in regions.iter().enumerate() {
            let pts = &results[ri];
            let common: Vec<usize> = (0..pts.len())
                .filter(|&i| pts[i].iter().all(|m| m[ti].is_some()))
                .collect();
            for (mi, &(_, name)) in methods.iter().enumerate() {
                let failures = pts.iter().filter(|m| m[mi][ti].is_none()).count();
                let (mut rhs, mut wall, mut cpu) = (0u64, 0.0, 0.0);
                let (mut errs, mut early) = (Vec::new(), Vec::new());
                for &i in &common {
                    let o = pts[i][mi][ti].expect("common point");
                    rhs += o.rhs;
                    wall += o.wall;
                    cpu += o.cpu;
                    errs.push(o.err);
                    early.push(o.err_early);
                }
                let (max, median) = max_and_median(errs);
                let (early_max, _) = max_and_median(early);
                println!(
                    "| {} | {} | {name} | {rhs} | {:.1} | {:.1} | {} | {} | {} | {failures} |",
                    region.name(),
                    common.len(),
                    1e3 * wall,
                    1e3 * cpu,
                    fmt_err(max),
                    fmt_err(median),
                    fmt_err(early_max),
                );
            }
        }
        println!();
    }
    println!("| region | reference error (radau 1e-11 vs 1e-12) | points without reference |");
    println!("|---|---:|---:|");
    for (name, e, n) in ref_notes {
        println!("| {name} | {} | {n} |", fmt_err(e));
    }
    println!();
    println!(
        "### At equal error: CPU ms (summed over the region's common points) of the loosest \
         tolerance whose median error meets the target, and that tolerance"
    );
    println!();
    let targets = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7];
    let head: Vec<String> = targets.iter().map(|t| format!("err ≤ {t:e}")).collect();
    println!("| region | method | {} |", head.join(" | "));
    println!("|---|---|{}", "---:|".repeat(targets.len()));
    for (ri, &region) in regions.iter().enumerate() {
        let pts = &results[ri];
        for (mi, &(_, name)) in methods.iter().enumerate() {
            let cells: Vec<String> = targets
                .iter()
                .map(|&target| {
                    // tolerances from loose to tight: the first that meets the target
                    let mut order: Vec<usize> = (0..tols.len()).collect();
                    order.sort_by(|&a, &b| tols[b].total_cmp(&tols[a]));
                    for ti in order {
                        let common: Vec<usize> = (0..pts.len())
                            .filter(|&i| pts[i].iter().all(|m| m[ti].is_some()))
                            .collect();
                        if common.is_empty() {
                            continue;
                        }
                        let errs = common.iter().map(|&i| pts[i][mi][ti].expect("common").err);
                        let (_, median) = max_and_median(errs.collect());
                        if median <= target {
                            let cpu: f64 = common
                                .iter()
                                .map(|&i| pts[i][mi][ti].expect("common").cpu)
                                .sum();
                            return format!("{:.1} ({:.0e})", 1e3 * cpu, tols[ti]);
                        }
                    }
                    "–".into()
                })
                .collect();
            println!("| {} | {name} | {} |", region.name(), cells.join(" | "));
        }
    }
}
