//! The subcommands of `fsw-sim`, callable from tests.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use vip_model::StrutModel;

use crate::analysis::modes;
use crate::analysis::options::BusMode;
use crate::input::config::load_config;
use crate::input::failures::{FailureSpec, check_failures};

/// The `--strut-model` argument.
fn strut_model_arg(name: &str) -> anyhow::Result<StrutModel> {
    StrutModel::parse(name).with_context(|| format!("--strut-model {name}: expected massless or two-piece"))
}

/// `fsw-sim modes`: prints the modes as a table or one JSON object.
pub fn modes(config: &Path, fail: &[FailureSpec], bus: BusMode, strut_model: &str, json: bool) -> anyhow::Result<()> {
    let cfg = load_config(config)?;
    let model = strut_model_arg(strut_model)?;
    check_failures(fail, cfg.n_struts()).map_err(anyhow::Error::msg)?;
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

/// `fsw-sim run`: runs the scenario, writes its outputs and report, prints the summary.
pub fn run(scenario: &Path, out: Option<&Path>) -> anyhow::Result<()> {
    let prepared = crate::run::prepare::load(scenario)?;
    let scn = prepared.scenario();
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join(&scn.name));
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent:>3}% ({elapsed} elapsed, {eta} left)")
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} ({} s)", scn.name, scn.duration_s));
    let result = crate::output::run_dir::run(&prepared, &dir, |f| bar.set_position((f * 1000.0) as u64))?;
    bar.finish_and_clear();
    crate::output::report::write_report(&dir)?;
    let s = &result.summary;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}", s.verdict)?;
    writeln!(
        out,
        "stable: {}  settling: {}  pointing RMS/max (last 20 %): {:.5}/{:.5} deg  rate jitter: {:.3e} rad/s  rotor-band torque: {:.3e} N m",
        s.figures.stable,
        s.figures.settling_time_s.map_or("never".to_string(), |t| format!("{t:.2} s")),
        s.figures.pointing_error_rms_deg,
        s.figures.pointing_error_max_deg,
        s.figures.rate_jitter_rms_rad_s,
        s.figures.rotor_band_torque_rms_nm
    )?;
    writeln!(
        out,
        "{:.0} s simulated in {:.2} s ({:.0}x real time); outputs in {}",
        s.sim_time_s,
        s.wall_time_s,
        s.speed_x_real_time,
        dir.display()
    )?;
    if let Some(e) = &s.error {
        anyhow::bail!(
            "the run stopped early at t = {} s: {e} (partial outputs in {}, marked \"complete\": false)",
            s.sim_time_s,
            dir.display()
        );
    }
    Ok(())
}

/// `fsw-sim compare`: a table and overlaid plots of several runs.
pub fn compare(dirs: &[std::path::PathBuf], out: Option<&Path>) -> anyhow::Result<()> {
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join("compare"));
    crate::output::compare::compare(dirs, &out)?;
    let table = crate::output::compare::compare_table(dirs)?;
    println!("{table}");
    println!("plots and compare.md in {}", out.display());
    Ok(())
}

/// `fsw-sim bench`: simulated seconds per wall second of the whole closed loop (plant,
/// CMGs, sensors, flight software, figures of merit; no files), per strut model,
/// median of `repeat` runs on one core.
pub fn bench(scenario: &Path, repeat: usize) -> anyhow::Result<()> {
    let mut scn = crate::run::prepare::load(scenario)?.into_scenario();
    let repeat = repeat.max(1);
    println!("{}: {} s simulated per run, step {} s, {} runs per strut model", scn.name, scn.duration_s, scn.step_s, repeat);
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        scn.strut_model = model;
        let prepared = crate::run::Prepared::new(scn.clone())?;
        let mut speeds = Vec::with_capacity(repeat);
        for _ in 0..repeat {
            let r = crate::run::run(&prepared, None, |_| {})?;
            speeds.push(r.summary.speed_x_real_time);
        }
        speeds.sort_by(|a, b| a.total_cmp(b));
        let median = speeds[speeds.len() / 2];
        println!(
            "{:>9}: median {:.0}x real time (min {:.0}x, max {:.0}x), {:.2} us per plant step",
            model.name(),
            median,
            speeds[0],
            speeds[speeds.len() - 1],
            1e6 * scn.step_s / median
        );
    }
    Ok(())
}

/// The options of `fsw-sim bode`.
#[derive(Debug, Clone)]
pub struct BodeArgs {
    /// Configuration file.
    pub config: std::path::PathBuf,
    /// Failure set.
    pub fail: Vec<FailureSpec>,
    /// Bus free or held.
    pub bus: BusMode,
    /// Input channel name.
    pub input: String,
    /// Output channel name.
    pub output: String,
    /// Lowest frequency, Hz.
    pub from_hz: f64,
    /// Highest frequency, Hz.
    pub to_hz: f64,
    /// Number of log-spaced frequencies.
    pub points: usize,
    /// Strut fidelity.
    pub strut_model: String,
    /// One JSON object on stdout instead of a table.
    pub json: bool,
    /// Where the plots go (default: out/bode).
    pub out: Option<std::path::PathBuf>,
}

