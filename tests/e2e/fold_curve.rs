//! The fold-of-cycles curve against simulation: the hysteresis window that an up-and-down
//! continuation finds at kc1 = 4 (t1 = 0.75) lies between the Hopf curve and the fold curve of
//! the `fold_curve` kind, and the curves are one line each.

use crate::util::*;

fn run(name: &str, text: &str) -> (Table, std::path::PathBuf) {
    let d = scratch(name);
    let cfg = write_config(&d, "c.toml", text);
    let out = d.join("out");
    let o = stickslip(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    (read(&out), out)
}

fn f(r: &[String], c: usize) -> f64 {
    r[c].parse().unwrap()
}

/// The Hopf point (v_bo)_h and the fold of cycles at kc1 = 4 from one `fold_curve` dataset
/// whose curves start at kc1 = 4.5 (so kc1 = 4 is an interpolated point of the down leg, not
/// the one-parameter fold it starts from); then an up-and-down continuation in vb: where the
/// up and down branches differ (the large cycle kept by the up branch, the equilibrium by the
/// down one) lies in [(v_bo)_h, fold]; below (v_bo)_h both vibrate, above the fold both rest.
#[test]
fn the_hysteresis_window_at_kc1_4_lies_between_the_hopf_and_fold_curves() {
    let (t, dir) = run(
        "fold-curve-window",
        "kind = \"fold_curve\"\n[params]\nt1 = 0.75\nkc1 = 4.5\n\
         [fold_curve]\nrange = [0.1, 0.6]\nintervals = 40\ncurve_range = [3.9, 4.6]\n\
         max_points = 40\nhopf_samples = 8\n",
    );
    let (kc1, vb, curve, point) = (t.col("kc1"), t.col("vb"), t.col("curve"), t.col("point"));
    // curve 0 (the only fold in [0.1, 0.6]): kc1 decreasing along the down leg through 4
    let mut pts: Vec<(u32, f64, f64)> = t
        .rows
        .iter()
        .filter(|r| r[curve] == "0")
        .map(|r| (r[point].parse().unwrap(), f(r, kc1), f(r, vb)))
        .collect();
    pts.sort_by_key(|p| p.0);
    assert!(pts.len() >= 4, "{pts:?}");
    let fold = pts
        .windows(2)
        .find_map(|w| {
            let ((_, k0, v0), (_, k1, v1)) = (w[0], w[1]);
            ((k0 - 4.0) * (k1 - 4.0) <= 0.0 && k0 != k1)
                .then(|| v0 + (v1 - v0) * (4.0 - k0) / (k1 - k0))
        })
        .expect("the curve passes kc1 = 4");
    // the one-parameter fold at kc1 = 4 (docs/reproduction.md, L = 80): 0.1857089; the curve
    // (L = 40) interpolated linearly between its points 0.05 apart in kc1: measured 3e-6 off
    assert!((fold - 0.1857089).abs() < 2e-5, "fold at kc1 = 4: {fold}");
    let h = read(&dir.join("hopf_points"));
    let (hk, hv, hs) = (h.col("kc1"), h.col("vb"), h.col("hopf"));
    let hopf = h
        .rows
        .iter()
        .find(|r| (f(r, hk) - 4.0).abs() < 1e-9 && r[hs] == "upper")
        .map(|r| f(r, hv))
        .expect("a sample at kc1 = 4");
    assert!(
        (hopf - 0.1680284).abs() < 1e-5,
        "(v_bo)_h at kc1 = 4: {hopf}"
    );

    let values = [0.16, 0.166, 0.171, 0.178, 0.184, 0.19, 0.2];
    let (c, _) = run(
        "fold-curve-window-continuation",
        &format!(
            "kind = \"continuation\"\n[params]\nt1 = 0.75\n[grid]\nkc1 = [4]\n\
             [simulate]\nt_end = 600.0\nsettle = 450.0\nperturbation = [0.05, 0.0, 0.0]\n\
             [continuation]\nparam = \"vb\"\nvalues = {values:?}\n"
        ),
    );
    let (cv, cd, ca, cs) = (
        c.col("vb"),
        c.col("direction"),
        c.col("amplitude"),
        c.col("status"),
    );
    let amplitude = |v: f64, d: &str| -> f64 {
        let r = c
            .rows
            .iter()
            .find(|r| (f(r, cv) - v).abs() < 1e-12 && r[cd] == d)
            .unwrap_or_else(|| panic!("no row vb {v} {d}"));
        assert_eq!(r[cs], "ok", "{r:?}");
        f(r, ca)
    };
    let mut window = Vec::new();
    for v in values {
        let (u, d) = (amplitude(v, "up"), amplitude(v, "down"));
        let differ = (u > 0.05) != (d > 0.05);
        if differ {
            window.push(v);
            assert!(u > 0.05 && d < 1e-3, "vb {v}: up {u}, down {d}");
            assert!(
                v > hopf && v < fold,
                "vb {v} hysteretic outside [{hopf}, {fold}]"
            );
        } else if v < hopf {
            assert!(
                u > 0.05 && d > 0.05,
                "vb {v} below (v_bo)_h: up {u}, down {d}"
            );
        } else if v > fold {
            assert!(
                u < 1e-3 && d < 1e-3,
                "vb {v} above the fold: up {u}, down {d}"
            );
        }
    }
    assert!(
        window.len() >= 2,
        "the window is seen by the simulations: {window:?}"
    );
}

/// Above the generalized Hopf gain (kc1 = 9 at t1 = 0.75, supercritical) the branch from the
/// upper Hopf point has no fold: one `no_fold` row that says so (exit 1, as for any non-ok
/// row), and the Hopf curve is still written, supercritical at every sample.
#[test]
fn no_fold_above_the_generalized_hopf_gain_is_a_status_row_with_the_hopf_curve() {
    let d = scratch("fold-curve-no-fold");
    let cfg = write_config(
        &d,
        "c.toml",
        "kind = \"fold_curve\"\n[params]\nt1 = 0.75\nkc1 = 9.0\n[fold_curve]\n\
         range = [0.1, 0.6]\nintervals = 20\ncurve_range = [8.5, 9.5]\nhopf_samples = 3\n",
    );
    let out = d.join("out");
    let o = stickslip(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let t = read(&out);
    assert_eq!(t.rows.len(), 1);
    let (st, msg) = (t.col("status"), t.col("message"));
    assert_eq!(t.rows[0][st], "no_fold");
    assert!(
        t.rows[0][msg].contains("no fold of cycles"),
        "{:?}",
        t.rows[0]
    );
    let h = read(&out.join("hopf_points"));
    assert_eq!(h.rows.len(), 3);
    let c = h.col("criticality");
    assert!(
        h.rows.iter().all(|r| r[c] == "supercritical"),
        "{:?}",
        h.rows
    );
}
