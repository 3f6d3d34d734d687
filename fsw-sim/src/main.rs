//! `fsw-sim`: the host program of the VIP strut-failure study.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use fsw_sim::analysis::options::BusMode;
use fsw_sim::input::failures::FailureSpec;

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
    /// Bode diagram (magnitude and phase) of one input/output pair of the linear model.
    Bode {
        /// Configuration file.
        config: PathBuf,
        /// A failed strut, KIND:STRUT (repeatable).
        #[arg(long = "fail", value_name = "KIND:STRUT")]
        fail: Vec<FailureSpec>,
        /// Bus free-floating or held fixed.
        #[arg(long, value_enum, default_value = "free")]
        bus: BusMode,
        /// Input on the up platform: force-x|y|z, torque-x|y|z (up frame, at its centre of mass) or strut-N (actuator force).
        #[arg(long)]
        input: String,
        /// Output: bus-force-x|y|z, bus-torque-x|y|z (the struts' wrench on the bus), bus-attitude-x|y|z, bus-rate-x|y|z,
        /// strut-N-length, strut-N-force.
        #[arg(long)]
        output: String,
        /// Lowest frequency, Hz.
        #[arg(long = "from", default_value_t = 0.01)]
        from_hz: f64,
        /// Highest frequency, Hz.
        #[arg(long = "to", default_value_t = 1000.0)]
        to_hz: f64,
        /// Number of log-spaced frequencies.
        #[arg(long, default_value_t = 200)]
        points: usize,
        /// Strut fidelity.
        #[arg(long = "strut-model", value_parser = ["massless", "two-piece"], default_value = "massless")]
        strut_model: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Where the plots go (default: out/bode).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Gain and phase margins, crossover and closed-loop poles of the baseline attitude
    /// loop through the platform, with a verdict, for a failure set.
    Margins {
        /// Configuration file.
        config: PathBuf,
        /// A failed strut, KIND:STRUT (repeatable).
        #[arg(long = "fail", value_name = "KIND:STRUT")]
        fail: Vec<FailureSpec>,
        /// Strut fidelity.
        #[arg(long = "strut-model", value_parser = ["massless", "two-piece"], default_value = "massless")]
        strut_model: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The whole frequency-domain study: modes, Bode overlays of nominal vs fractured vs
    /// stuck, margins of all single-strut failures; plots and report.md.
    Analyse {
        /// Configuration file.
        config: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out/analysis")]
        out: PathBuf,
        /// Strut fidelity.
        #[arg(long = "strut-model", value_parser = ["massless", "two-piece"], default_value = "massless")]
        strut_model: String,
    },
    /// Every single-strut failure of a scenario's platform, baseline vs fault-aware
    /// controller: a Markdown table (detection, false alarms, end-stop contacts, pointing).
    FailureTable {
        /// Scenario file (its failures are replaced by each single failure in turn).
        scenario: PathBuf,
        /// Onset of the failure, s.
        #[arg(long, default_value_t = 20.0123)]
        onset: f64,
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
    /// Software in the loop: runs a scenario with the flight software in a separate
    /// process over iceoryx2, lockstep (outputs equal `run`'s) or paced in real time.
    Sil(fsw_sim::cli::sil::SilArgs),
    /// The flight-software node of a `sil` run (started by the plant, or by hand with
    /// `--node external`).
    Node(fsw_sim::cli::sil::NodeArgs),
    /// Measures the link: lockstep ticks per second, real-time round trips, against a
    /// Unix-domain socket carrying the same messages.
    SilBench(fsw_sim::cli::sil_bench::BenchArgs),
    /// Writes the fault-aware controller's f32 parameters of a configuration as Rust
    /// source (`pub fn params()`), for an onboard build without a configuration reader.
    ParamTable {
        /// Configuration file, relative to the workspace root (the header names it so).
        config: PathBuf,
        /// Strut-monitor dither amplitude, N (0: off).
        #[arg(long, default_value_t = fsw_sim::input::scenario::DEFAULT_DITHER_N)]
        dither: f64,
        /// Output file (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Runs a fault-aware scenario and records, per base tick, the sensor frame (f32)
    /// and the f64 controller's command: the stream the firmware checks itself against.
    Record {
        /// Scenario file (fault-aware controller, no slew).
        scenario: PathBuf,
        /// Base ticks to record from t = 0 (default: the whole run).
        #[arg(long)]
        ticks: Option<u64>,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Modes { config, fail, bus, strut_model, json } => fsw_sim::cli::commands::modes(&config, &fail, bus, &strut_model, json),
        Command::Run { scenario, out } => fsw_sim::cli::commands::run(&scenario, out.as_deref()),
        Command::Bench { scenario, repeat } => fsw_sim::cli::commands::bench(&scenario, repeat),
        Command::Bode { config, fail, bus, input, output, from_hz, to_hz, points, strut_model, json, out } => {
            fsw_sim::cli::commands::bode(&fsw_sim::cli::commands::BodeArgs {
                config,
                fail,
                bus,
                input,
                output,
                from_hz,
                to_hz,
                points,
                strut_model,
                json,
                out,
            })
        }
        Command::Margins { config, fail, strut_model, json } => fsw_sim::cli::commands::margins(&config, &fail, &strut_model, json),
        Command::Analyse { config, out, strut_model } => fsw_sim::cli::commands::analyse(&config, &out, &strut_model),
        Command::FailureTable { scenario, onset } => fsw_sim::cli::commands::failure_table(&scenario, onset),
        Command::Compare { dirs, out } => fsw_sim::cli::commands::compare(&dirs, out.as_deref()),
        Command::Sil(a) => fsw_sim::cli::sil::sil_command(&a),
        Command::Node(a) => fsw_sim::cli::sil::node_command(&a),
        Command::SilBench(a) => fsw_sim::cli::sil_bench::bench_command(&a),
        Command::ParamTable { config, dither, out } => fsw_sim::cli::commands::param_table(&config, dither, out.as_deref()),
        Command::Record { scenario, ticks, out } => fsw_sim::cli::firmware::record(&scenario, ticks, &out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
