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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Modes { config, fail, bus, strut_model, json } => fsw_sim::commands::modes(&config, &fail, bus, &strut_model, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
