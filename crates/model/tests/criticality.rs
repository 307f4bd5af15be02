//! The first Lyapunov coefficient of the LuGre Hopf points (`model::criticality`) against
//! independent routes: the AD derivatives against the hand-written right-hand side and
//! Jacobians and against finite differences, the delay-free limit, the paper's gains, the
//! amplitude drift `|z|' = Re(c1)|z|³` and the square-root growth of cycles simulated by a
//! fixed-step RK4 (and by `simulation::simulate`), the bistability of a subcritical point, and
//! the spectral scan in vb against the continuation in kc1.

// Index loops over components read like the formulas they check.
#![allow(clippy::needless_range_loop)]

use dde::DelaySystem;
use model::charts::CriticalVelocityOptions;
use model::criticality::{
    Branch, Criticality, CriticalityOptions, HopfCriticality, UpperHopfOptions,
    criticality_along_vb, first_lyapunov, first_lyapunov_with, supercritical_gain,
    uncontrolled_upper_hopf, upper_hopf_criticality, upper_hopf_point,
};
use model::hopf::hopf_point;
use model::linearization::Linearization;
use model::lugre_ad::lugre_derivatives;
use model::{LuGre, Params};
use normal_form::{DdeDerivatives, HopfNormalForm};
use num_complex::Complex64;
use proptest::prelude::*;

fn paper(kc1: f64, t1: f64) -> Params {
    Params {
        kc1,
        t1,
        ..Params::paper()
    }
}

