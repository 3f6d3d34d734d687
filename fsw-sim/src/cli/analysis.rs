//! The frequency-domain commands: `modes`, `bode`, `margins` and `analyse`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use crate::analysis::linear::{self, Input, Output};
use crate::analysis::margins::{self, MarginOptions};
use crate::analysis::modes;
use crate::analysis::options::{BusMode, LinearOptions};
use crate::cli::args::{ConfigArgs, ModelArgs};

/// Arguments of `fsw-sim modes`.
#[derive(Debug, Clone, Args)]
pub struct ModesArgs {
    /// The configuration, strut model and failure set.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Bus free-floating or held fixed.
    #[arg(long, value_enum, default_value = "free")]
    pub bus: BusMode,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `fsw-sim bode`.
#[derive(Debug, Clone, Args)]
pub struct BodeArgs {
    /// The configuration, strut model and failure set.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Bus free-floating or held fixed.
    #[arg(long, value_enum, default_value = "free")]
    pub bus: BusMode,
    /// Input on the up platform: force-x|y|z, torque-x|y|z (up frame, at its centre of mass) or strut-N (actuator force).
    #[arg(long)]
    pub input: String,
    /// Output: bus-force-x|y|z, bus-torque-x|y|z (the struts' wrench on the bus), bus-attitude-x|y|z, bus-rate-x|y|z,
    /// strut-N-length, strut-N-force.
    #[arg(long)]
    pub output: String,
    /// Lowest frequency, Hz.
    #[arg(long = "from", default_value_t = 0.01)]
    pub from_hz: f64,
    /// Highest frequency, Hz.
    #[arg(long = "to", default_value_t = 1000.0)]
    pub to_hz: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Where the plots go (default: out/bode).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `fsw-sim margins`.
#[derive(Debug, Clone, Args)]
pub struct MarginsArgs {
    /// The configuration, strut model and failure set.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `fsw-sim analyse`.
#[derive(Debug, Clone, Args)]
pub struct AnalyseArgs {
    /// The configuration and strut model.
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Output directory.
    #[arg(long, default_value = "out/analysis")]
    pub out: PathBuf,
}

/// `fsw-sim modes`: prints the modes as a table or one JSON object.
pub fn modes(a: &ModesArgs) -> anyhow::Result<()> {
    let cfg = a.model.load()?;
    let (model, fail, bus, json, config) = (a.model.strut_model(), &a.model.fail, a.bus, a.json, &a.model.base.config);
    let result = modes::modes(&cfg, model, fail, bus)?;
    let mut out = std::io::stdout().lock();
    if json {
        serde_json::to_writer(&mut out, &result)?;
        writeln!(out)?;
        return Ok(());
    }
    let reduced = modes::reduced_model(&cfg, model, fail, bus)?;
    let und = modes::undamped_modes(&reduced)?;
    let radius = cfg.struts.iter().map(|s| s.p_up_m.norm()).sum::<f64>() / cfg.n_struts() as f64;
    let failures = if fail.is_empty() { "none".to_string() } else { fail.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ") };
    writeln!(
        out,
        "Modes of {}: {} struts, {} strut model, bus {}, failures: {}",
        config.display(),
        cfg.n_struts(),
        model.name(),
        bus.name(),
        failures
    )?;
    writeln!(out, "zero modes (rigid-body and mechanism): {}", result.zero_modes)?;
    if bus == BusMode::Fixed {
        // With the bus held, every zero mode is a mechanism of the up platform.
        for i in 0..und.zero_modes {
            let shape: Vec<f64> = und.shapes.column(i).iter().cloned().collect();
            writeln!(out, "  mechanism {}: {}", i + 1, modes::describe_shape(&shape, radius))?;
        }
    }
    writeln!(out, "{:>3}  {:>14}  {:>13}  dominant motion (undamped shape)", "#", "frequency [Hz]", "damping ratio")?;
    for (i, m) in result.modes.iter().enumerate() {
        let shape: Vec<f64> = und.shapes.column(und.zero_modes + i).iter().cloned().collect();
        writeln!(out, "{:>3}  {:>14.4}  {:>13.5}  {}", i + 1, m.frequency_hz, m.damping_ratio, modes::describe_shape(&shape, radius))?;
    }
    Ok(())
}

/// `fsw-sim bode`: magnitude and phase of one channel pair, as a table or JSON, and plots.
pub fn bode(args: &BodeArgs) -> anyhow::Result<()> {
    let cfg = args.model.load()?;
    let model = args.model.strut_model();
    let input = Input::parse(&args.input, &cfg).map_err(|e| anyhow::anyhow!("--{e}"))?;
    let output = Output::parse(&args.output, &cfg).map_err(|e| anyhow::anyhow!("--{e}"))?;
    if !(args.from_hz > 0.0 && args.to_hz > args.from_hz && args.to_hz.is_finite()) {
        anyhow::bail!("--from {} --to {}: need 0 < from < to (Hz)", args.from_hz, args.to_hz);
    }
    if args.points < 2 {
        anyhow::bail!("--points {}: need at least 2 frequencies", args.points);
    }
    if args.bus == BusMode::Fixed && matches!(output, Output::BusAttitude(_) | Output::BusRate(_)) {
        anyhow::bail!("--output {}: the bus is held fixed (--bus fixed), its attitude and rate are zero", args.output);
    }
    let ss = linear::state_space(&cfg, &args.model.fail, &LinearOptions::new(model, args.bus))?;
    let freqs = linear::log_space(args.from_hz, args.to_hz, args.points);
    let points = linear::bode(&ss, input, output, &freqs)?;
    let (in_name, out_name) = (input.name(&cfg), output.name(&cfg));
    let failures = crate::output::study::failure_label(&args.model.fail);
    let dir = args.out.clone().unwrap_or_else(|| Path::new("out").join("bode"));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let label = format!("{failures}, bus {}", args.bus.name());
    let stem = format!("bode-{in_name}-to-{out_name}");
    let curves = [crate::output::study::BodeCurve { label: label.clone(), points: points.clone() }];
    let title = format!("{out_name} / {in_name} [{} / {}]", output.unit(), input.unit());
    let written = crate::output::study::write_bode_plots(&dir, &stem, &title, &curves)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let obj = serde_json::json!({
            "config": args.model.base.config.display().to_string(),
            "strut_model": model.name(),
            "failures": args.model.fail,
            "bus": args.bus.name(),
            "input": in_name,
            "output": out_name,
            "points": points,
        });
        serde_json::to_writer(&mut out, &obj)?;
        writeln!(out)?;
    } else {
        writeln!(out, "{title}: {label}, {} strut model", model.name())?;
        writeln!(out, "{:>14}  {:>14}  {:>11}", "frequency [Hz]", "magnitude [dB]", "phase [deg]")?;
        for p in &points {
            writeln!(out, "{:>14.6}  {:>14.3}  {:>11.2}", p.frequency_hz, p.magnitude_db, p.phase_deg)?;
        }
    }
    let plots = written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
    if args.json {
        eprintln!("plots: {plots}");
    } else {
        writeln!(out, "plots: {plots}")?;
    }
    Ok(())
}

/// `fsw-sim margins`: the attitude loop through the platform for one failure set.
pub fn margins(a: &MarginsArgs) -> anyhow::Result<()> {
    let cfg = a.model.load()?;
    let (model, fail, json) = (a.model.strut_model(), &a.model.fail, a.json);
    let opts = MarginOptions { strut_model: model, ..MarginOptions::default() };
    let r = margins::margins(&cfg, &crate::fsw::fsw_params::fsw_params(&cfg), fail, &opts)?;
    let mut out = std::io::stdout().lock();
    if json {
        serde_json::to_writer(&mut out, &r)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "{}", crate::output::study::margins_text(&r))?;
    Ok(())
}

/// `fsw-sim analyse`: the frequency-domain study of a configuration into `out`.
pub fn analyse(a: &AnalyseArgs) -> anyhow::Result<()> {
    let cfg = a.config.load()?;
    let (model, config, out) = (a.config.strut_model(), &a.config.config, &a.out);
    let name = config.file_name().map_or_else(|| config.display().to_string(), |n| n.to_string_lossy().into_owned());
    let study = crate::analysis::study::study(&cfg, &crate::fsw::fsw_params::fsw_params(&cfg), model)?;
    crate::output::study::write_study(&study, &cfg, &name, out)?;
    let mut o = std::io::stdout().lock();
    writeln!(o, "{:<14} {:<12} {:<9} {:>22}", "failures", "verdict", "regime", "phase margin x/y/z [deg]")?;
    for r in &study.margins {
        let pm: Vec<String> = r.axes.iter().map(|a| a.phase_margin_deg.map_or("inf".into(), |p| format!("{p:.1}"))).collect();
        writeln!(
            o,
            "{:<14} {:<12} {:<9} {:>22}",
            crate::output::study::failure_label(&r.failures),
            if r.stable { "stable" } else { "NOT stable" },
            r.regime,
            pm.join(" / ")
        )?;
    }
    writeln!(o, "done in {:.2} s; report in {}", study.wall_time_s, out.join("report.md").display())?;
    Ok(())
}
