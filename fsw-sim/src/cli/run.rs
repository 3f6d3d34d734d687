//! The closed-loop commands: `run`, `compare`, `bench` and `failure-table`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use vip_model::StrutModel;

/// Arguments of `fsw-sim run`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Scenario file (e.g. scenarios/nominal.toml).
    pub scenario: PathBuf,
    /// Output directory (default: out/NAME, NAME the scenario file stem).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `fsw-sim compare`.
#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// Run directories written by `fsw-sim run`.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write compare.md and the plots (default: out/compare).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `fsw-sim bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Runs per strut model (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
}

/// Arguments of `fsw-sim failure-table`.
#[derive(Debug, Clone, Args)]
pub struct FailureTableArgs {
    /// Scenario file (its failures are replaced by each single failure in turn).
    pub scenario: PathBuf,
    /// Onset of the failure, s.
    #[arg(long, default_value_t = 20.0123)]
    pub onset: f64,
}

/// `fsw-sim run`: runs the scenario, writes its outputs and report, prints the summary.
pub fn run(a: &RunArgs) -> anyhow::Result<()> {
    let (scenario, out) = (&a.scenario, a.out.as_deref());
    let prepared = crate::run::prepare::load(scenario)?;
    let scn = prepared.scenario();
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join(&scn.name));
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent:>3}% ({elapsed} elapsed, {eta} left)")
            .context("the progress bar's template")?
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
pub fn compare(a: &CompareArgs) -> anyhow::Result<()> {
    let dirs = &a.dirs;
    let out = a.out.as_deref().map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join("compare"));
    crate::output::compare::compare(dirs, &out)?;
    let table = crate::output::compare::compare_table(dirs)?;
    println!("{table}");
    println!("plots and compare.md in {}", out.display());
    Ok(())
}

/// `fsw-sim bench`: simulated seconds per wall second of the whole closed loop (plant,
/// CMGs, sensors, flight software, figures of merit; no files), per strut model,
/// median of `repeat` runs on one core.
pub fn bench(a: &BenchArgs) -> anyhow::Result<()> {
    let mut scn = crate::run::prepare::load(&a.scenario)?.into_scenario();
    let repeat = a.repeat.max(1);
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

/// `fsw-sim failure-table`: every single-strut failure of the scenario's platform at
/// `onset_s`, run with the baseline and the fault-aware controller; a Markdown table.
pub fn failure_table(a: &FailureTableArgs) -> anyhow::Result<()> {
    let onset_s = a.onset;
    use crate::input::scenario::ControllerKind;
    use vip_model::{Failure, FailureKind};
    let base = crate::run::prepare::load(&a.scenario)?.into_scenario();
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
    for kind in [FailureKind::Fractured, FailureKind::FracturedCaptive, FailureKind::Stuck] {
        for s in &base.config.struts {
            cases.push(Some(Failure::new(s.id, kind, onset_s)));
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