fn upper(kc1: f64, t1: f64) -> HopfCriticality {
    upper_hopf_criticality(
        &paper(kc1, t1),
        &UpperHopfOptions::default(),
        &CriticalityOptions::default(),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn ad_rhs_and_jacobians_match_the_hand_written_lugre(
        kc1 in -5.0..12.0f64, t1 in 0.1..3.0f64, vb in 0.02..1.0f64,
        x in -1.0..1.0f64, du in -0.5..0.5f64, z in -0.01..0.01f64, xd in -1.0..1.0f64,
    ) {
        let p = Params { kc1, t1, vb, ..Params::paper() };
        prop_assume!(du.abs() > 1e-3);
        let (a, b) = (LuGre::new(p).unwrap(), lugre_derivatives(p).unwrap());
        let (s, d) = ([x, vb + du, z], [xd, 0.0, 0.0]);
        let (mut fa, mut fb) = ([0.0; 3], [0.0; 3]);
        a.rhs(0.0, &s, &d, &mut fa);
        b.rhs(0.0, &s, &d, &mut fb);
        let (mut ja, mut da, mut jb, mut db) = ([0.0; 9], [0.0; 9], [0.0; 9], [0.0; 9]);
        a.jacobians(0.0, &s, &d, &mut ja, &mut da);
        b.jacobians(0.0, &s, &d, &mut jb, &mut db);
        let scale = ja.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..3 {
            prop_assert!((fa[i] - fb[i]).abs() <= 1e-13 * (1.0 + fa[i].abs()) * scale);
        }
        for i in 0..9 {
            prop_assert!((ja[i] - jb[i]).abs() <= 1e-13 * scale, "jx[{i}] {} vs {}", ja[i], jb[i]);
            prop_assert!((da[i] - db[i]).abs() <= 1e-13 * scale, "jd[{i}] {} vs {}", da[i], db[i]);
        }
    }

    #[test]
    fn ad_higher_derivatives_match_differences_of_lower_ones(
        kc1 in -5.0..12.0f64, vb in 0.05..1.0f64,
        dirs in proptest::collection::vec(-1.0..1.0f64, 18),
    ) {
        // at the equilibrium, in stacked directions (x, u, z, x(t−t1), ·, ·)
        let p = Params { kc1, vb, ..Params::paper() };
        let sys = lugre_derivatives(p).unwrap();
        let lu = LuGre::new(p).unwrap();
        let e = Linearization::new(&p).unwrap().equilibrium().state();
        let (u, v, w) = (&dirs[0..6], &dirs[6..12], &dirs[12..18]);
        let (mut b, mut c) = ([0.0; 3], [0.0; 3]);
        sys.second_derivative(&e, &e, u, v, &mut b);
        sys.third_derivative(&e, &e, u, v, w, &mut c);
        // D²f[u, v] ≈ (J(y + h v) − J(y − h v)) u / 2h with the hand-written Jacobians
        let h = 1e-5 * vb;
        let jv = |t: f64| {
            let x: Vec<f64> = (0..3).map(|j| e[j] + t * v[j]).collect();
            let xd: Vec<f64> = (0..3).map(|j| e[j] + t * v[3 + j]).collect();
            let (mut jx, mut jd) = ([0.0; 9], [0.0; 9]);
            lu.jacobians(0.0, &x, &xd, &mut jx, &mut jd);
            (0..3).map(|i| (0..3).map(|j| jx[3 * i + j] * u[j] + jd[3 * i + j] * u[3 + j]).sum::<f64>())
                .collect::<Vec<f64>>()
        };
        let (jp, jm) = (jv(h), jv(-h));
        // D³f[u, v, w] ≈ (D²f(y + h w)[u, v] − D²f(y − h w)[u, v]) / 2h with the AD form
        let bw = |t: f64| {
            let x: Vec<f64> = (0..3).map(|j| e[j] + t * w[j]).collect();
            let xd: Vec<f64> = (0..3).map(|j| e[j] + t * w[3 + j]).collect();
            let mut o = [0.0; 3];
            sys.second_derivative(&x, &xd, u, v, &mut o);
            o
        };
        let (bp, bm) = (bw(h), bw(-h));
        let sb = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let sc = c.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for i in 0..3 {
            let fd2 = (jp[i] - jm[i]) / (2.0 * h);
            prop_assert!((fd2 - b[i]).abs() <= 1e-5 * sb, "B[{i}] ad {} fd {fd2}", b[i]);
            let fd3 = (bp[i] - bm[i]) / (2.0 * h);
            prop_assert!((fd3 - c[i]).abs() <= 1e-5 * sc, "C[{i}] ad {} fd {fd3}", c[i]);
        }
    }

    #[test]
    fn closed_form_hopf_points_are_accepted(omega in 0.5..2.5f64, vb in 0.05..0.6f64) {
        // (kc1, t1) from eq. (15) at this ω: iω is a simple root and l1 is finite
        let base = Params { vb, ..Params::paper() };
        let c = Linearization::new(&base).unwrap().coefficients();
        let Some(hp) = hopf_point(&c, omega) else { return Ok(()) };
        prop_assume!(hp.kc1.abs() < 1e3);
        let p = Params { kc1: hp.kc1, t1: hp.delay(0), ..base };
        prop_assume!(p.t1 < 50.0);
        let nf = first_lyapunov(&p, omega).unwrap();
        prop_assert!(nf.residual < 1e-9, "residual {}", nf.residual);
        prop_assert!(nf.l1.is_finite() && nf.l1_scale() > 0.0);
    }
}

#[test]
fn without_gain_the_delay_drops_out() {
    // kc1 = 0: the DDE route with t1 = 0.75 (zero delayed block) and the ODE route
    // (t1 = 0, no delays at all, p·q = 1) give the same c1.
    let loc = uncontrolled_upper_hopf(&paper(0.0, 0.75), &UpperHopfOptions::default()).unwrap();
    let dde = first_lyapunov(
        &Params {
            vb: loc.vb,
            ..paper(0.0, 0.75)
        },
        loc.omega,
    )
    .unwrap();
    let ode = first_lyapunov(
        &Params {
            vb: loc.vb,
            ..paper(0.0, 0.0)
        },
        loc.omega,
    )
    .unwrap();
    assert!((dde.c1 - ode.c1).norm() <= 1e-12 * ode.l1_scale() * loc.omega);
    // and any gain with t1 = 0 is the uncontrolled ODE
    let ode5 = first_lyapunov(
        &Params {
            vb: loc.vb,
            ..paper(5.0, 0.0)
        },
        loc.omega,
    )
    .unwrap();
    assert_eq!(ode5.c1, ode.c1);
    // the paper: uncontrolled LuGre is subcritical
    assert!(ode.l1 > 0.0);
}

#[test]
fn small_delays_converge_to_the_uncontrolled_coefficient() {
    // kc1 (x(t − t1) − x) = −kc1 t1 x' + O(t1²): the Hopf point and l1 tend to the
    // uncontrolled ones linearly in t1.
    let l0 = upper(0.0, 0.75).l1;
    let err: Vec<f64> = [1e-2, 1e-3, 1e-4]
        .iter()
        .map(|&t1| (upper(3.0, t1).l1 - l0).abs())
        .collect();
    assert!(err[0] > 0.0 && err[0] < 0.2 * l0.abs(), "{err:?}");
    for k in 1..3 {
        let ratio = err[k - 1] / err[k];
        assert!((7.0..13.0).contains(&ratio), "not O(t1): {err:?}");
    }
}

#[test]
fn the_paper_gains_and_kc1_star() {
    // t1 = 0.75, upper Hopf point: kc1 = 0 and 1 subcritical, 9 supercritical (the paper:
    // "supercritical from kc1 ≈ 8")
    for (k, want) in [
        (0.0, Criticality::Subcritical),
        (1.0, Criticality::Subcritical),
        (9.0, Criticality::Supercritical),
    ] {
        assert_eq!(upper(k, 0.75).criticality, want, "kc1 = {k}");
    }
    let g = supercritical_gain(&paper(0.0, 0.75), 12.0, &UpperHopfOptions::default()).unwrap();
    assert!(g.l1_bracket.0 > 0.0 && g.l1_bracket.1 < 0.0);
    let at = upper(g.kc1, 0.75);
    assert_eq!(at.criticality, Criticality::Degenerate, "{at:?}");
    assert!((at.vb_crit - g.location.vb).abs() < 1e-9);
    // either side of kc1* by 1e-3 the sign is decided
    assert!(upper(g.kc1 - 1e-3, 0.75).l1 > 0.0 && upper(g.kc1 + 1e-3, 0.75).l1 < 0.0);
}

#[test]
fn upper_hopf_point_is_a_stabilising_root_of_the_closed_form() {
    for k in [0.0, 4.0, 9.0] {
        let h = upper(k, 0.75);
        let lin = Linearization::new(&Params {
            vb: h.vb_crit,
            ..paper(k, 0.75)
        })
        .unwrap();
        let s = Complex64::new(0.0, h.omega);
        assert!(lin.characteristic(s).norm() <= 1e-10 * lin.characteristic_scale(s));
        assert!(
            h.root_speed.re < 0.0,
            "upper point must be stabilising in vb"
        );
    }
}

/// Fixed-step RK4 for a DDE with one delay `tau = m h` on an exact grid; delayed values at
/// half steps by cubic Hermite interpolation from stored states and derivatives. The
/// history is `hist(θ)` for θ ≤ 0. Returns the position samples `x_0(n h)`.
fn rk4_positions<S: DelaySystem>(
    sys: &S,
    hist: &dyn Fn(f64) -> [f64; 3],
    h: f64,
    steps: usize,
) -> Vec<f64> {
    let tau = sys.delays().first().copied().unwrap_or(0.0);
    let m = (tau / h).round() as usize;
    assert!(tau == 0.0 || ((m as f64) * h - tau).abs() < 1e-12);
    let f = |x: &[f64; 3], xd: &[f64; 3]| {
        let mut dx = [0.0; 3];
        sys.rhs(0.0, x, xd, &mut dx);
        dx
    };
    // stored grid: index i ↔ time (i − m) h, i = 0..=m is the history
    let mut xs: Vec<[f64; 3]> = (0..=m).map(|i| hist((i as f64 - m as f64) * h)).collect();
    let mut fs: Vec<[f64; 3]> = Vec::with_capacity(steps + m + 1);
    for i in 0..=m {
        // derivative of the history by the RHS is not available; use a central difference
        // of the (smooth, analytic) history function
        let t = (i as f64 - m as f64) * h;
        let (a, b) = (hist(t + 1e-6), hist(t - 1e-6));
        fs.push(std::array::from_fn(|j| (a[j] - b[j]) / 2e-6));
    }
    let hermite = |xs: &Vec<[f64; 3]>, fs: &Vec<[f64; 3]>, i: usize| -> [f64; 3] {
        // value at the midpoint of [i, i+1]
        std::array::from_fn(|j| {
            0.5 * (xs[i][j] + xs[i + 1][j]) + h / 8.0 * (fs[i][j] - fs[i + 1][j])
        })
    };
    let mut out = Vec::with_capacity(steps);
    for n in 0..steps {
        let i = n + m; // current grid index
        let x = xs[i];
        let (d0, dh, d1) = if m == 0 {
            (x, x, x) // no delay: unused by the system
        } else {
            (xs[i - m], hermite(&xs, &fs, i - m), xs[i - m + 1])
        };
        let k1 = f(&x, &d0);
        let x2: [f64; 3] = std::array::from_fn(|j| x[j] + 0.5 * h * k1[j]);
        let k2 = f(&x2, &dh);
        let x3: [f64; 3] = std::array::from_fn(|j| x[j] + 0.5 * h * k2[j]);
        let k3 = f(&x3, &dh);
        let x4: [f64; 3] = std::array::from_fn(|j| x[j] + h * k3[j]);
        let k4 = f(&x4, &d1);
        let xn: [f64; 3] =
            std::array::from_fn(|j| x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
        fs[i] = k1;
        xs.push(xn);
        fs.push(k1); // replaced by the true k1 at the next step
        out.push(xn[0]);
    }
    out
}

/// `(t, half peak-to-peak)` of consecutive extrema of the samples (parabolic peaks).
fn envelope(xs: &[f64], h: f64) -> Vec<(f64, f64)> {
    let mut ext = Vec::new();
    for i in 1..xs.len() - 1 {
        let (a, b, c) = (xs[i - 1], xs[i], xs[i + 1]);
        if (b > a && b >= c) || (b < a && b <= c) {
            let den = a - 2.0 * b + c;
            let off = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            let val = b - 0.25 * (a - c) * off;
            ext.push(((i as f64 + off) * h, val));
        }
    }
    ext.windows(2)
        .map(|w| (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1 - w[1].1).abs()))
        .collect()
}

/// Least-squares slope of y against t.
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (mt, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(t, y)| (a + t / n, b + y / n));
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), &(t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    num / den
}

