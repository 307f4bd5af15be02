//! End-to-end tests of the `stickslip` binary (the debug build, tiny configs).

mod bad_configs;
mod criticality;
mod datasets;
mod digest;
mod fold_curve;
mod plots;
mod runloop;
mod util;
