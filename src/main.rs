//! The `ambfdi` command line: arguments are validated, turned into built objects, and handed to
//! the library; all printing and file writing happens here.

mod cli;

fn main() -> std::process::ExitCode {
    match cli::run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
