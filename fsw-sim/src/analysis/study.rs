//! `fsw-sim analyse`: the whole frequency-domain study of one configuration in one
//! command, written as plots and `report.md`; and the plot and text helpers that
//! `bode` and `margins` share with it.
//!
//! ```text
//!   out/report.md                       modes, transmissibility, loop and margins tables
//!   out/modes.json, out/margins.json    the numbers behind the tables
//!   out/<figure>-{mag,phase}.{png,svg}  Bode diagrams: nominal vs fractured vs stuck
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use nalgebra::Complex;
use vip_model::{FailureKind, StrutModel, VipConfig};

use crate::analysis::linear::{self, BodePoint, Input, LinearOptions, Output, StateSpace};
use crate::analysis::margins::{self, MarginOptions, MarginResult};
use crate::analysis::modes::{self, BusMode, ModalResult};
use crate::input::failures::FailureSpec;
use crate::output::plot::{LinePlot, Series};

/// One labelled curve of a Bode diagram.
#[derive(Debug, Clone)]
pub struct BodeCurve {
    /// Legend text.
    pub label: String,
    /// The points.
    pub points: Vec<BodePoint>,
}

/// `nominal`, or the failures joined (`fractured:1, stuck:3`).
pub fn failure_label(failures: &[FailureSpec]) -> String {
    if failures.is_empty() { "nominal".to_string() } else { failures.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ") }
}

/// Writes `dir/{stem}-mag` and `dir/{stem}-phase` (PNG and SVG); returns the PNG paths.
pub fn write_bode_plots(dir: &Path, stem: &str, title: &str, curves: &[BodeCurve]) -> Result<Vec<PathBuf>> {
    let mut mag = LinePlot::new(format!("{title}: magnitude"), "frequency [Hz]", "magnitude [dB]").with_log_x(true);
    let mut phase = LinePlot::new(format!("{title}: phase"), "frequency [Hz]", "phase [deg]").with_log_x(true);
    for c in curves {
        let f: Vec<f64> = c.points.iter().map(|p| p.frequency_hz).collect();
        mag = mag.with_series(Series::new(&c.label, &f, &c.points.iter().map(|p| p.magnitude_db).collect::<Vec<_>>()));
        phase = phase.with_series(Series::new(&c.label, &f, &c.points.iter().map(|p| p.phase_deg).collect::<Vec<_>>()));
    }
    let [m, _] = mag.write_png_svg(dir, &format!("{stem}-mag"))?;
    let [p, _] = phase.write_png_svg(dir, &format!("{stem}-phase"))?;
    Ok(vec![m, p])
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("inf".to_string(), |v| format!("{v:.digits$}"))
}

/// The slowest non-zero closed-loop pole's real part, rad/s (the least damped decay).
fn slowest_pole(r: &MarginResult) -> f64 {
    r.closed_loop_poles.iter().filter(|p| p[0].hypot(p[1]) >= margins::ZERO_POLE_RAD_S).map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max)
}

/// Human-readable margins of one failure set.
pub fn margins_text(r: &MarginResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Attitude loop through the platform: {} ({} strut model)\nverdict: {} (regime: {})",
        failure_label(&r.failures),
        r.strut_model,
        if r.stable { "stable" } else { "NOT stable" },
        r.regime
    );
    let _ =
        writeln!(s, "{:>4}  {:>16}  {:>14}  {:>18}  {:>14}", "axis", "gain margin [dB]", "at [Hz]", "phase margin [deg]", "crossover [Hz]");
    for a in &r.axes {
        let _ = writeln!(
            s,
            "{:>4}  {:>16}  {:>14}  {:>18}  {:>14}",
            a.axis,
            opt(a.gain_margin_db, 2),
            opt(a.gain_margin_hz, 3),
            opt(a.phase_margin_deg, 2),
            opt(a.crossover_hz, 4)
        );
    }
    let g = r.end_stop.as_ref().unwrap_or(&r.linear);
    let _ = writeln!(
        s,
        "MIMO: min singular value of I + G = {:.3} at {:.3} Hz; slowest pole real part {:.4} rad/s; {} zero poles",
        g.mimo_return_difference_min,
        g.mimo_return_difference_hz,
        slowest_pole(r),
        g.zero_poles
    );
    let travel = r.linear.peak_travel_m.iter().cloned().fold(0.0, f64::max);
    let _ = writeln!(s, "peak strut travel of the linear response: {:.3} mm (stroke {:.1} mm)", 1e3 * travel, 1e3 * r.stroke_m[0]);
    for n in &r.notes {
        let _ = writeln!(s, "note: {n}");
    }
    let _ = writeln!(s, "closed-loop poles [re, im] rad/s (largest real part first, up to 12):");
    for p in r.closed_loop_poles.iter().take(12) {
        let _ = writeln!(s, "  [{:+.6e}, {:+.6e}]", p[0], p[1]);
    }
    s
}

