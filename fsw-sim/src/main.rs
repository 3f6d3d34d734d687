//! `fsw-sim`: the host program of the VIP strut-failure study.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use fsw_sim::analysis::modes::BusMode;
use fsw_sim::failures::FailureSpec;

/// Simulator and analyses of a satellite whose CMGs sit on a Stewart vibration
/// isolation platform, with fractured and stuck struts.
#[derive(Parser)]
#[command(name = "fsw-sim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Linearised modes about the reference pose for a failure set.
    Modes {
        /// Configuration file (e.g. config/vip-reference.toml).
        config: PathBuf,
        /// A failed strut, KIND:STRUT with KIND `fractured` or `stuck` (repeatable).
        #[arg(long = "fail", value_name = "KIND:STRUT")]
        fail: Vec<FailureSpec>,
        /// Bus free-floating or held fixed.
        #[arg(long, value_enum, default_value = "free")]
        bus: BusMode,
        /// Strut fidelity.
        #[arg(long = "strut-model", value_parser = ["massless", "two-piece"], default_value = "massless")]
        strut_model: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Runs a scenario (plant and flight software in one process) and writes
    /// timeseries.csv, summary.json, plots and report.md.
    Run {
        /// Scenario file (e.g. scenarios/nominal.toml).
        scenario: PathBuf,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measures the closed-loop speed (simulated seconds per wall second) of a
    /// scenario for each strut model, without writing outputs.
    Bench {
        /// Scenario file.
        scenario: PathBuf,
        /// Runs per strut model (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
    /// Puts several runs side by side: a table and overlaid plots.
    Compare {
        /// Run directories written by `fsw-sim run`.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write compare.md and the plots (default: out/compare).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Modes { config, fail, bus, strut_model, json } => fsw_sim::commands::modes(&config, &fail, bus, &strut_model, json),
        Command::Run { scenario, out } => fsw_sim::commands::run(&scenario, out.as_deref()),
        Command::Bench { scenario, repeat } => fsw_sim::commands::bench(&scenario, repeat),
        Command::Compare { dirs, out } => fsw_sim::commands::compare(&dirs, out.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
