//! The `host` binary: see `host --help`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let out = polypack_host::cli::execute(std::env::args_os());
    print!("{}", out.stdout);
    eprint!("{}", out.stderr);
    ExitCode::from(out.code)
}
