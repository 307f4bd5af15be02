//! Prints the first Lyapunov coefficient of the upper Hopf point at t1 = 0.75 for a few gains
//! and the gain kc1* at which it turns supercritical (docs/perf/criticality.md).
//!
//! `cargo run --release -p model --example criticality_numbers`
use model::Params;
use model::criticality::{
    CriticalityOptions, UpperHopfOptions, supercritical_gain, upper_hopf_criticality,
};

fn main() {
    let opts = UpperHopfOptions::default();
    let copts = CriticalityOptions::default();
    let base = Params::paper();
    println!("t1 = {}, other parameters Params::paper()", base.t1);
    println!(
        "kc1, vb_crit, omega, l1, c1, l1_scale, criticality, Re dλ/dvb, |q_x|, A_x/sqrt|vb-vb_c|"
    );
    let mut ks: Vec<f64> = (0..=24).map(|i| 0.5 * i as f64).collect();
    ks.extend([1.0, 9.0]);
    ks.sort_by(f64::total_cmp);
    ks.dedup();
    for k in ks {
        let p = Params { kc1: k, ..base };
        match upper_hopf_criticality(&p, &opts, &copts) {
            Ok(h) => println!(
                "{k:5.2}, {:.10}, {:.10}, {:+.10e}, {:.6e}, {:.3e}, {}, {:+.6e}, {:.6}, {:.6}",
                h.vb_crit,
                h.omega,
                h.l1,
                h.c1,
                h.l1_scale,
                h.criticality.as_str(),
                h.root_speed.re,
                h.q_position,
                2.0 * h.q_position * (h.root_speed.re / h.c1.re).abs().sqrt()
            ),
            Err(e) => println!("{k:5.2}: {e}"),
        }
    }
    for t1 in [
        0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0,
    ] {
        let b = Params { t1, ..base };
        match supercritical_gain(&b, 12.0, &opts) {
            Ok(g) => println!(
                "t1 = {t1}: kc1* = {:.10} (vb = {:.10}, omega = {:.10}), l1 bracket {:?}",
                g.kc1, g.location.vb, g.location.omega, g.l1_bracket
            ),
            Err(e) => println!("t1 = {t1}: kc1*: {e}"),
        }
    }
    // where no kc1* was found: l1 along the gain
    for t1 in [0.25, 1.25, 1.5, 1.75, 2.0] {
        let row: Vec<String> = [0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
            .iter()
            .map(
                |&k| match upper_hopf_criticality(&Params { kc1: k, t1, ..base }, &opts, &copts) {
                    Ok(h) => format!("kc1 {k}: vb {:.4} l1 {:+.3e}", h.vb_crit, h.l1),
                    Err(_) => format!("kc1 {k}: -"),
                },
            )
            .collect();
        println!("t1 = {t1}: {}", row.join("; "));
    }
    // the paper's Fig. 4: kc1 = 1 (subcritical) and kc1 = 7 (supercritical) at t1 = 1
    for k in [1.0, 7.0] {
        let p = Params {
            kc1: k,
            t1: 1.0,
            ..base
        };
        match upper_hopf_criticality(&p, &opts, &copts) {
            Ok(h) => println!(
                "t1 = 1, kc1 = {k}: vb_crit {:.10}, omega {:.10}, l1 {:+.6e}, {}",
                h.vb_crit,
                h.omega,
                h.l1,
                h.criticality.as_str()
            ),
            Err(e) => println!("t1 = 1, kc1 = {k}: {e}"),
        }
    }
}
