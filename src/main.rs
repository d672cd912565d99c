//! The `safezones` binary: parses the command line and maps errors to exit codes
//! (0 success, 1 a check failed, 2 a usage or input error), never with a backtrace.

use clap::Parser;

fn main() {
    let cli = safezones::cli::Cli::parse();
    if let Err(err) = safezones::cli::run(cli) {
        let err = anyhow::Error::from(err);
        eprintln!("error: {err:#}");
        std::process::exit(2);
    }
}
