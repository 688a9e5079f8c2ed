//! The `ambfdi` command line: arguments are validated, turned into built objects, and handed to
//! the library; all printing and file writing happens here.

mod cli;

fn main() -> std::process::ExitCode {
    // Behave like other Unix tools when the reader of stdout goes away (`ambfdi ... | head`).
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match cli::run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
