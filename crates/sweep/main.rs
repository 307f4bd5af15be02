//! The `stickslip` binary. The sweep runner fills this in (issue: sweep runner); until then
//! it only says so.
fn main() {
    eprintln!("stickslip: the sweep runner is not built yet; see README.md");
    std::process::exit(2);
}
