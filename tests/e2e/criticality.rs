//! The `criticality` kind end to end: the smoke config, the sign change of `l1` at the paper's
//! gains (t1 = 0.75), and agreement with `critical_velocity` on where the Hopf points are.

use crate::util::*;

const COLUMNS: [&str; 8] = [
    "vb_crit",
    "omega",
    "l1",
    "l1_scale",
    "amplitude_coeff",
    "dre_lambda_dvb",
    "criticality",
    "hopf",
];

/// Run `text` as a config in a scratch directory; the dataset read back.
fn run(name: &str, text: &str) -> Table {
    let d = scratch(name);
    let cfg = write_config(&d, "c.toml", text);
    let out = d.join("out");
    let o = stickslip(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    read(&out)
}

/// `(vb_crit, l1, l1_scale, criticality)` of the upper Hopf point (largest vb_crit) of each job.
fn upper_points(t: &Table) -> Vec<(u64, f64, f64, f64, String)> {
    let (v, l, s, c, b) = (
        t.col("vb_crit"),
        t.col("l1"),
        t.col("l1_scale"),
        t.col("criticality"),
        t.col("hopf"),
    );
    let ids = t.job_ids();
    let mut out: Vec<(u64, f64, f64, f64, String)> = Vec::new();
    for (r, id) in t.rows.iter().zip(ids) {
        if r[b] != "upper" {
            continue;
        }
        let row = (
            id,
            r[v].parse().unwrap(),
            r[l].parse().unwrap(),
            r[s].parse().unwrap(),
            r[c].clone(),
        );
        match out.last_mut() {
            Some(last) if last.0 == id => {
                if row.1 > last.1 {
                    *last = row;
                }
            }
            _ => out.push(row),
        }
    }
    out
}

#[test]
fn smoke_config_runs_and_reads_back() {
    let out = scratch("smoke-criticality");
    let cfg = root().join("configs/smoke/criticality.toml");
    let o = stickslip(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = read(&out);
    for c in COLUMNS
        .iter()
        .chain(&["job_id", "kc1", "t1", "status", "message"])
    {
        t.col(c);
    }
    let ids = t.job_ids();
    assert_eq!(
        ids.iter().collect::<std::collections::BTreeSet<_>>().len(),
        4,
        "every job has a row: {:?}",
        t.rows
    );
    let (c, st) = (t.col("criticality"), t.col("status"));
    for r in &t.rows {
        assert_eq!(r[st], "ok", "{r:?}");
        assert!(
            ["subcritical", "supercritical", "degenerate", "null"].contains(&r[c].as_str()),
            "{r:?}"
        );
    }
    // jobs (kc1, t1) = (0, .5), (0, .75), (9, .5), (9, .75): the uncontrolled upper point is
    // subcritical; kc1 = 9 is supercritical at t1 = 0.75 (kc1* = 7.40), not yet at 0.5 (10.01)
    let up = upper_points(&t);
    assert_eq!(up.len(), 4, "{:?}", t.rows);
    let labels: Vec<&str> = up.iter().map(|u| u.4.as_str()).collect();
    assert_eq!(
        labels,
        ["subcritical", "subcritical", "subcritical", "supercritical"]
    );
}

/// t1 = 0.75: `l1` of the upper point is ≈ +15.15 at kc1 = 0 (docs/perf/criticality.md,
/// continued upper point), changes sign between the paper's gains 7 and 8 (+4.0 → −6.7), and
/// stays negative at 9; the sign agrees with the `criticality` label everywhere.
#[test]
fn upper_point_changes_sign_between_the_papers_gains() {
    let t = run(
        "criticality-gains",
        "kind = \"criticality\"\n[params]\nt1 = 0.75\n[grid]\nkc1 = [0, 7, 8, 9]\n\
         [criticality]\nvb_min = 0.02\nvb_max = 0.5\npoints = 40\n",
    );
    let up = upper_points(&t);
    assert_eq!(up.len(), 4, "{:?}", t.rows);
    let l1: Vec<f64> = up.iter().map(|u| u.2).collect();
    let labels: Vec<&str> = up.iter().map(|u| u.4.as_str()).collect();
    assert_eq!(
        labels,
        [
            "subcritical",
            "subcritical",
            "supercritical",
            "supercritical"
        ],
        "{l1:?}"
    );
    // kc1 = 0: the uncontrolled coefficient (docs: +15.149, l1_scale 15.3); 1e-3 relative
    // covers the vb tolerance 1e-10 of the located point many times over
    assert!((l1[0] - 15.149).abs() < 1e-3 * up[0].3.max(15.0), "{l1:?}");
    assert!(l1[1] > 0.0 && l1[2] < 0.0 && l1[3] < l1[2], "{l1:?}");
    // the upper point moves down in vb as the gain grows (0.2106, 0.1481, 0.1420, 0.1359)
    assert!(up.windows(2).all(|w| w[1].1 < w[0].1), "{up:?}");
}

/// Independent route through the datasets: the Hopf points of `criticality` are exactly
/// those of `critical_velocity` at the same settings, with `hopf` = upper ⇔ stabilising.
#[test]
fn hopf_points_agree_with_critical_velocity() {
    let search = "vb_min = 0.01\nvb_max = 0.6\npoints = 40\n";
    let a = run(
        "criticality-route-a",
        &format!(
            "kind = \"criticality\"\n[params]\nt1 = 1.5\n[grid]\nkc1 = [2, 6]\n[criticality]\n{search}"
        ),
    );
    let b = run(
        "criticality-route-b",
        &format!(
            "kind = \"critical_velocity\"\n[params]\nt1 = 1.5\n[grid]\nkc1 = [2, 6]\n[critical_velocity]\n{search}"
        ),
    );
    assert_eq!(a.rows.len(), b.rows.len(), "{:?}\n{:?}", a.rows, b.rows);
    let (va, br) = (a.col("vb_crit"), a.col("hopf"));
    let (vb, cr) = (b.col("vb_crit"), b.col("crossing"));
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        assert_eq!(ra[va], rb[vb]);
        let want = match rb[cr].as_str() {
            "stabilising" => "upper",
            "destabilising" => "lower",
            _ => "null",
        };
        assert_eq!(ra[br], want);
    }
}

/// Consistency of `l1` with simulation: where the upper Hopf point is subcritical
/// (kc1 = 1, t1 = 0.75: l1 = +20.1 at vb_c = 0.1956) an up-and-down continuation in vb shows
/// hysteresis — above vb_c the up branch keeps the large cycle it brought from below, the down
/// branch (coming from the stable equilibrium at high vb) has none; where it is supercritical
/// (kc1 = 9: l1 = −20.2 at vb_c = 0.1359) both branches agree above vb_c.
#[test]
fn continuation_shows_hysteresis_exactly_where_l1_is_positive() {
    let crit = run(
        "criticality-hysteresis-l1",
        "kind = \"criticality\"\n[params]\nt1 = 0.75\n[grid]\nkc1 = [1, 9]\n\
         [criticality]\nvb_min = 0.02\nvb_max = 0.5\npoints = 40\n",
    );
    let up = upper_points(&crit);
    assert_eq!(
        (up[0].4.as_str(), up[1].4.as_str()),
        ("subcritical", "supercritical")
    );
    let t = run(
        "criticality-hysteresis-continuation",
        "kind = \"continuation\"\n[params]\nt1 = 0.75\n[grid]\nkc1 = [1, 9]\n\
         [simulate]\nt_end = 300.0\nsettle = 200.0\n\
         [continuation]\nparam = \"vb\"\nvalues = [0.12, 0.15, 0.18, 0.2, 0.22, 0.25, 0.28, 0.3, 0.4, 0.5]\n",
    );
    let (kc1, vb, dir, amp, st) = (
        t.col("kc1"),
        t.col("vb"),
        t.col("direction"),
        t.col("amplitude"),
        t.col("status"),
    );
    let amplitude = |k: &str, v: &str, d: &str| -> f64 {
        let r = t
            .rows
            .iter()
            .find(|r| {
                r[kc1].parse::<f64>().unwrap() == k.parse::<f64>().unwrap()
                    && (r[vb].parse::<f64>().unwrap() - v.parse::<f64>().unwrap()).abs() < 1e-12
                    && r[dir] == d
            })
            .unwrap_or_else(|| panic!("no row kc1 {k} vb {v} {d}: {:?}", t.rows));
        assert_eq!(r[st], "ok", "{r:?}");
        r[amp].parse().unwrap()
    };
    for v in ["0.25", "0.3"] {
        // kc1 = 1, subcritical: large stick-slip cycle going up, equilibrium coming down
        let (u, d) = (amplitude("1", v, "up"), amplitude("1", v, "down"));
        assert!(u > 0.05 && d < 1e-3, "kc1 1, vb {v}: up {u}, down {d}");
        // kc1 = 9, supercritical: above vb_c = 0.136 the equilibrium is the only attractor
        let (u, d) = (amplitude("9", v, "up"), amplitude("9", v, "down"));
        assert!(u < 1e-3 && d < 1e-3, "kc1 9, vb {v}: up {u}, down {d}");
    }
}

/// The bistable window just above a subcritical upper Hopf point shrinks with l1 but is still
/// there at kc1 = 5 (t1 = 0.75: vb_c = 0.1610, l1 = +18.0), where a continuation in steps of
/// 0.01 misses it: with steps of 0.002 the up branch keeps a finite cycle (amplitude ≈ 0.1) up
/// to vb = 0.167, the down branch sits on the equilibrium there; below vb_c both oscillate,
/// far above both rest.
#[test]
fn narrow_hysteresis_window_at_kc1_5() {
    let crit = run(
        "criticality-window-l1",
        "kind = \"criticality\"\n[params]\nt1 = 0.75\n[grid]\nkc1 = [5]\n\
         [criticality]\nvb_min = 0.02\nvb_max = 0.5\npoints = 40\n",
    );
    let up = upper_points(&crit);
    assert_eq!(up[0].4, "subcritical");
    let t = run(
        "criticality-window-continuation",
        "kind = \"continuation\"\n[params]\nt1 = 0.75\n[grid]\nkc1 = [5]\n\
         [simulate]\nt_end = 600.0\nsettle = 450.0\n\
         [continuation]\nparam = \"vb\"\nvalues = [0.15, 0.158, 0.163, 0.165, 0.167, 0.175]\n",
    );
    let (vb, dir, amp, st) = (
        t.col("vb"),
        t.col("direction"),
        t.col("amplitude"),
        t.col("status"),
    );
    let amplitude = |v: f64, d: &str| -> f64 {
        let r = t
            .rows
            .iter()
            .find(|r| (r[vb].parse::<f64>().unwrap() - v).abs() < 1e-12 && r[dir] == d)
            .unwrap_or_else(|| panic!("no row vb {v} {d}: {:?}", t.rows));
        assert_eq!(r[st], "ok", "{r:?}");
        r[amp].parse().unwrap()
    };
    for v in [0.15, 0.158] {
        let (u, d) = (amplitude(v, "up"), amplitude(v, "down"));
        assert!(u > 0.05 && d > 0.05, "vb {v} < vb_c: up {u}, down {d}");
    }
    for v in [0.163, 0.165, 0.167] {
        let (u, d) = (amplitude(v, "up"), amplitude(v, "down"));
        assert!(
            u > 0.05 && d < 1e-3,
            "vb {v} in the window: up {u}, down {d}"
        );
    }
    let (u, d) = (amplitude(0.175, "up"), amplitude(0.175, "down"));
    assert!(
        u < 1e-3 && d < 1e-3,
        "vb 0.175 above the fold: up {u}, down {d}"
    );
}

/// The default method through the CLI is Radau (no `method` key: "radau" in every row), and
/// it agrees with `method = "auto"` on four simulations (stick-slip at kc1 = 0, 2; pure slip at
/// 4.2; decay at 9, t1 = 0.75, vb = 0.18): the same classification and amplitudes and periods
/// within 1e-4.
#[test]
fn default_method_is_radau_and_matches_auto() {
    let config = |method: &str| {
        format!(
            "kind = \"simulate\"\n[params]\nt1 = 0.75\nvb = 0.18\n[grid]\nkc1 = [0, 2, 4.2, 9]\n\
             [simulate]\nt_end = 300.0\nsettle = 200.0\nrtol = 1e-8\natol = 1e-10\n{method}"
        )
    };
    let radau = run("simulate-default", &config(""));
    let auto = run("simulate-auto", &config("method = \"auto\"\n"));
    let cols = [
        "status",
        "stick",
        "decayed",
        "amplitude",
        "period",
        "method",
    ];
    let (r, a) = (cols.map(|c| radau.col(c)), cols.map(|c| auto.col(c)));
    assert_eq!(radau.rows.len(), 4);
    for (x, y) in radau.rows.iter().zip(&auto.rows) {
        assert_eq!((&x[r[0]], &y[a[0]]), (&"ok".to_string(), &"ok".to_string()));
        assert_eq!(x[r[5]], "radau");
        assert_eq!((&x[r[1]], &x[r[2]]), (&y[a[1]], &y[a[2]]), "{x:?} vs {y:?}");
        for k in [3, 4] {
            let (u, v) = (x[r[k]].parse::<f64>(), y[a[k]].parse::<f64>());
            if let (Ok(u), Ok(v)) = (u, v) {
                assert!(
                    (u - v).abs() <= 1e-4 * v.abs().max(1e-3),
                    "{}: {u} vs {v}",
                    cols[k]
                );
            } else {
                assert_eq!(x[r[k]], y[a[k]], "{}", cols[k]);
            }
        }
    }
}