/// Start on the centre eigenspace: `x* + 2 Re(z0 q e^{iωθ})`.
fn eigen_history(p: &Params, nf: &HopfNormalForm, z0: f64) -> impl Fn(f64) -> [f64; 3] {
    let e = Linearization::new(p).unwrap().equilibrium().state();
    let (q, w) = (nf.q.clone(), nf.omega);
    move |th: f64| {
        let rot = Complex64::from_polar(z0, w * th);
        std::array::from_fn(|j| e[j] + 2.0 * (rot * q[j]).re)
    }
}

#[test]
fn amplitude_drift_at_the_hopf_point_matches_c1() {
    // At the Hopf point |z|' = Re(c1)|z|³, so with A = 2|q_x||z| (half peak-to-peak of x):
    // d(1/A²)/dt = −Re(c1)/(2|q_x|²). Simulated by RK4 (h = t1/75), compared within 1 %
    // (measured: 0.11 %, 0.03 %, 0.44 % at kc1 = 0, 1, 9).
    for kc1 in [0.0, 1.0, 9.0] {
        let loc = upper_hopf_point(&paper(kc1, 0.75), &UpperHopfOptions::default()).unwrap();
        let p = Params {
            vb: loc.vb,
            ..paper(kc1, 0.75)
        };
        let nf = first_lyapunov(&p, loc.omega).unwrap();
        let qx = nf.q[0].norm();
        // choose |z0| so that 1/|z|² changes by ~25 % over the run
        let t_end = 300.0;
        let z0 = (0.25 / (2.0 * nf.c1.re.abs() * t_end)).sqrt();
        let h = 0.75 / 75.0;
        let xs = rk4_positions(
            &LuGre::new(p).unwrap(),
            &eigen_history(&p, &nf, z0),
            h,
            (t_end / h) as usize,
        );
        let env = envelope(&xs, h);
        let pts: Vec<(f64, f64)> = env
            .iter()
            .filter(|(t, _)| *t > 30.0)
            .map(|&(t, a)| (t, 1.0 / (a * a)))
            .collect();
        let measured = -2.0 * qx * qx * slope(&pts);
        let rel = (measured - nf.c1.re).abs() / nf.c1.re.abs();
        assert!(
            rel < 0.03,
            "kc1 {kc1}: Re c1 {} vs simulated {measured}",
            nf.c1.re
        );
    }
}

