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
    println!("kc1, vb_crit, omega, l1, c1, l1_scale, criticality, Re dλ/dvb");
    let mut ks: Vec<f64> = (0..=24).map(|i| 0.5 * i as f64).collect();
    ks.extend([1.0, 9.0]);
    ks.sort_by(f64::total_cmp);
    ks.dedup();
    for k in ks {
        let p = Params { kc1: k, ..base };
        match upper_hopf_criticality(&p, &opts, &copts) {
            Ok(h) => println!(
                "{k:5.2}, {:.10}, {:.10}, {:+.10e}, {:.6e}, {:.3e}, {}, {:+.6e}",
                h.vb_crit,
                h.omega,
                h.l1,
                h.c1,
                h.l1_scale,
                h.criticality.as_str(),
                h.root_speed.re
            ),
            Err(e) => println!("{k:5.2}: {e}"),
        }
    }
    match supercritical_gain(&base, 12.0, &opts) {
        Ok(g) => println!(
            "kc1* = {:.10} (vb = {:.10}, omega = {:.10}), l1 bracket {:?}",
            g.kc1, g.location.vb, g.location.omega, g.l1_bracket
        ),
        Err(e) => println!("kc1*: {e}"),
    }
}
