//! The `ambfdi` binary: everything is in [`ambfdi_cli`].

fn main() -> std::process::ExitCode {
    ambfdi_cli::cli::main()
}
