//! The fold-of-cycles curve of eq. (7) in (vb, kc1) at t1 = 0.75 through the upper fold of the
//! kc1 = 5 branch, both ways, with timing; the curve corrected at kc1 = 4 against the
//! one-parameter fold there, and its generalized Hopf end against `model::bautin`:
//! `cargo run --release -p model --example fold_curve -- [smoothing] [intervals] [vb_min]`
//! (vb_min 0.12 by default: the upper fold only; 0.02 adds the low-vb folds near sticking).

use model::Params;
use model::bautin::{BautinOptions, bautin_point};
use model::fold_curve::{FoldCurveOptions, LuGreFold, fold_curves};
use model::periodic_orbit::{PeriodicOrbitOptions, Start, periodic_orbit_branches};
use periodic::{FoldOptions, SpecialKind, correct_fold};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let eps: f64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1e-4);
    let intervals: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(80);
    let vb_min: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.12);
    let paper = |kc1: f64| Params {
        kc1,
        t1: 0.75,
        ..Params::paper()
    };
    let numerics = periodic::Options {
        intervals,
        multipliers: false,
        ..Default::default()
    };
    let branch = PeriodicOrbitOptions {
        range: (vb_min, 0.2),
        start: Start::Upper,
        smoothing: eps,
        numerics: numerics.clone(),
        ..Default::default()
    };
    let opts = FoldCurveOptions {
        branch: branch.clone(),
        curve_range: (3.9, 9.0),
        numerics: numerics.clone(),
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let curves = match fold_curves(&paper(5.0), &opts) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("fold curves: {e}");
            std::process::exit(1);
        }
    };
    let el = t.elapsed().as_secs_f64();
    let total: usize = curves.iter().map(|c| c.points.len()).sum();
    println!(
        "{} curves, {total} points in {el:.3} s with the branch ({:.2} ms per curve point)",
        curves.len(),
        1e3 * el / total.max(1) as f64
    );
    for c in &curves {
        let n = c.points.len();
        let newton: usize = c
            .legs
            .iter()
            .flatten()
            .map(|l| l.stats.newton_iterations)
            .sum();
        println!(
            "curve {} (branch {}, start vb {:.10}): {n} points, ends {} / {}; {newton} Newton iterations",
            c.id,
            c.branch,
            c.start_p1,
            c.ends[0].class(),
            c.ends[1].class(),
        );
        for (k, l) in c.legs.iter().enumerate() {
            if let Some(l) = l {
                println!("  leg {k}: end {:?}, stats {:?}", l.end, l.stats);
            }
        }
        for p in c.points.iter().step_by(10) {
            println!(
                "  kc1 {:.6} vb {:.10} T {:.6} amplitude {:.6} stick {}",
                p.p2, p.p1, p.period, p.amplitude, p.stick
            );
        }
        // the curve at kc1 = 4 against the one-parameter fold
        if let Some(down) = &c.legs[0] {
            let near = down
                .points
                .iter()
                .min_by(|a, b| (a.param2 - 4.0).abs().total_cmp(&(b.param2 - 4.0).abs()));
            let prob = LuGreFold::new(paper(5.0), "vb", "kc1", eps).expect("problem");
            let fo = FoldOptions {
                numerics: numerics.clone(),
                ..FoldOptions::default()
            };
            if let Some(near) = near {
                let at4 = correct_fold(&prob, &near.orbit, 4.0, &fo);
                let folds: Vec<f64> = periodic_orbit_branches(&paper(4.0), &branch)
                    .map(|b| {
                        b.iter()
                            .flat_map(|b| &b.branch.special)
                            .filter(|s| s.kind == SpecialKind::Fold)
                            .map(|s| s.param)
                            .collect()
                    })
                    .unwrap_or_default();
                // the one-parameter fold nearest to the curve's
                let near_fold = |v: f64| {
                    folds
                        .iter()
                        .copied()
                        .min_by(|x, y| (x - v).abs().total_cmp(&(y - v).abs()))
                };
                if let Some((a, o)) = at4
                    .ok()
                    .and_then(|a| near_fold(a.orbit.param).map(|o| (a, o)))
                {
                    println!(
                        "  kc1 = 4: curve vb {:.12}, one-parameter fold {o:.12}, difference {:.1e}",
                        a.orbit.param,
                        a.orbit.param - o
                    );
                }
            }
        }
        if let Ok(b) = bautin_point(&paper(5.0), &BautinOptions::default()) {
            for gh in &c.generalized_hopf {
                println!(
                    "  generalized Hopf ({}): kc1 {:.8} vb {:.9} ω {:.8}; bautin_point kc1 {:.8} vb {:.9} ω {:.8}: differences {:.1e} {:.1e} {:.1e}; Hopf vb there {:.9}, l1 {:.2e} (scale {:.2e}), l2 {:.5e} (bautin_point {:.5e}); {}",
                    gh.leg.as_str(),
                    gh.p2,
                    gh.p1,
                    gh.omega,
                    b.kc1,
                    b.vb,
                    b.omega,
                    gh.p2 - b.kc1,
                    gh.p1 - b.vb,
                    gh.omega - b.omega,
                    gh.hopf_p1,
                    gh.l1,
                    gh.l1_scale,
                    gh.l2,
                    b.l2,
                    gh.status
                );
            }
        }
    }
}