/// The Bode figures of the study: (file stem, input, output, bus).
const FIGURES: [(&str, Input, Output, BusMode); 7] = [
    ("torque-x-to-bus-torque-x", Input::Torque(0), Output::BusTorque(0), BusMode::Free),
    ("torque-y-to-bus-torque-y", Input::Torque(1), Output::BusTorque(1), BusMode::Free),
    ("torque-z-to-bus-torque-z", Input::Torque(2), Output::BusTorque(2), BusMode::Free),
    ("force-x-to-bus-force-x", Input::Force(0), Output::BusForce(0), BusMode::Free),
    ("force-z-to-bus-force-z", Input::Force(2), Output::BusForce(2), BusMode::Free),
    ("held-bus-torque-x-to-bus-torque-x", Input::Torque(0), Output::BusTorque(0), BusMode::Fixed),
    ("held-bus-force-z-to-bus-force-z", Input::Force(2), Output::BusForce(2), BusMode::Fixed),
];

/// Frequencies of the study's Bode diagrams.
const BODE_FROM_HZ: f64 = 0.01;
const BODE_TO_HZ: f64 = 1000.0;
const BODE_POINTS: usize = 400;

/// What `analyse` computed, for tests and the caller.
#[derive(Debug, Clone)]
pub struct Study {
    /// Modes with the bus held, nominal then every single failure.
    pub modes_held: Vec<ModalResult>,
    /// Margins, nominal then every single failure.
    pub margins: Vec<MarginResult>,
    /// Wall time, s.
    pub wall_time_s: f64,
}

fn representative(cfg: &VipConfig) -> Vec<Vec<FailureSpec>> {
    let first = cfg.struts.first().map_or(1, |s| s.id);
    vec![
        Vec::new(),
        vec![FailureSpec { strut: first, kind: FailureKind::Fractured }],
        vec![FailureSpec { strut: first, kind: FailureKind::Stuck }],
    ]
}

/// Loop magnitude and phase of axis `axis` of the free-bus, centre-of-mass-held model.
fn loop_curve(ss: &StateSpace, cfg: &VipConfig, axis: usize, freqs: &[f64]) -> Result<Vec<BodePoint>> {
    let at = |f: f64| -> Result<Complex<f64>> {
        let l = margins::loop_response(ss, cfg, &[f])?;
        l.first().map(|l| l[axis]).ok_or_else(|| anyhow::anyhow!("no loop response at {f} Hz"))
    };
    linear::bode_of(freqs, at)
}

/// Runs the study on `cfg` and writes it to `out`.
pub fn analyse(cfg: &VipConfig, config_name: &str, strut_model: StrutModel, out: &Path) -> Result<Study> {
    let started = Instant::now();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let sets = margins::single_failure_sets(cfg);
    let mut modes_held = Vec::with_capacity(sets.len());
    let mut modes_free = Vec::with_capacity(sets.len());
    let mut margin_results = Vec::with_capacity(sets.len());
    let opts = MarginOptions { strut_model, ..MarginOptions::default() };
    for set in &sets {
        modes_held.push(modes::modes(cfg, strut_model, set, BusMode::Fixed)?);
        modes_free.push(modes::modes(cfg, strut_model, set, BusMode::Free)?);
        margin_results.push(margins::margins(cfg, set, &opts)?);
    }

    // Bode overlays of nominal, fractured and stuck (the first strut).
    let reps = representative(cfg);
    let freqs = linear::log_space(BODE_FROM_HZ, BODE_TO_HZ, BODE_POINTS);
    let mut figures = Vec::new();
    for (stem, input, output, bus) in FIGURES {
        let mut curves = Vec::new();
        for set in &reps {
            let ss = linear::state_space(cfg, set, &LinearOptions::new(strut_model, bus))?;
            curves.push(BodeCurve { label: failure_label(set), points: linear::bode(&ss, input, output, &freqs)? });
        }
        let title = format!("{} / {}{}", output.name(cfg), input.name(cfg), if bus == BusMode::Fixed { " (bus held)" } else { "" });
        write_bode_plots(out, stem, &title, &curves)?;
        figures.push((stem, title, curves));
    }
    // The attitude loop, per axis.
    let loop_freqs = linear::log_space(1e-3, 0.5 * cfg.controller.rate_hz, BODE_POINTS);
    let mut loop_figs = Vec::new();
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let mut curves = Vec::new();
        for set in &reps {
            let mut o = LinearOptions::new(strut_model, BusMode::Free);
            o.fix_centre_of_mass = true;
            let ss = linear::state_space(cfg, set, &o)?;
            curves.push(BodeCurve { label: failure_label(set), points: loop_curve(&ss, cfg, axis, &loop_freqs)? });
        }
        let stem = format!("loop-{name}");
        write_bode_plots(out, &stem, &format!("Attitude loop L_{name} (loop at a time)"), &curves)?;
        loop_figs.push(stem);
    }

    let wall = started.elapsed().as_secs_f64();
    std::fs::write(
        out.join("modes.json"),
        serde_json::to_string_pretty(&serde_json::json!({"bus_held": modes_held, "bus_free": modes_free}))?,
    )?;
    std::fs::write(out.join("margins.json"), serde_json::to_string_pretty(&margin_results)?)?;
    let md = report_md(cfg, config_name, strut_model, &modes_held, &modes_free, &margin_results, &figures, &loop_figs, wall);
    std::fs::write(out.join("report.md"), md).with_context(|| format!("cannot write {}", out.join("report.md").display()))?;
    Ok(Study { modes_held, margins: margin_results, wall_time_s: wall })
}

