//! The `host` binary: see `host --help`.

use clap::Parser;
use polypack_host::cli::{Cli, Command};
use polypack_host::scene::{
    class_diameters, min_class_counts, np_min, InputError, CLASSES, MIN_PER_CLASS,
};
use polypack_host::spec;
use polypack_host::sweep::{Sweep, SweepError};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Table1 => {
            println!("alpha,classes,min_per_class,np_min");
            for alpha in 1..=5 {
                let a = alpha as f64;
                let classes = if alpha == 1 { 1 } else { CLASSES };
                let min = np_min(a).map_or("-".to_string(), |n| n.to_string());
                debug_assert_eq!(class_diameters(a).len(), min_class_counts(a).len());
                println!("{alpha},{classes},{MIN_PER_CLASS},{min}");
            }
            Ok(())
        }
        Command::Run {
            alpha,
            seed,
            common,
        } => {
            let jobs = vec![common.config(alpha, seed)];
            run(
                Sweep {
                    jobs,
                    out: common.out.clone(),
                    force: common.force,
                    quiet: common.quiet,
                },
                common.threads,
            )
        }
        Command::Sweep {
            alpha,
            seeds,
            common,
        } => (|| {
            let alphas = spec::alphas(&alpha)?;
            let seeds = spec::seeds(&seeds)?;
            let mut jobs = Vec::new();
            for &a in &alphas {
                for &s in &seeds {
                    jobs.push(common.config(a, s));
                }
            }
            Ok(Sweep {
                jobs,
                out: common.out.clone(),
                force: common.force,
                quiet: common.quiet,
            })
        })()
        .map_err(SweepError::Input)
        .and_then(|s| run(s, common.threads)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(SweepError::Input(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(SweepError::Run(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn run(sweep: Sweep, threads: usize) -> Result<(), SweepError> {
    if threads == 0 {
        return Err(SweepError::Input(InputError(
            "--threads = 0 is not allowed: must be at least 1".into(),
        )));
    }
    let rows = sweep.run_parallel(threads)?;
    println!("{}", polypack_host::report::SUMMARY_HEADER.join(","));
    for r in rows {
        println!("{}", r.join(","));
    }
    Ok(())
}