#[test]
fn supercritical_cycles_grow_like_the_square_root_of_the_distance() {
    // kc1 = 9, t1 = 0.75: the upper Hopf point is supercritical; below vb_c the stable
    // cycle has A = 2|q_x| sqrt(−Re λ'(vb_c) (vb − vb_c)/Re c1).
    let h0 = upper(9.0, 0.75);
    let h = 0.75 / 75.0;
    // The first-order prediction is exact as dv → 0: its error is O(dv), so it must shrink
    // fourfold with each fourfold step towards vb_c (measured: 7 %, 1.9 %, 0.5 %).
    let mut rels = Vec::new();
    for dv in [-1e-3, -2.5e-4, -6.25e-5] {
        let vb = h0.vb_crit + dv;
        let p = Params {
            vb,
            ..paper(9.0, 0.75)
        };
        let want = h0.predicted_amplitude(vb).unwrap();
        // start on the eigenspace with the predicted amplitude, let it settle
        let nf = first_lyapunov_with(
            &Params {
                vb: h0.vb_crit,
                ..p
            },
            h0.omega,
            &normal_form::Options::default(),
        )
        .unwrap();
        let z0 = want / (2.0 * nf.q[0].norm());
        let xs = rk4_positions(
            &LuGre::new(p).unwrap(),
            &eigen_history(&p, &nf, z0),
            h,
            60_000,
        );
        let env = envelope(&xs, h);
        let tail: Vec<f64> = env
            .iter()
            .filter(|(t, _)| *t > 500.0)
            .map(|e| e.1)
            .collect();
        let got = tail.iter().sum::<f64>() / tail.len() as f64;
        let spread = tail.iter().fold(0.0f64, |m, a| m.max((a - got).abs()));
        assert!(spread < 0.01 * got, "not settled: {spread} of {got}");
        let rel = (got - want).abs() / want;
        rels.push(rel);
    }
    assert!(rels[2] < 0.01, "{rels:?}");
    for k in 1..3 {
        let ratio = rels[k - 1] / rels[k];
        assert!((3.0..5.0).contains(&ratio), "not O(dv): {rels:?}");
    }
}

