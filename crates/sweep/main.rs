//! The `stickslip` binary: a thin shell over [`sweep::cli`].
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = sweep::cli::Cli::parse();
    match sweep::cli::main_with(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            let code = e.exit_code();
            eprintln!("stickslip: error: {:#}", anyhow::Error::new(e));
            ExitCode::from(code)
        }
    }
}
