//! A table of bad configs: each gives exit 2 and a message naming the file, line and key.

use crate::util::*;

/// `check(config text, line of the error, key path, words the message must contain)`.
fn check(dir: &std::path::Path, k: usize, text: &str, line: usize, path: &str, words: &str) {
    let cfg = write_config(dir, &format!("bad{k}.toml"), text);
    let c = cfg.to_str().unwrap();
    for cmd in ["plan", "run"] {
        let out = dir.join(format!("out{k}"));
        let o = stickslip(
            &[cmd, c, "--out", out.to_str().unwrap()][..if cmd == "plan" { 2 } else { 4 }],
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd} {text:?}: {e}");
        let at = format!("{c}:{line}:");
        assert!(e.contains(&at), "{text:?}: expected {at} in {e}");
        assert!(e.contains(path), "{text:?}: expected key {path} in {e}");
        assert!(e.contains(words), "{text:?}: expected {words:?} in {e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(
            !out.exists() || super::util::parts(&out).is_empty(),
            "no job ran"
        );
    }
}

#[test]
fn bad_configs_exit_2_naming_the_line() {
    let d = scratch("bad");
    let cases: &[(&str, usize, &str, &str)] = &[
        (
            "kind = \"eigen\"\nfoo = 1\n",
            2,
            "foo",
            "unknown field `foo`",
        ),
        ("kind = \"eigenvalues\"\n", 1, "kind", "allowed are"),
        (
            "kind = \"eigen\"\n[params]\nkc2 = 1.0\n",
            3,
            "params.kc2",
            "unknown field `kc2`",
        ),
        (
            "kind = \"eigen\"\n[params]\nvb = -0.1\n",
            3,
            "params.vb",
            "in [1e-12, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[params]\nsigma1 = 1e300\n",
            3,
            "params.sigma1",
            "in [0, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[params]\nvs = 1e-300\n",
            3,
            "params.vs",
            "in [1e-12, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[grid]\nt1 = [0.0, 1e-20, 1.0]\n",
            3,
            "grid.t1",
            "0 (no delay) or in [1e-12, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[grid]\nt1 = { linspace = [0, 1.5e-12, 3] }\n",
            3,
            "grid.t1",
            "value 0.00000000000075 (value 2 of the linspace) is out of range: `t1` must be 0 (no delay) or in [1e-12, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[grid]\nt1 = { linspace = [2.5e-12, 0, 4] }\n",
            3,
            "grid.t1",
            "(value 3 of the linspace) is out of range",
        ),
        (
            "kind = \"eigen\"\n[params]\nt1 = nan\n",
            3,
            "params.t1",
            "NaN is out of range: `t1` must be 0 (no delay) or in [1e-12, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[params]\nkc1 = \"big\"\n",
            3,
            "params.kc1",
            "expected a number",
        ),
        (
            "kind = \"eigen\"\n[grid]\nkc1 = []\n",
            3,
            "grid.kc1",
            "empty axis",
        ),
        (
            "kind = \"eigen\"\n[grid]\n\nxi = [0.1, -1]\n",
            4,
            "grid.xi",
            "in [0, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[grid]\nkc1 = { linspace = [0, 1] }\n",
            3,
            "grid.kc1",
            "[a, b, n]",
        ),
        (
            "kind = \"eigen\"\n[grid]\nkc1 = { linspace = [0, 1, 0] }\n",
            3,
            "grid.kc1",
            "n must be an integer >= 1",
        ),
        (
            "kind = \"eigen\"\n[grid]\nvs = { logspace = [-3, 0, 4] }\n",
            3,
            "grid.vs",
            "value -3 is out of range: `vs` must be in [1e-12, 1e12]",
        ),
        (
            "kind = \"eigen\"\n[grid]\nkc1 = { range = [0, 1, 3] }\n",
            3,
            "grid.kc1",
            "linspace",
        ),
        (
            "kind = \"eigen\"\n[grid]\nkc1 = \"1..3\"\n",
            3,
            "grid.kc1",
            "found string",
        ),
        (
            "kind = \"eigen\"\n[[grid.zip]]\nkc1 = [1, 2]\nt1 = [0.5, 0.6, 0.7]\n",
            4,
            "grid.zip[0].t1",
            "equal lengths",
        ),
        (
            "kind = \"eigen\"\n[grid]\nkc1 = [1, 2]\n[[grid.zip]]\nkc1 = [1, 2]\n",
            5,
            "grid.zip[0].kc1",
            "already varied",
        ),
        (
            "kind = \"eigen\"\n[eigen]\nnodes = 1\n",
            3,
            "eigen.nodes",
            "[2, 10000]",
        ),
        (
            "kind = \"eigen\"\n[eigen]\nnodes = 10.5\n",
            3,
            "eigen.nodes",
            "expected an integer",
        ),
        (
            "kind = \"eigen\"\n[simulate]\nt_end = 10\n",
            2,
            "simulate",
            "used only by kind",
        ),
        (
            "kind = \"critical_velocity\"\n[grid]\nvb = [0.1, 0.2]\n",
            3,
            "grid.vb",
            "cannot be a grid axis",
        ),
        (
            "kind = \"critical_velocity\"\n[critical_velocity]\nvb_min = 0.5\nvb_max = 0.2\n",
            4,
            "critical_velocity.vb_max",
            "must be > vb_min",
        ),
        (
            "kind = \"critical_velocity\"\n[critical_velocity]\nvb_max = 2e12\n",
            3,
            "critical_velocity.vb_max",
            "2000000000000 is not allowed: must be > vb_min and in [1e-12, 1e12]",
        ),
        (
            "kind = \"hopf_curve\"\n[grid]\nt1 = [1, 2]\n",
            3,
            "grid.t1",
            "(t1, kc1) plane",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nt_end = 10\nsettle = 20\n",
            4,
            "simulate.settle",
            "< t_end",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nt_end = 10\noutput_interval = 100\n",
            4,
            "simulate.output_interval",
            "100 is longer than the run: must be <= t_end = 10",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nmethod = \"euler\"\n",
            3,
            "simulate.method",
            "\"rosenbrock\"",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nperturbation = [0.1]\n",
            3,
            "simulate.perturbation",
            "three",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nt_end = 100\n[[simulate.schedule]]\nt = 50\nkc1 = 1\n[[simulate.schedule]]\nt = 20\nkc1 = 2\n",
            8,
            "simulate.schedule[1].t",
            "sorted by time",
        ),
        (
            "kind = \"simulate\"\n[[simulate.schedule]]\nt = 5\nfoo = 1\n",
            4,
            "simulate.schedule[0].foo",
            "unknown field `foo`",
        ),
        (
            "kind = \"continuation\"\n",
            1,
            "continuation",
            "needs a [continuation] section",
        ),
        (
            "kind = \"continuation\"\n[continuation]\nparam = \"speed\"\nvalues = [1, 2]\n",
            3,
            "continuation.param",
            "unknown parameter",
        ),
        (
            "kind = \"continuation\"\n[continuation]\nparam = \"vb\"\nvalues = [0.3, 0.2]\n",
            4,
            "continuation.values",
            "strictly increasing",
        ),
        (
            "kind = \"continuation\"\n[grid]\nvb = [0.1]\n[continuation]\nparam = \"vb\"\nvalues = [0.1, 0.2]\n",
            3,
            "grid.vb",
            "continued parameter",
        ),
        (
            "kind = \"eigen\"\n[output]\nrow_group_rows = 200000\n",
            3,
            "output.row_group_rows",
            "131072",
        ),
        (
            "kind = \"simulate\"\n[[simulate.schedule]]\nt = 5\nkc1 = 1\n[[simulate.schedule]]\nt = 6\nkc9 = 1\n",
            7,
            "simulate.schedule[1].kc9",
            "unknown field `kc9`",
        ),
        (
            "kind = \"eigen\"\n[bogus]\nx = 1\n",
            2,
            "bogus",
            "unknown field `bogus`",
        ),
        (
            "kind = \"eigen\"\n[output]\npart_seconds = 1e30\n",
            3,
            "output.part_seconds",
            "<= 1e9",
        ),
        // a key given twice: the parser's message names it
        (
            "kind = \"eigen\"\n[params]\nkc1 = 1\nkc1 = 2\n",
            4,
            "<toml>",
            "duplicate key `kc1`",
        ),
        // two changes at one time (the later one silently won)
        (
            "kind = \"simulate\"\n[simulate]\nt_end = 40\n[[simulate.schedule]]\nt = 10\nkc1 = 1\n[[simulate.schedule]]\nt = 10\nkc1 = 2\n",
            8,
            "simulate.schedule[1].t",
            "set every parameter that changes at one time in one change",
        ),
        // an array where a section belongs (serde read it by position: `eigen = [10]` as
        // nodes = 10, `grid = [[0, 1, 2], 0.5]` as the kc1 and t1 axes)
        (
            "kind = \"eigen\"\ngrid = [[0, 1, 2], 0.5]\n",
            2,
            "grid",
            "expected a table",
        ),
        (
            "kind = \"eigen\"\neigen = [10]\n",
            2,
            "eigen",
            "expected a table",
        ),
        (
            "kind = \"critical_velocity\"\n[critical_velocity]\nspectral = [16]\n",
            3,
            "critical_velocity.spectral",
            "expected a table",
        ),
        (
            "kind = \"eigen\"\n[grid]\nzip = [[0.1, 0.2]]\n",
            3,
            "grid.zip[0]",
            "expected a table",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nschedule = [1, 2]\n",
            3,
            "simulate.schedule[0]",
            "expected a table",
        ),
        // spectral tolerances beyond what Newton reaches in double precision, or so loose
        // that unstable points came out stable with status ok
        (
            "kind = \"eigen\"\n[eigen]\ntol = 1e-16\n",
            3,
            "eigen.tol",
            "in [1e-12, 1e-4]",
        ),
        (
            "kind = \"critical_velocity\"\n[critical_velocity.spectral]\ntol = 1\n",
            3,
            "critical_velocity.spectral.tol",
            "in [1e-12, 1e-4]",
        ),
        // integration tolerances that accept errors of the solution's size
        (
            "kind = \"simulate\"\n[simulate]\nrtol = 1e3\n",
            3,
            "simulate.rtol",
            "in [1e-14, 0.01]",
        ),
        (
            "kind = \"simulate\"\n[simulate]\natol = 0.5\n",
            3,
            "simulate.atol",
            "<= 0.01",
        ),
        (
            "kind = \"hopf_curve\"\n[hopf_curve]\nkc1_max = -1\n",
            3,
            "hopf_curve.kc1_max",
            "> 0",
        ),
        (
            "kind = \"hopf_curve\"\n[hopf_curve]\nsamples = 10000000\n",
            3,
            "hopf_curve.samples",
            "[2, 100000]",
        ),
        (
            "kind = \"simulate\"\n[simulate]\nt_end = 40\nsettle = 10\nsegment_settle = 30\n[[simulate.schedule]]\nt = 20\nkc1 = 2\n",
            5,
            "simulate.segment_settle",
            "shortest stretch",
        ),
        (
            "kind = \"continuation\"\n[[simulate.schedule]]\nt = 5\nvb = 0.3\n[continuation]\nparam = \"vb\"\nvalues = [0.1, 0.2]\n",
            4,
            "simulate.schedule[0].vb",
            "continued parameter",
        ),
        (
            "kind = \"fold_curve\"\n[fold_curve]\nparam = \"vb\"\ncurve_param = \"vb\"\n",
            4,
            "fold_curve.curve_param",
            "must differ",
        ),
        (
            "kind = \"fold_curve\"\n[fold_curve]\ncurve_param = \"t1\"\n",
            2,
            "fold_curve.curve_range",
            "missing",
        ),
        (
            "kind = \"fold_curve\"\n[fold_curve]\ncurve_param = \"t1\"\ncurve_range = [0.0, 0.5]\n",
            4,
            "fold_curve.curve_range",
            "the low end 0 is not allowed: a curve continued in t1 needs t1 > 0",
        ),
        (
            "kind = \"periodic_orbit\"\n[periodic_orbit]\nrange = [0.0, 1.0]\n",
            3,
            "periodic_orbit.range",
            "0 is not allowed: must be inside the parameter's allowed range (`vb` allows in [1e-12, 1e12])",
        ),
        (
            "kind = \"periodic_orbit\"\n[periodic_orbit]\nparam = \"t1\"\nrange = [0.0, 2.0]\n",
            4,
            "periodic_orbit.range",
            "must be > 0 (a branch continued in t1 needs a positive delay)",
        ),
        (
            "kind = \"fold_curve\"\n[fold_curve]\ncurve_range = [4.0, inf]\n",
            3,
            "fold_curve.curve_range",
            "finite",
        ),
        (
            "kind = \"fold_curve\"\n[grid]\nkc1 = [1, 2]\n",
            3,
            "grid.kc1",
            "continued",
        ),
        (
            "kind = \"fold_curve\"\n[fold_curve]\nhopf_samples = 1\n",
            3,
            "fold_curve.hopf_samples",
            "[2, 10000]",
        ),
        (
            "kind = \"fold_curve\"\n[fold_curve]\nstep = 0.02\ncurve_step_max = 0.01\n",
            4,
            "fold_curve.curve_step_max",
            "≥ `step` (0.02)",
        ),
        (
            "kind = \"periodic_orbit\"\n[periodic_orbit]\nparam = \"vb\"\nrange = [0.05, 0.6]\npredictor_target = 0\n",
            5,
            "periodic_orbit.predictor_target",
            "> 0",
        ),
        ("kind = \"eigen\"\n[grid\nkc1 = 1\n", 2, "<toml>", ""),
    ];
    for (k, (text, line, path, words)) in cases.iter().enumerate() {
        check(&d, k, text, *line, path, words);
    }
}