/// Magnitude of a curve at the grid point nearest `f_hz`, dB.
fn db_at(points: &[BodePoint], f_hz: f64) -> f64 {
    points
        .iter()
        .min_by(|a, b| (a.frequency_hz.ln() - f_hz.ln()).abs().total_cmp(&(b.frequency_hz.ln() - f_hz.ln()).abs()))
        .map_or(f64::NAN, |p| p.magnitude_db)
}

#[allow(clippy::too_many_arguments)]
fn report_md(
    cfg: &VipConfig,
    config_name: &str,
    strut_model: StrutModel,
    held: &[ModalResult],
    free: &[ModalResult],
    margin_results: &[MarginResult],
    figures: &[(&str, String, Vec<BodeCurve>)],
    loop_figs: &[String],
    wall: f64,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Frequency-domain study: {config_name}\n");
    let _ = writeln!(
        s,
        "{} struts, {} strut model. Linear models about the reference pose from the nonlinear code (finite differences); \
         stuck struts are constraints, fractured struts carry nothing. Computed in {wall:.2} s.\n",
        cfg.n_struts(),
        strut_model.name()
    );
    let _ = writeln!(s, "## Modes\n");
    let _ = writeln!(s, "Flexible modes, Hz (damping ratio), bus held; zero modes are rigid-body and mechanism modes.\n");
    let _ = writeln!(s, "| failures | zero modes (held / free) | flexible modes, bus held |");
    let _ = writeln!(s, "|---|---|---|");
    for (h, f) in held.iter().zip(free) {
        let list: Vec<String> = h.modes.iter().map(|m| format!("{:.2} ({:.3})", m.frequency_hz, m.damping_ratio)).collect();
        let _ = writeln!(s, "| {} | {} / {} | {} |", failure_label(&h.failures), h.zero_modes, f.zero_modes, list.join(", "));
    }
    let _ = writeln!(s, "\n## Transmissibility\n");
    let _ = writeln!(s, "| figure | case | 0.01 Hz [dB] | 1 Hz [dB] | 10 Hz [dB] | 100 Hz [dB] |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (_, title, curves) in figures {
        for c in curves {
            let _ = writeln!(
                s,
                "| {title} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
                c.label,
                db_at(&c.points, 0.01),
                db_at(&c.points, 1.0),
                db_at(&c.points, 10.0),
                db_at(&c.points, 100.0)
            );
        }
    }
    for (stem, title, _) in figures {
        let _ = writeln!(s, "\n### {title}\n\n![{stem} magnitude]({stem}-mag.png)\n![{stem} phase]({stem}-phase.png)");
    }
    let _ = writeln!(s, "\n## Attitude loop and margins\n");
    let _ = writeln!(
        s,
        "Baseline PD through the platform, gimbal servo and the attitude loop's hold; per axis loop at a time. `regime` says \
         whether the platform stays within its stroke (`linear`) or a fractured strut reaches its end stops (`end-stop`): the \
         verdict is that of the regime the response really reaches.\n"
    );
    let _ = writeln!(
        s,
        "| failures | verdict | regime | GM x/y/z [dB] | PM x/y/z [deg] | crossover x/y/z [Hz] | min σ(I+G) | slowest pole [1/s] | peak travel [mm] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for r in margin_results {
        let join = |f: &dyn Fn(&margins::AxisMargins) -> String| r.axes.iter().map(f).collect::<Vec<_>>().join(" / ");
        let g = r.end_stop.as_ref().unwrap_or(&r.linear);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.4} | {:.2} |",
            failure_label(&r.failures),
            if r.stable { "stable" } else { "**not stable**" },
            r.regime,
            join(&|a| opt(a.gain_margin_db, 1)),
            join(&|a| opt(a.phase_margin_deg, 1)),
            join(&|a| opt(a.crossover_hz, 3)),
            g.mimo_return_difference_min,
            slowest_pole(r),
            1e3 * r.linear.peak_travel_m.iter().cloned().fold(0.0, f64::max)
        );
    }
    let mut notes: Vec<String> = Vec::new();
    for r in margin_results {
        for n in &r.notes {
            let line = format!("{}: {n}", failure_label(&r.failures));
            notes.push(line);
        }
    }
    let _ = writeln!(s, "\nNotes:\n");
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
    for stem in loop_figs {
        let _ = writeln!(s, "\n![{stem} magnitude]({stem}-mag.png)\n![{stem} phase]({stem}-phase.png)");
    }
    s
}
