//! The subcommands of `fsw-sim`, callable from tests.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use vip_model::StrutModel;

use crate::analysis::modes::{self, BusMode};
use crate::config::load_config;
use crate::failures::{FailureSpec, check_failures};

/// `fsw-sim modes`: prints the modes as a table or one JSON object.
pub fn modes(config: &Path, fail: &[FailureSpec], bus: BusMode, strut_model: &str, json: bool) -> anyhow::Result<()> {
    let cfg = load_config(config)?;
    let model = StrutModel::parse(strut_model).with_context(|| format!("--strut-model {strut_model}: expected massless or two-piece"))?;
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
    let scn = crate::scenario::load_scenario(scenario)?;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join(&scn.name));
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent:>3}% ({elapsed} elapsed, {eta} left)")
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} ({} s)", scn.name, scn.duration_s));
    let result = crate::sim::run(&scn, Some(&dir), |f| bar.set_position((f * 1000.0) as u64))?;
    bar.finish_and_clear();
    crate::report::write_report(&dir)?;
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
    crate::report::compare(dirs, &out)?;
    let table = crate::report::compare_table(dirs)?;
    println!("{table}");
    println!("plots and compare.md in {}", out.display());
    Ok(())
}

/// `fsw-sim bench`: simulated seconds per wall second of the whole closed loop (plant,
/// CMGs, sensors, flight software, figures of merit; no files), per strut model,
/// median of `repeat` runs on one core.
pub fn bench(scenario: &Path, repeat: usize) -> anyhow::Result<()> {
    let mut scn = crate::scenario::load_scenario(scenario)?;
    let repeat = repeat.max(1);
    println!("{}: {} s simulated per run, step {} s, {} runs per strut model", scn.name, scn.duration_s, scn.step_s, repeat);
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        scn.strut_model = model;
        let mut speeds = Vec::with_capacity(repeat);
        for _ in 0..repeat {
            let r = crate::sim::run(&scn, None, |_| {})?;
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
