//! The `host` binary: see `host --help`.

use std::process::ExitCode;

fn main() -> ExitCode {
    if let Err(e) = polypack_host::protocol::interrupt::install() {
        eprintln!("warning: SIGINT and SIGTERM will end runs without a checkpoint: {e}");
    }
    let out = polypack_host::cli::execute(std::env::args_os());
    print!("{}", out.stdout);
    eprint!("{}", out.stderr);
    ExitCode::from(out.code)
}
