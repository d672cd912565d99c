//! The `safezones` binary: parses the command line and maps errors to exit codes
//! (0 success, 1 a check failed, 2 a usage or input error), never with a backtrace.

use clap::Parser;

fn main() {
    let cli = safezones::cli::Cli::parse();
    match safezones::cli::run(cli) {
        Ok(true) => {}
        Ok(false) => std::process::exit(1),
        Err(err) => {
            // The library's errors carry the whole message (file, key, what is allowed).
            let err = anyhow::Error::from(err);
            eprintln!("error: {err}");
            std::process::exit(2);
        }
    }
}
