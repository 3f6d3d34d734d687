//! `fsw-sim`: the host program of the VIP strut-failure study (the commands are in
//! `fsw_sim::cli`).

use std::process::ExitCode;

use clap::Parser;
use fsw_sim::cli::{Cli, execute};

fn main() -> ExitCode {
    match execute(&Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
