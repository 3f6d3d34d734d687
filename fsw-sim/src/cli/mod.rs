//! The `fsw-sim` command line: [`Cli`] parses it, [`execute`] runs the command. Each
//! file holds a group of commands with their clap arguments and composes the layers
//! below (a `sil` run, say, is an iceoryx2 plant link, the run loop and the outputs).
//!
//! ```text
//!   args.rs       ConfigArgs, ModelArgs (configuration, failures, strut model), declared once
//!   analysis.rs   modes, bode, margins, analyse
//!   run.rs        run, compare, bench, failure-table
//!   sil.rs        sil, node, handshake (software in the loop over iceoryx2)
//!   sil_bench.rs  sil-bench (the link's speed)
//!   pil.rs        pil (processor in the loop: the firmware under QEMU over its UART)
//!   firmware.rs   param-table, dictionary, record (for the onboard build, its ground, its check)
//!   sensors.rs    allan (the Allan deviation of a simulated gyro)
//!   campaign.rs   campaign run, submit, status, merge, report, rerun, bench (Monte Carlo)
//! ```

pub mod analysis;
pub mod args;
pub mod campaign;
pub mod firmware;
pub mod pil;
pub mod run;
pub mod sensors;
pub mod sil;
pub mod sil_bench;

use clap::{Parser, Subcommand};

/// Simulator and analyses of a satellite whose CMGs sit on a Stewart vibration
/// isolation platform, with fractured and stuck struts.
#[derive(Debug, Parser)]
#[command(name = "fsw-sim", version, about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Linearised modes about the reference pose for a failure set.
    Modes(analysis::ModesArgs),
    /// Runs a scenario (plant and flight software in one process) and writes
    /// timeseries.csv, summary.json, plots and report.md.
    Run(run::RunArgs),
    /// Measures the closed-loop speed (simulated seconds per wall second) of a
    /// scenario for each strut model, without writing outputs.
    Bench(run::BenchArgs),
    /// Bode diagram (magnitude and phase) of one input/output pair of the linear model.
    Bode(analysis::BodeArgs),
    /// Gain and phase margins, crossover and closed-loop poles of the baseline attitude
    /// loop through the platform, with a verdict, for a failure set.
    Margins(analysis::MarginsArgs),
    /// The whole frequency-domain study: modes, Bode overlays of nominal vs fractured vs
    /// stuck, margins of all single-strut failures; plots and report.md.
    Analyse(analysis::AnalyseArgs),
    /// Every single-strut failure of a scenario's platform, baseline vs fault-aware
    /// controller: a Markdown table (detection, false alarms, end-stop contacts, pointing).
    FailureTable(run::FailureTableArgs),
    /// Puts several runs side by side: a table and overlaid plots.
    Compare(run::CompareArgs),
    /// Software in the loop: runs a scenario with the flight software in a separate
    /// process over iceoryx2, lockstep (outputs equal `run`'s) or paced in real time.
    Sil(sil::SilArgs),
    /// The flight-software node of a `sil` run (started by the plant, or by hand with
    /// `--node external`).
    Node(sil::NodeArgs),
    /// What the plant of a `sil` run expects in a node's handshake (protocol version,
    /// configuration hash, rates, ticks, struts), for a node written outside this program.
    Handshake(sil::HandshakeArgs),
    /// Measures the link: lockstep ticks per second, real-time round trips, against a
    /// Unix-domain socket carrying the same messages.
    SilBench(sil_bench::SilBenchArgs),
    /// A scenario with the flight software on a Cortex-M4F under QEMU, over its UART
    /// (processor in the loop): the outputs of `run`, plus the board's instructions per tick.
    Pil(pil::PilArgs),
    /// Writes the fault-aware controller's f32 parameters of a configuration as Rust
    /// source (`pub fn params()`), for an onboard build without a configuration reader.
    ParamTable(firmware::ParamTableArgs),
    /// The ground dictionary (wire messages, events with their ids, enumerations) as
    /// JSON, generated from the code (committed as docs/dictionary.json).
    Dictionary(firmware::DictionaryArgs),
    /// Runs a fault-aware scenario and records, per base tick, the sensor frame (f32)
    /// and the f64 controller's command: the stream the firmware checks itself against.
    Record(firmware::RecordArgs),
    /// The overlapping Allan deviation of a simulated gyro at rest, per axis, with its
    /// plot, read against the configured angle random walk and bias instability.
    Allan(sensors::AllanArgs),
    /// Monte Carlo campaigns: dispersed cases and a failure matrix, run locally or on
    /// Slurm, with detection, false-alarm, latency and pointing statistics.
    Campaign(campaign::CampaignArgs),
}

/// Runs the command `cli` names.
pub fn execute(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Modes(a) => analysis::modes(a),
        Command::Run(a) => run::run(a),
        Command::Bench(a) => run::bench(a),
        Command::Bode(a) => analysis::bode(a),
        Command::Margins(a) => analysis::margins(a),
        Command::Analyse(a) => analysis::analyse(a),
        Command::FailureTable(a) => run::failure_table(a),
        Command::Compare(a) => run::compare(a),
        Command::Sil(a) => sil::sil_command(a),
        Command::Node(a) => sil::node_command(a),
        Command::Handshake(a) => sil::handshake_command(a),
        Command::SilBench(a) => sil_bench::bench_command(a),
        Command::Pil(a) => pil::pil_command(a),
        Command::ParamTable(a) => firmware::param_table(a),
        Command::Dictionary(a) => firmware::dictionary(a),
        Command::Record(a) => firmware::record(a),
        Command::Allan(a) => sensors::allan_command(a),
        Command::Campaign(a) => campaign::campaign(a),
    }
}
