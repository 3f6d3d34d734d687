//! The commands for an onboard build: `param-table` (the fault-aware controller's `f32`
//! parameters as Rust source), `dictionary` (the ground dictionary as JSON) and `record` (the stream the Cortex-M4F firmware checks
//! itself against: a fault-aware scenario's closed loop with the in-process `f64`
//! controller, recorded by the [`Recorder`] wrapper; the format is `vip_msgs::stream`).

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use crate::input::scenario::ControllerKind;
use crate::link::InProcess;
use crate::link::record::Recorder;

/// Arguments of `fsw-sim record`.
#[derive(Debug, Clone, Args)]
pub struct RecordArgs {
    /// Scenario file (fault-aware controller, no slew).
    pub scenario: PathBuf,
    /// Base ticks to record from t = 0 (default: the whole run).
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Output file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `fsw-sim dictionary`.
#[derive(Debug, Clone, Args)]
pub struct DictionaryArgs {
    /// Output file (default: standard output); the committed one is docs/dictionary.json.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `fsw-sim dictionary`: the messages, events and enumerations as JSON for ground tools.
pub fn dictionary(a: &DictionaryArgs) -> anyhow::Result<()> {
    let text = crate::link::dictionary::json();
    match &a.out {
        Some(p) => std::fs::write(p, text).with_context(|| format!("writing {}", p.display())),
        None => std::io::stdout().write_all(text.as_bytes()).context("writing the dictionary"),
    }
}

/// Arguments of `fsw-sim param-table`.
#[derive(Debug, Clone, Args)]
pub struct ParamTableArgs {
    /// Configuration file, relative to the workspace root (the header names it so).
    pub config: PathBuf,
    /// Strut-monitor dither amplitude, N (0: off).
    #[arg(long, default_value_t = crate::input::scenario::DEFAULT_DITHER_N)]
    pub dither: f64,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `fsw-sim record`: runs the scenario, writes its first `ticks` base ticks (all if
/// `None`) to `out`.
pub fn record(a: &RecordArgs) -> anyhow::Result<()> {
    let (scenario, ticks, out) = (&a.scenario, a.ticks, &a.out);
    let prepared = crate::run::prepare::load(scenario)?;
    let scn = prepared.scenario();
    if scn.controller != ControllerKind::FaultAware {
        anyhow::bail!("{}: `record` needs controller = \"fault-aware\" (the firmware runs the fault-aware controller)", scn.name);
    }
    let mut rec = Recorder::new(InProcess::new(scn)?, ticks.unwrap_or(u64::MAX));
    let result = crate::run::run_with(&prepared, None, &mut rec, |_| {})?;
    if let Some(e) = &result.summary.error {
        anyhow::bail!("{}: the run stopped early: {e}", scn.name);
    }
    let n_struts = u8::try_from(scn.config.n_struts()).context("strut count")?;
    let bytes = rec.bytes(n_struts);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    let mut o = std::io::stdout().lock();
    writeln!(o, "{}: {} ticks, {} bytes in {}", scn.name, rec.count(), bytes.len(), out.display())?;
    Ok(())
}

/// `fsw-sim param-table`: the fault-aware controller's `f32` parameters of `config` as
/// Rust source ([`crate::fsw::param_table`]), written to `out` or printed. The header names
/// the configuration by the path as given (use a path relative to the workspace root).
pub fn param_table(a: &ParamTableArgs) -> anyhow::Result<()> {
    let (config, dither_amplitude_n, out) = (&a.config, a.dither, a.out.as_deref());
    let text = std::fs::read_to_string(config).with_context(|| format!("reading {}", config.display()))?;
    let config_name = config.display().to_string().replace('\\', "/");
    let out_name = out.map(|o| o.display().to_string().replace('\\', "/"));
    let src = crate::fsw::param_table::TableSource {
        config_name: &config_name,
        config_text: &text,
        dither_amplitude_n,
        out_name: out_name.as_deref(),
    };
    let code = crate::fsw::param_table::param_table(&src)?;
    match out {
        Some(path) => {
            std::fs::write(path, &code).with_context(|| format!("writing {}", path.display()))?;
            eprintln!("wrote {} ({} bytes) from {config_name}", path.display(), code.len());
        }
        None => std::io::stdout().lock().write_all(code.as_bytes())?,
    }
    Ok(())
}