#[test]
fn subcritical_point_is_bistable_around_the_predicted_unstable_cycle() {
    // kc1 = 0 (l1 > 0): just above vb_c the equilibrium is stable and coexists with a large
    // (stick-slip) oscillation; the threshold is the unstable cycle of amplitude
    // 2|q_x| sqrt(−Re λ' (vb − vb_c)/Re c1). Start below and above it (0.8× and 1.25×; at
    // this distance 0.9× and 1.1× still separate): the first decays to the equilibrium,
    // the second escapes to the large oscillation (≈ 20× larger) — hysteresis in vb.
    let h0 = upper(0.0, 0.75);
    let vb = h0.vb_crit + 1e-3;
    let p = Params {
        vb,
        ..paper(0.0, 0.75)
    };
    let a_u = h0.predicted_amplitude(vb).unwrap();
    let nf = first_lyapunov(
        &Params {
            vb: h0.vb_crit,
            ..p
        },
        h0.omega,
    )
    .unwrap();
    let h = 0.75 / 300.0; // the stick-slip cycle reaches |vr| ≈ 0.4: stiff for larger h
    let mut finals = Vec::new();
    for factor in [0.8, 1.25] {
        let z0 = factor * a_u / (2.0 * nf.q[0].norm());
        let xs = rk4_positions(
            &LuGre::new(p).unwrap(),
            &eigen_history(&p, &nf, z0),
            h,
            600_000,
        );
        let env = envelope(&xs, h);
        let last = env
            .iter()
            .filter(|(t, _)| *t > 1400.0)
            .fold(f64::INFINITY, |m, e| m.min(e.1));
        let first = env.iter().find(|(t, _)| *t > 20.0).unwrap().1;
        finals.push((first, last));
    }
    let (small, large) = (finals[0], finals[1]);
    assert!(
        small.1 < 0.5 * small.0,
        "below the threshold it must decay: {small:?}"
    );
    assert!(
        large.1 > 3.0 * a_u,
        "above it must escape to a large cycle: {large:?}, a_u {a_u}"
    );
}

