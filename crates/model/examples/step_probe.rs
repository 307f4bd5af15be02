use integrator::{InitialFunction, Integrator, Method, Options};
use model::{LuGre, Params};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (kc1, vb) = if args.get(1).map(|s| s.as_str()) == Some("ss") {
        (2.0, 0.18)
    } else {
        (9.0, 0.1)
    };
    let tol: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-7);
    let p = Params {
        kc1,
        vb,
        t1: 0.75,
        ..Params::paper()
    };
    let eq = model::linearization::Linearization::new(&p)
        .unwrap()
        .equilibrium();
    let sys = LuGre::new(p).unwrap();
    let o = Options {
        method: Method::Radau,
        rtol: tol,
        atol: tol,
        ..Options::default()
    };
    let mut it = Integrator::new(
        sys,
        0.0,
        InitialFunction::Constant(vec![eq.x + 0.01, eq.u, eq.z]),
        o,
    );
    it.advance_to(500.0, &mut |_| {});
    let s0 = it.stats();
    it.advance_to(520.0, &mut |s| {
        let vr = p.vb - s.y[1];
        let g = p.mu_k + (p.mu_s - p.mu_k) * (-(vr / p.vs).powi(2)).exp();
        println!(
            "{:.4} h {:.4} vr {:+.4} a {:.1}",
            s.t,
            s.t - s.t_prev,
            vr,
            p.sigma0 * vr.abs() / g
        );
    });
    let s1 = it.stats();
    eprintln!(
        "20 units: steps {} rejected {} rhs {}",
        s1.steps - s0.steps,
        s1.rejected - s0.rejected,
        s1.rhs_evals - s0.rhs_evals
    );
}
