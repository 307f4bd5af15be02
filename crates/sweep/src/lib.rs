//! # sweep — configs, jobs, parallel execution, Parquet output and the CLI of `stickslip`
//!
//! Filled in by the sweep-runner issue.