#[test]
fn bad_usage_exits_2() {
    let cfg = root().join("configs/smoke/eigen.toml");
    let c = cfg.to_str().unwrap();
    for args in [
        vec!["run"],
        vec!["run", c, "--shard", "3/3"],
        vec!["run", c, "--shard", "x"],
        vec!["run", c, "--threads", "0"],
        // (100 000 threads sat for seconds before failing to start)
        vec!["run", c, "--threads", "100000"],
        vec!["frobnicate"],
        vec!["run", "/nonexistent/config.toml"],
        vec!["inspect", "/nonexistent/dir"],
    ] {
        let o = stickslip(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["plan", "--help"],
        vec!["inspect", "--help"],
    ] {
        let o = stickslip(&args);
        assert_eq!(o.status.code(), Some(0));
        assert!(stdout(&o).contains("Usage"));
    }
}

/// A reader that stops early (`stickslip plan CONFIG | head -1`) is not an error: the binary
/// exits 0 quietly instead of panicking on the broken pipe.
#[test]
fn closed_stdout_is_a_quiet_exit() {
    let cfg = root().join("configs/fig5.toml");
    let mut child = std::process::Command::new(BIN)
        .args(["plan", cfg.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before the first line
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(o.status.code(), Some(0), "{e}");
}

/// Two configs of one file stem in one `run` would write one dataset directory: refused before
/// any job runs (the first one's dataset was written, then the second refused).
#[test]
fn configs_of_one_stem_are_refused_before_any_runs() {
    let d = scratch("same_stem");
    std::fs::create_dir_all(d.join("a")).unwrap();
    std::fs::create_dir_all(d.join("b")).unwrap();
    let a = write_config(&d.join("a"), "sweep.toml", "kind = \"points\"\n");
    let b = write_config(&d.join("b"), "sweep.toml", "kind = \"eigen\"\n");
    let out = d.join("out");
    let o = stickslip(&[
        "run",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("would both write"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written");
}