/// `fsw-sim bode`: magnitude and phase of one channel pair, as a table or JSON, and plots.
pub fn bode(args: &BodeArgs) -> anyhow::Result<()> {
    use crate::analysis::linear::{self, Input, Output};
    use crate::analysis::options::LinearOptions;
    let cfg = load_config(&args.config)?;
    let model = strut_model_arg(&args.strut_model)?;
    check_failures(&args.fail, cfg.n_struts()).map_err(anyhow::Error::msg)?;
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
    let ss = linear::state_space(&cfg, &args.fail, &LinearOptions::new(model, args.bus))?;
    let freqs = linear::log_space(args.from_hz, args.to_hz, args.points);
    let points = linear::bode(&ss, input, output, &freqs)?;
    let (in_name, out_name) = (input.name(&cfg), output.name(&cfg));
    let failures = crate::output::study::failure_label(&args.fail);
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
            "config": args.config.display().to_string(),
            "strut_model": model.name(),
            "failures": args.fail,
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
pub fn margins(config: &Path, fail: &[FailureSpec], strut_model: &str, json: bool) -> anyhow::Result<()> {
    use crate::analysis::margins::{MarginOptions, margins};
    let cfg = load_config(config)?;
    let model = strut_model_arg(strut_model)?;
    check_failures(fail, cfg.n_struts()).map_err(anyhow::Error::msg)?;
    let opts = MarginOptions { strut_model: model, ..MarginOptions::default() };
    let r = margins(&cfg, &crate::fsw::fsw_params::fsw_params(&cfg), fail, &opts)?;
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
pub fn analyse(config: &Path, out: &Path, strut_model: &str) -> anyhow::Result<()> {
    let cfg = load_config(config)?;
    let model = strut_model_arg(strut_model)?;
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

/// `fsw-sim param-table`: the fault-aware controller's `f32` parameters of `config` as
/// Rust source ([`crate::fsw::param_table`]), written to `out` or printed. The header names
/// the configuration by the path as given (use a path relative to the workspace root).
pub fn param_table(config: &Path, dither_amplitude_n: f64, out: Option<&Path>) -> anyhow::Result<()> {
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

/// `fsw-sim failure-table`: every single-strut failure of the scenario's platform at
/// `onset_s`, run with the baseline and the fault-aware controller; a Markdown table.
pub fn failure_table(scenario: &Path, onset_s: f64) -> anyhow::Result<()> {
    use crate::input::scenario::ControllerKind;
    use vip_model::{Failure, FailureKind};
    let base = crate::run::prepare::load(scenario)?.into_scenario();
    if !(0.0..base.duration_s).contains(&onset_s) {
        anyhow::bail!("--onset {onset_s}: must lie in [0, {}) s, the scenario's duration", base.duration_s);
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}: {} struts, {} s, failure at {onset_s} s; pointing = RMS of the error over the last 20 %, deg\n",
        base.name,
        base.config.n_struts(),
        base.duration_s
    )?;
    writeln!(
        out,
        "| failure | baseline: stable | pointing | end-stop contacts | fault-aware: detected [ms] | false alarms | contacts after detection | pointing | controllable axes | lost axis max [deg] |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|---|---|")?;
    let mut cases = vec![None];
    for kind in [FailureKind::Fractured, FailureKind::Stuck] {
        for s in &base.config.struts {
            cases.push(Some(Failure { strut: s.id, kind, at_s: onset_s }));
        }
    }
    for case in cases {
        let mut runs = Vec::new();
        for controller in [ControllerKind::Baseline, ControllerKind::FaultAware] {
            let mut scn = base.clone();
            scn.controller = controller;
            scn.failures = case.into_iter().collect();
            runs.push(crate::run::run(&crate::run::Prepared::new(scn)?, None, |_| {})?.summary);
        }
        let (b, a) = (&runs[0], &runs[1]);
        let label = case.map_or("none".to_string(), |f| format!("{} {}", f.kind.name(), f.strut));
        let det = a.faults.detections.first().map_or("-".to_string(), |d| format!("{:.1}", d.latency_ms));
        writeln!(
            out,
            "| {label} | {} | {:.5} | {} ({:.2} s) | {det} | {} | {} | {:.5} | {:.5} | {:.4} |",
            b.figures.stable,
            b.figures.pointing_error_rms_deg,
            b.faults.end_stop_contacts.count,
            b.faults.end_stop_contacts.total_time_s,
            a.faults.false_alarms.len(),
            a.faults.end_stop_contacts.after_detection,
            a.figures.pointing_error_rms_deg,
            a.faults.controllable_pointing_error_rms_deg,
            a.faults.lost_axis_error_max_deg
        )?;
    }
    Ok(())
}
