//! Each printed formula of the seed paper that is wrong, shown wrong, next to the corrected one
//! shown right (docs/paper-notes.md lists them).

use dde::DelaySystem;
use model::hopf::{hopf_point, printed_delay};
use model::linearization::Linearization;
use model::{LuGre, Params};
use num_complex::Complex64;

fn paper_points() -> Vec<Params> {
    let mut v = Vec::new();
    for vb in [0.05, 0.12, 0.18, 0.3] {
        for n0 in [0.5, 1.0, 2.0] {
            v.push(Params {
                vb,
                n0,
                sigma2: 0.05,
                ..Params::paper()
            });
        }
    }
    v
}

/// Erratum 1: z_s = +g(vb)/σ0, not −g(vb)/σ0.
#[test]
fn e1_equilibrium_bristle_deflection_sign() {
    for p in paper_points() {
        let sys = LuGre::new(p).unwrap();
        let eq = Linearization::new(&p).unwrap().equilibrium();
        let mut dx = [0.0; 3];
        let ours = eq.state();
        sys.rhs(0.0, &ours, &ours, &mut dx);
        assert!(dx.iter().all(|v| v.abs() < 1e-14), "corrected z_s: {dx:?}");
        let printed = [eq.x, 0.0, -eq.z];
        sys.rhs(0.0, &printed, &printed, &mut dx);
        assert!(
            dx[2].abs() > 1e-3,
            "printed z_s should not be an equilibrium: {dx:?}"
        );
    }
}

/// Erratum 2: L33 = −σ0 vb/g(vb), not +σ0 vb/g(vb): with the printed sign det(sI − L − R e^{−sT})
/// is not the printed eq. (12), with the corrected sign it is.
#[test]
fn e2_l33_sign() {
    for p in paper_points() {
        let p = Params {
            kc1: 3.0,
            t1: 0.75,
            ..p
        };
        let lin = Linearization::new(&p).unwrap();
        let s = Complex64::new(-0.1, 1.7);
        let ours = lin.linear_dde().characteristic_determinant(s);
        let closed = lin.characteristic(s);
        assert!((ours - closed).norm() < 1e-12 * lin.characteristic_scale(s));
        let mut l = lin.l().clone();
        l.set(2, 2, -l.get(2, 2));
        let printed = dde::LinearDde::new(l, vec![(p.t1, lin.r().clone())]).unwrap();
        let wrong = printed.characteristic_determinant(s);
        assert!((wrong - closed).norm() > 1e-3 * lin.characteristic_scale(s));
    }
}

/// Erratum 3: the imaginary part (eq. 14) misses −ω b0 kc1 (from the `s·1` of (s + a0)(1 − e^{−sT})).
#[test]
fn e3_eq14_missing_term() {
    for p in paper_points() {
        let c = Linearization::new(&p).unwrap().coefficients();
        for omega in [0.5, 1.0, 2.0, 4.0] {
            let Some(h) = hopf_point(&c, omega) else {
                continue;
            };
            let t = h.delay(0);
            let k = c.b0 * h.kc1;
            let (sn, cs) = (omega * t).sin_cos();
            let lhs = c.a0 * k * sn - omega * k * cs;
            let printed_rhs = omega.powi(3) - c.alpha1 * omega;
            let corrected_rhs = printed_rhs - k * omega;
            let scale = omega.powi(3) + c.alpha1.abs() * omega + k.abs() * (omega + c.a0);
            assert!((lhs - corrected_rhs).abs() < 1e-10 * scale);
            assert!((lhs - printed_rhs).abs() > 1e-3 * scale);
            // eq. (13) as printed is right
            let lhs13 = omega * k * sn + c.a0 * k * cs;
            let rhs13 = c.a0 + c.a0 * k - c.alpha2 * omega * omega;
            assert!((lhs13 - rhs13).abs() < 1e-10 * scale);
        }
    }
}

/// Erratum 4: the denominator inside the atan of eq. (15): (a0 − α2) ω³ + a0 (1 − α1) ω, not
/// (a0 − α2) ω³ − (a0 α1 + α2) ω.
#[test]
fn e4_eq15_atan_denominator() {
    let mut wrong = 0;
    let mut tried = 0;
    for p in paper_points() {
        let lin = Linearization::new(&p).unwrap();
        let c = lin.coefficients();
        for i in 1..60 {
            let omega = 0.1 * i as f64;
            let Some(h) = hopf_point(&c, omega) else {
                continue;
            };
            let residual = |t1: f64| {
                let l = Linearization::new(&Params {
                    kc1: h.kc1,
                    t1,
                    ..p
                })
                .unwrap();
                let s = Complex64::new(0.0, omega);
                l.characteristic(s).norm() / l.characteristic_scale(s)
            };
            tried += 1;
            assert!(residual(h.delay(0)) < 1e-9);
            let t = printed_delay(&c, omega, 0);
            // the printed formula, on any branch, misses the root
            let on_some_branch = (-3..4).any(|n| {
                let tt = t + 2.0 * std::f64::consts::PI * n as f64 / omega;
                tt > 0.0 && residual(tt) < 1e-6
            });
            if !on_some_branch {
                wrong += 1;
            }
        }
    }
    assert!(
        3 * wrong > tried,
        "printed denominator wrong at only {wrong}/{tried} points"
    );
}

/// Erratum 5: the branch term is +nπ inside (2/ω)[…], i.e. t1 steps by 2π/ω; the printed +2nπ
/// steps by 4π/ω and loses every other branch.
#[test]
fn e5_eq15_branch_term() {
    let p = Params::paper();
    let c = Linearization::new(&p).unwrap().coefficients();
    let omega = 1.3;
    let h = hopf_point(&c, omega).unwrap();
    let printed: Vec<f64> = (0..4)
        .map(|n| printed_delay(&c, omega, 0) + 4.0 * std::f64::consts::PI * n as f64 / omega)
        .collect();
    let ours: Vec<f64> = (0..8).map(|n| h.delay(n)).collect();
    // the odd branches of ours are roots too, and the printed sequence never visits them
    for (n, t1) in ours.iter().enumerate() {
        let l = Linearization::new(&Params {
            kc1: h.kc1,
            t1: *t1,
            ..p
        })
        .unwrap();
        let s = Complex64::new(0.0, omega);
        assert!(
            l.characteristic(s).norm() < 1e-9 * l.characteristic_scale(s),
            "branch {n}"
        );
    }
    let missed = ours
        .iter()
        .filter(|t| printed.iter().all(|q| (*q - **t).abs() > 1e-6))
        .count();
    assert!(
        missed >= 4,
        "printed branch term should skip every other branch"
    );
}
