//! Upper-Hopf branches of periodic orbits for the paper's gains (t1 = 0.75 unless `T1` is set), with timing:
//! `cargo run --release -p model --example periodic_branches -- [smoothing] [intervals] [kc1 ...]`
//! (`MAX_POINTS=N` in the environment stops each branch after `N` points; `VB_MIN=v` moves the
//! lower end of the range in vb from 0.02 to `v`; `T1=t` sets the delay, 0.75 by default).

use model::Params;
use model::periodic_orbit::{PeriodicOrbitOptions, Start, periodic_orbit_branches};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let eps: f64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1e-4);
    let intervals: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(80);
    let gains: Vec<f64> = if args.len() > 2 {
        args[2..].iter().filter_map(|s| s.parse().ok()).collect()
    } else {
        vec![1.0, 4.0, 5.0, 9.0]
    };
    for kc1 in gains {
        let p = Params {
            kc1,
            t1: std::env::var("T1")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(0.75),
            ..Params::paper()
        };
        let opts = PeriodicOrbitOptions {
            range: (
                std::env::var("VB_MIN")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(0.02),
                0.6,
            ),
            start: Start::Upper,
            smoothing: eps,
            numerics: periodic::Options {
                intervals,
                max_points: std::env::var("MAX_POINTS")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(2000),
                ..Default::default()
            },
            ..Default::default()
        };
        let t = std::time::Instant::now();
        match periodic_orbit_branches(&p, &opts) {
            Err(e) => println!("kc1 {kc1}: {e}"),
            Ok(bs) => {
                let el = t.elapsed().as_secs_f64();
                for b in bs {
                    let n = b.points.len();
                    let maxdef = b
                        .points
                        .iter()
                        .map(|s| s.trivial_defect)
                        .fold(0.0, f64::max);
                    println!(
                        "kc1 {kc1} eps {eps:e} L {intervals}: Hopf vb {:.8} omega {:.6}; {n} points, end {} ({:?}); {:.3} s ({:.2} ms/point); max trivial defect {maxdef:.1e}; stats {:?}",
                        b.hopf_param,
                        b.omega,
                        b.branch.end.class(),
                        b.branch.end,
                        el,
                        1e3 * el / n as f64,
                        b.branch.stats
                    );
                    for sp in &b.branch.special {
                        println!(
                            "  {} at vb = {:.12} (refined {}, residual {:.1e}, T {:.6}, multiplier {:.6})",
                            sp.kind.as_str(),
                            sp.param,
                            sp.refined,
                            sp.residual,
                            sp.period,
                            sp.multiplier
                        );
                    }
                }
            }
        }
    }
}