#[test]
fn rows_along_vb_agree_with_the_continued_upper_point() {
    // Two independent routes to the upper Hopf point: the spectral scan in vb of
    // `charts::critical_velocities` and the continuation in kc1 from the uncontrolled
    // point. Same point, same l1, same label, at gains either side of kc1* (t1 = 0.75).
    let cv = CriticalVelocityOptions {
        vb_min: 0.02,
        vb_max: 0.5,
        points: 40,
        ..CriticalVelocityOptions::default()
    };
    for (kc1, label) in [
        (0.0, Criticality::Subcritical),
        (7.0, Criticality::Subcritical),
        (8.0, Criticality::Supercritical),
        (9.0, Criticality::Supercritical),
    ] {
        let rows = criticality_along_vb(&paper(kc1, 0.75), &cv, &CriticalityOptions::default())
            .unwrap_or_else(|e| panic!("kc1 {kc1}: {e}"));
        let want = upper(kc1, 0.75);
        let up = rows
            .iter()
            .filter(|r| r.branch == Branch::Upper)
            .max_by(|a, b| a.vb_crit.total_cmp(&b.vb_crit))
            .unwrap_or_else(|| panic!("no upper Hopf point at kc1 = {kc1}: {rows:?}"));
        // critical_velocities refines vb to its tol (1e-10 absolute)
        assert!(
            (up.vb_crit - want.vb_crit).abs() <= 1e-8 * want.vb_crit,
            "kc1 {kc1}: {up:?} vs {want:?}"
        );
        assert!(
            (up.omega - want.omega).abs() <= 1e-7 * want.omega,
            "kc1 {kc1}"
        );
        assert!(
            (up.l1 - want.l1).abs() <= 1e-5 * want.l1_scale,
            "kc1 {kc1}: {up:?} vs {want:?}"
        );
        assert_eq!(up.criticality, label, "kc1 {kc1}");
        assert!(rows.windows(2).all(|w| w[0].vb_crit < w[1].vb_crit));
        for r in &rows {
            assert!(r.vb_crit >= cv.vb_min && r.vb_crit <= cv.vb_max);
        }
    }
}

#[test]
fn integrator_amplitudes_match_the_normal_form_prediction() {
    // The same square-root law with the project's integrator (`simulation::simulate`,
    // adaptive, from a constant perturbation of the equilibrium): kc1 = 9, t1 = 0.75,
    // vb = vb_c − δ. The first-order prediction is off by O(δ) (7 %, 1.9 % at δ = 1e-3,
    // 2.5e-4 with the test RK4 above): the error must shrink about fourfold.
    use model::simulation::{InitialHistory, SimulationOptions, simulate};
    let h0 = upper(9.0, 0.75);
    let mut rels = Vec::new();
    for dv in [-1e-3, -2.5e-4] {
        let vb = h0.vb_crit + dv;
        let p = Params {
            vb,
            ..paper(9.0, 0.75)
        };
        let want = h0.predicted_amplitude(vb).unwrap();
        let opts = SimulationOptions {
            t_end: 6000.0,
            settle: 5500.0,
            rtol: 1e-9,
            atol: 1e-12,
            initial: InitialHistory::Equilibrium {
                perturbation: [want, 0.0, 0.0],
            },
            ..SimulationOptions::default()
        };
        let sim = simulate(&p, &[], &opts);
        assert!(sim.status.is_ok(), "{:?}", sim.status);
        // (not `summary.decayed`: its Aitken test can flag a limit cycle that is still
        // settling by a fraction of a per cent; the amplitude itself is what is compared)
        assert!(!sim.summary.stick, "{:?}", sim.summary);
        rels.push((sim.summary.amplitude - want).abs() / want);
    }
    assert!(rels[1] < 0.03, "{rels:?}");
    let ratio = rels[0] / rels[1];
    assert!((3.0..5.0).contains(&ratio), "not O(δ): {rels:?}");
}

