//! The `specula` command: parse the arguments, call the library, report errors on one line.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    // Usage errors print whole, as clap words them (the argument, what is wrong, a
    // suggestion or the valid values, the usage line), and exit 2; the one-line rule is
    // for errors of the run itself.
    let args = cli::Args::parse();
    // Ctrl-C and `kill` leave no temporary file behind, and a write past `ulimit -f` is
    // an error message rather than a SIGXFSZ.
    if let Err(e) = specula::output::clean_up_on_signals() {
        eprintln!("warning: cannot handle signals: {e}");
    }
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", cli::error_message(&e).replace('\n', " "));
            std::process::ExitCode::FAILURE
        }
    }
}
