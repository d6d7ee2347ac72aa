//! `quicksand`: the command line.

mod bench;
mod check;
mod log;
mod ranks;
mod run;
mod validate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{ArgAction, Parser, Subcommand};

/// Pore-scale simulation of earthquake-induced liquefaction: lattice Boltzmann pore fluid and
/// discrete element grains.
#[derive(Parser)]
#[command(name = "quicksand", version, about)]
struct Cli {
    /// Print only errors on stderr (run.log still gets everything).
    #[arg(long, short, global = true)]
    quiet: bool,
    /// More detail on stderr and in run.log: -v debug, -vv trace.
    #[arg(long, short, global = true, action = ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scenario without running it: every problem at once, the derived quantities in
    /// physical and lattice units, warnings and a cost estimate. Exit status 0 runnable, 1
    /// warnings under --strict, 2 invalid.
    Check {
        /// Scenario file (TOML). Without it, the embedded default is checked.
        scenario: Option<PathBuf>,
        /// Exit with status 1 when there are warnings.
        #[arg(long)]
        strict: bool,
        /// Also write the report as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Do not calibrate the lattice throughput when no benchmark is cached (no wall-time
        /// estimate then).
        #[arg(long)]
        no_calibrate: bool,
        /// Also estimate the run on this many MPI ranks: each rank's z-planes, memory and halo
        /// traffic (docs/parallel.md).
        #[arg(long, value_name = "N")]
        ranks: Option<usize>,
        /// Print the scenario reference (docs/scenario.md, generated from the schema) and exit.
        #[arg(long)]
        reference: bool,
    },
    /// Run a scenario (the embedded default when no file is given). The scenario is checked
    /// first, as by `quicksand check`, and refused before anything is allocated or written.
    Run {
        /// Scenario file (TOML). Without it, the embedded default runs.
        scenario: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "quicksand-out")]
        out: PathBuf,
        /// Write into an output folder that already exists.
        #[arg(long)]
        force: bool,
        /// Seconds between progress lines when stderr is not a terminal (on a terminal a
        /// progress bar is drawn instead).
        #[arg(long, default_value_t = run::DEFAULT_PROGRESS_EVERY_S)]
        progress_every_s: f64,
        /// Continue the run in this output folder from its newest checkpoint, with the scenario
        /// saved there (a scenario file given as well must resolve to the same). SIGINT or
        /// SIGTERM stops a run after writing a checkpoint; a second one stops it at once.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "force"])]
        resume: Option<PathBuf>,
    },
    /// Run the built-in verification cases against their references.
    Validate {
        /// Case names (all quick cases when none is given).
        cases: Vec<String>,
        /// Also write the results as a JSON array to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Also write the results as a Markdown table (the docs' validation page).
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// List the cases and exit.
        #[arg(long)]
        list: bool,
        /// Include the long cases.
        #[arg(long)]
        long: bool,
    },
    /// Measure the speed of a solver kernel.
    Bench {
        #[command(subcommand)]
        what: bench::BenchCommand,
    },
}

/// The error and its causes on one line, leaving out a cause its parent already quotes.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

fn main() -> ExitCode {
    // Bad input is reported as an error, never as a panic; should a bug panic all the same,
    // the user gets one line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        eprintln!("error: internal error (a bug in quicksand, please report it): {msg}{at}");
        ranks::Ranks::abort_all();
    }));
    let cli = Cli::parse();
    let verbosity = log::Verbosity {
        quiet: cli.quiet,
        verbose: cli.verbose,
    };
    // A binary without MPI under mpirun would run N independent copies into one folder.
    if let (Some((rank, size)), false) = (ranks::Ranks::launched_with(), ranks::Ranks::has_mpi()) {
        if rank == 0 {
            eprintln!(
                "error: started as one of {size} MPI processes, but this quicksand was built \
                 without MPI: build it with `cargo build --release -p quicksand-cli --features \
                 mpi` (README, \"Several ranks\")"
            );
        }
        return ExitCode::from(check::EXIT_INVALID);
    }
    let ranks = ranks::Ranks::init();
    let comm = ranks.comm();
    ranks.share_cores();
    // Rank 0 logs and reports for all; the others stay silent.
    if comm.rank() == 0 {
        log::init(verbosity);
    }
    let on_ranks = matches!(
        cli.command,
        Command::Run { .. }
            | Command::Bench {
                what: bench::BenchCommand::Coupled { .. }
            }
    );
    if comm.size() > 1 && !on_ranks {
        if comm.rank() == 0 {
            tracing::error!(
                "only `quicksand run` and `quicksand bench coupled` run on several ranks; start \
                 the other commands without mpirun"
            );
        }
        return ExitCode::from(check::EXIT_INVALID);
    }
    let result = match cli.command {
        Command::Check {
            scenario,
            strict,
            json,
            no_calibrate,
            ranks,
            reference,
        } => check::check(check::CheckArgs {
            scenario,
            strict,
            json,
            no_calibrate,
            ranks,
            reference,
        }),
        Command::Run {
            scenario,
            out,
            force,
            progress_every_s,
            resume,
        } => run::run(
            run::RunArgs {
                scenario,
                out,
                force,
                verbosity,
                progress_every_s,
                resume,
            },
            comm,
        ),
        Command::Validate {
            cases,
            json,
            markdown,
            list,
            long,
        } => validate::validate(cases, json, markdown, list, long),
        Command::Bench { what } => bench::bench(what, comm),
    };
    let code = match result {
        Ok(code) => code,
        Err(e) => {
            tracing::error!("{}", error_text(&e));
            ExitCode::from(check::EXIT_INVALID)
        }
    };
    log::close_file();
    code
}