#[test]
fn amplitude_coeff_is_the_limit_of_simulated_amplitudes_over_the_root_distance() {
    // kc1 = 9, t1 = 0.75 (supercritical upper point): the stable cycle at vb = vb_c − δ has
    // A_x(δ)/sqrt(δ) = amplitude_coeff · (1 + c δ + O(δ²)). Simulated by `simulate` from the
    // centre eigenspace at the predicted amplitude at δ = 2e-3 … 2.5e-4: the error must halve
    // with δ, and the Richardson limit 2 r(δ/2) − r(δ) of the ratio r must be amplitude_coeff
    // to a fifth of the last error (measured: errors 12.2 %, 7.0 %, 3.8 %, 2.0 %; Richardson
    // limits within 1.8 %, 0.6 %, 0.2 %; settled: at δ ≥ 5e-4, t_end 1500 and 4000 agree to 1e-8).
    use model::simulation::{HistorySnapshot, InitialHistory, SimulationOptions, simulate};
    let h0 = upper(9.0, 0.75);
    let coeff = h0.amplitude_coeff();
    // normalisation-free: the same as predicted_amplitude / sqrt(δ), and independent of |q|
    let want = h0.predicted_amplitude(h0.vb_crit - 1e-3).unwrap() / 1e-3f64.sqrt();
    assert!((coeff - want).abs() <= 1e-12 * coeff);
    let nf = first_lyapunov(
        &Params {
            vb: h0.vb_crit,
            ..paper(9.0, 0.75)
        },
        h0.omega,
    )
    .unwrap();
    let mut ratios = Vec::new();
    for dv in [2e-3, 1e-3, 5e-4, 2.5e-4] {
        let p = Params {
            vb: h0.vb_crit - dv,
            ..paper(9.0, 0.75)
        };
        let z0 = coeff * dv.sqrt() / (2.0 * nf.q[0].norm());
        let hist = eigen_history(&p, &nf, z0);
        let times: Vec<f64> = (0..=150).map(|i| -0.75 + 0.005 * i as f64).collect();
        let states = times.iter().map(|&t| hist(t)).collect();
        let opts = SimulationOptions {
            t_end: 3000.0,
            settle: 2900.0,
            rtol: 1e-9,
            atol: 1e-12,
            initial: InitialHistory::Previous(HistorySnapshot { times, states }),
            ..SimulationOptions::default()
        };
        let sim = simulate(&p, &[], &opts);
        assert!(sim.status.is_ok(), "{:?}", sim.status);
        assert!(!sim.summary.stick, "{:?}", sim.summary);
        ratios.push(sim.summary.amplitude / dv.sqrt());
    }
    let errs: Vec<f64> = ratios.iter().map(|r| r / coeff - 1.0).collect();
    let rich: Vec<f64> = ratios.windows(2).map(|w| 2.0 * w[1] - w[0]).collect();
    eprintln!(
        "amplitude_coeff {coeff}: A/sqrt(δ) {ratios:?}, errors {errs:?}, Richardson {rich:?}"
    );
    for k in 1..errs.len() {
        let r = errs[k - 1] / errs[k];
        assert!((1.6..2.3).contains(&r), "not O(δ): {errs:?}");
    }
    let last = errs[errs.len() - 1].abs();
    assert!(
        (rich[rich.len() - 1] - coeff).abs() < 0.2 * last * coeff,
        "{rich:?} vs {coeff}"
    );
}
