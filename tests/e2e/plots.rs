//! `stickslip plot`: every plottable kind renders from its smoke dataset to PNG and SVG; a
//! dataset of another kind, an empty one, or one with a missing column is refused (exit 2)
//! with a message naming the reason.

use crate::util::*;
use arrow::array::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::path::{Path, PathBuf};

fn smoke(kind: &str) -> PathBuf {
    let out = scratch(&format!("plot-{kind}"));
    let data = out.join("data");
    let cfg = root().join(format!("configs/smoke/{kind}.toml"));
    let o = stickslip(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        data.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.code().unwrap_or(9) <= 1, "{kind}: {}", stderr(&o));
    data
}

fn check_image(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() > 2000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
    if path.extension().unwrap() == "png" {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    } else {
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("<svg"), "{}", path.display());
    }
}

fn plot(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["plot", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    stickslip(&args)
}

#[test]
fn every_kind_renders_png_and_svg() {
    let eigen = smoke("eigen");
    let cv = smoke("critical_velocity");
    for kind in [
        "hopf_curve",
        "critical_velocity",
        "continuation",
        "simulate",
        "eigen",
        "criticality",
        "periodic_orbit",
        "fold_curve",
    ] {
        let data = match kind {
            "eigen" => eigen.clone(),
            "critical_velocity" => cv.clone(),
            k => smoke(k),
        };
        let dir = data.parent().unwrap().to_path_buf();
        // default output: DIR/plot.png
        let o = plot(&data, &[]);
        assert_eq!(o.status.code(), Some(0), "{kind}: {}", stderr(&o));
        check_image(&data.join("plot.png"));
        for ext in ["png", "svg"] {
            let out = dir.join(format!("{kind}.{ext}"));
            let o = plot(&data, &["--out", out.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(0), "{kind}: {}", stderr(&o));
            check_image(&out);
        }
        // with a second dataset where the figure takes one
        let with = match kind {
            "hopf_curve" => Some(&eigen),
            "continuation" => Some(&cv),
            _ => None,
        };
        if let Some(w) = with {
            let out = dir.join(format!("{kind}-with.png"));
            let o = plot(
                &data,
                &[
                    "--with",
                    w.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ],
            );
            assert_eq!(o.status.code(), Some(0), "{kind} --with: {}", stderr(&o));
            check_image(&out);
            // the wrong second dataset is refused
            let o = plot(
                &data,
                &[
                    "--with",
                    data.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ],
            );
            assert_eq!(o.status.code(), Some(2), "{kind} --with itself");
            assert!(
                stderr(&o).contains(&format!("is a `{kind}` dataset")),
                "{}",
                stderr(&o)
            );
        }
    }
}

/// A one-axis `criticality` sweep draws `l1` against kc1; given to a continuation plot with
/// `--with`, it marks each Hopf point sub- or supercritical, and a grid delay that is not the
/// continuation's T₁ is named in the legend (SVG text).
#[test]
fn criticality_lines_and_marks_on_a_continuation() {
    let dir = scratch("plot-criticality-with");
    let run = |name: &str, t1: &str| {
        let cfg = write_config(
            &dir,
            &format!("{name}.toml"),
            &format!(
                "kind = \"criticality\"\n[params]\nt1 = {t1}\n[grid]\nkc1 = [1, 9]\n\
                 [criticality]\nvb_min = 0.02\nvb_max = 0.5\npoints = 16\ntol = 1e-8\n\
                 [criticality.spectral]\nnodes = 16\n"
            ),
        );
        let out = dir.join(name);
        let o = stickslip(&[
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        out
    };
    let same = run("crit-same", "0.75");
    let off = run("crit-off", "0.74");
    let line = dir.join("line.svg");
    let o = plot(&same, &["--out", line.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&line).unwrap();
    assert!(
        text.contains("K_c1 (gain)") && text.contains("upper (v_bo)_h"),
        "{text}"
    );
    let cont = smoke("continuation"); // kc1 = 1, 9 at t1 = 0.75
    for (with, want, not) in [
        (&same, "Hopf point, supercritical", "≠"),
        (&off, "at T₁ = 0.74 ≠ 0.75", "Hopf point (linear"),
    ] {
        let out = dir.join("cont.svg");
        let o = plot(
            &cont,
            &[
                "--with",
                with.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains(want), "no `{want}` in the legend");
        assert!(!text.contains(not), "`{not}` in the legend");
        // kc1 = 1 at t1 = 0.75 is subcritical (l1 = +20.1), kc1 = 9 supercritical
        assert!(text.contains("subcritical"), "no subcritical mark");
    }
}

/// Rewrite every part of `dir` into `to` without `column`, keeping the footer metadata.
fn drop_column(dir: &Path, to: &Path, column: &str) {
    std::fs::create_dir_all(to).unwrap();
    for p in parts(dir) {
        let f = std::fs::File::open(&p).unwrap();
        let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
        let kv: Vec<KeyValue> = b
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .cloned()
            .unwrap_or_default()
            .into_iter()
            .filter(|k| k.key.starts_with("stickslip."))
            .collect();
        let batches: Vec<RecordBatch> = b.build().unwrap().map(|r| r.unwrap()).collect();
        let keep: Vec<usize> = (0..batches[0].num_columns())
            .filter(|&i| batches[0].schema().field(i).name() != column)
            .collect();
        let schema = std::sync::Arc::new(batches[0].schema().project(&keep).unwrap());
        let out = std::fs::File::create(to.join(p.file_name().unwrap())).unwrap();
        let props = WriterProperties::builder()
            .set_key_value_metadata(Some(kv))
            .build();
        let mut w = ArrowWriter::try_new(out, schema, Some(props)).unwrap();
        for batch in &batches {
            w.write(&batch.project(&keep).unwrap()).unwrap();
        }
        w.close().unwrap();
    }
}

#[test]
fn unplottable_datasets_exit_2_with_the_reason() {
    let dir = scratch("plot-refused");
    // a kind without a figure
    let cfg = write_config(
        &dir,
        "points.toml",
        "kind = \"points\"\n[grid]\nkc1 = [0, 1]\n",
    );
    let pts = dir.join("points");
    let o = stickslip(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        pts.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = plot(&pts, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("kind `points`"), "{}", stderr(&o));
    // an empty dataset
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = plot(&empty, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("empty dataset"), "{}", stderr(&o));
    // a missing column
    let eig = dir.join("eigen");
    let cfg = root().join("configs/smoke/eigen.toml");
    let o = stickslip(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        eig.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.code().unwrap_or(9) <= 1, "{}", stderr(&o));
    let cut = dir.join("eigen-no-re1");
    drop_column(&eig, &cut, "re1");
    let o = plot(&cut, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("missing column `re1`"),
        "{}",
        stderr(&o)
    );
    // the untouched copy plots (the cut is what fails)
    assert_eq!(plot(&eig, &[]).status.code(), Some(0));
}
