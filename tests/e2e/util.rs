//! Helpers: run the binary, make scratch directories, read datasets back.

use arrow::array::{Array, UInt64Array};
use arrow::util::display::array_value_to_string;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_stickslip");

/// The repository root (configs live there).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, empty scratch directory.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("e2e")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write a config file into `dir`.
pub fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run the binary with `args` (SLURM variables cleared).
pub fn stickslip(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("SLURM_ARRAY_TASK_MIN")
        .output()
        .expect("run stickslip")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Part files of a table directory, by name (= by job range).
pub fn parts(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.retain(|p| {
        let n = p.file_name().unwrap().to_string_lossy();
        n.starts_with("part-") && n.ends_with(".parquet")
    });
    v.sort();
    v
}

/// A table read back: column names and every row rendered as strings, in file order.
#[derive(Debug, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
    pub row_groups_max: usize,
}

impl Table {
    pub fn col(&self, name: &str) -> usize {
        self.columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns))
    }

    pub fn job_ids(&self) -> Vec<u64> {
        let k = self.col("job_id");
        self.rows.iter().map(|r| r[k].parse().unwrap()).collect()
    }
}

/// Read every part of a table directory.
pub fn read(dir: &Path) -> Table {
    let mut columns = Vec::new();
    let mut rows = Vec::new();
    let mut row_groups_max = 0;
    for p in parts(dir) {
        let f = std::fs::File::open(&p).unwrap();
        let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
        for rg in b.metadata().row_groups() {
            row_groups_max = row_groups_max.max(rg.num_rows() as usize);
        }
        columns = b
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        for batch in b.build().unwrap() {
            let batch = batch.unwrap();
            for i in 0..batch.num_rows() {
                rows.push(
                    batch
                        .columns()
                        .iter()
                        .map(|c| {
                            if c.is_null(i) {
                                "null".to_string()
                            } else {
                                array_value_to_string(c, i).unwrap()
                            }
                        })
                        .collect(),
                );
            }
            // job ids are non-decreasing within a part
            let ids = batch
                .column_by_name("job_id")
                .unwrap()
                .as_any()
                .downcast_ref::<UInt64Array>()
                .unwrap();
            assert!(ids.values().windows(2).all(|w| w[0] <= w[1]));
        }
    }
    Table {
        columns,
        rows,
        row_groups_max,
    }
}
