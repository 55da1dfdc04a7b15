//! The `specula` command: parse the arguments, call the library, report errors on one line.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = match cli::Args::try_parse() {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => e.exit(), // --help and --version
        Err(e) => {
            // clap's first line names the argument and the problem; the usage that
            // follows it would break the one-line rule for errors.
            let message = e.to_string();
            eprintln!(
                "{}",
                message.lines().next().unwrap_or("error: invalid arguments")
            );
            return std::process::ExitCode::from(2);
        }
    };
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", cli::error_message(&e).replace('\n', " "));
            std::process::ExitCode::FAILURE
        }
    }
}
