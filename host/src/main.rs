//! The `rph` command-line tool.

fn main() -> std::process::ExitCode {
    rph_host::cli::main()
}
