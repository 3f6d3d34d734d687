//! The frequency-domain study written for people: the rendering of
//! [`analysis::study::Study`](crate::analysis::study::Study) (`fsw-sim analyse`), and the
//! plot and text helpers that `bode` and `margins` share with it.
//!
//! ```text
//!   out/report.md                       modes, transmissibility, loop and margins tables
//!   out/modes.json, out/margins.json    the numbers behind the tables
//!   out/<figure>-{mag,phase}.{png,svg}  Bode diagrams: nominal vs fractured vs stuck
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vip_model::VipConfig;

use crate::analysis::linear::BodePoint;
use crate::analysis::margins::{self, AxisMargins, MarginResult};
use crate::analysis::modes::ModalResult;
use crate::analysis::options::BusMode;
use crate::analysis::study::{Curve, LoopFigure, PathFigure, Study};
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

impl From<&Curve> for BodeCurve {
    fn from(c: &Curve) -> Self {
        Self { label: failure_label(&c.failures), points: c.points.clone() }
    }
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

/// A transmissibility figure's title: `bus-torque-x / torque-x (bus held)`.
fn path_title(cfg: &VipConfig, f: &PathFigure) -> String {
    format!("{} / {}{}", f.output.name(cfg), f.input.name(cfg), if f.bus == BusMode::Fixed { " (bus held)" } else { "" })
}

/// A loop figure's file stem: `loop-x`.
fn loop_stem(f: &LoopFigure) -> String {
    format!("loop-{}", f.axis)
}

fn curves(cs: &[Curve]) -> Vec<BodeCurve> {
    cs.iter().map(BodeCurve::from).collect()
}

/// Writes `study` of `cfg` (named `config_name` in the report) to `out`: the plots,
/// `modes.json`, `margins.json` and `report.md`.
pub fn write_study(study: &Study, cfg: &VipConfig, config_name: &str, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for f in &study.paths {
        write_bode_plots(out, f.stem, &path_title(cfg, f), &curves(&f.curves))?;
    }
    for f in &study.loops {
        write_bode_plots(out, &loop_stem(f), &format!("Attitude loop L_{} (loop at a time)", f.axis), &curves(&f.curves))?;
    }
    let modes = serde_json::json!({"bus_held": study.modes_held, "bus_free": study.modes_free});
    let write = |name: &str, text: String| {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write("modes.json", serde_json::to_string_pretty(&modes)?)?;
    write("margins.json", serde_json::to_string_pretty(&study.margins)?)?;
    write("report.md", report_md(study, cfg, config_name))
}

/// Magnitude of a curve at the grid point nearest `f_hz`, dB.
fn db_at(points: &[BodePoint], f_hz: f64) -> f64 {
    points
        .iter()
        .min_by(|a, b| (a.frequency_hz.ln() - f_hz.ln()).abs().total_cmp(&(b.frequency_hz.ln() - f_hz.ln()).abs()))
        .map_or(f64::NAN, |p| p.magnitude_db)
}

/// `report.md`: the modes, transmissibility, and loop and margins sections.
fn report_md(study: &Study, cfg: &VipConfig, config_name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Frequency-domain study: {config_name}\n");
    let _ = writeln!(
        s,
        "{} struts, {} strut model. Linear models about the reference pose from the nonlinear code (finite differences); \
         stuck struts are constraints, fractured struts carry nothing. Computed in {:.2} s.\n",
        cfg.n_struts(),
        study.strut_model.name(),
        study.wall_time_s
    );
    modes_section(&mut s, &study.modes_held, &study.modes_free);
    transmissibility_section(&mut s, cfg, &study.paths);
    margins_section(&mut s, &study.margins);
    for f in &study.loops {
        let stem = loop_stem(f);
        let _ = writeln!(s, "\n![{stem} magnitude]({stem}-mag.png)\n![{stem} phase]({stem}-phase.png)");
    }
    s
}

fn modes_section(s: &mut String, held: &[ModalResult], free: &[ModalResult]) {
    let _ = writeln!(s, "## Modes\n");
    let _ = writeln!(s, "Flexible modes, Hz (damping ratio), bus held; zero modes are rigid-body and mechanism modes.\n");
    let _ = writeln!(s, "| failures | zero modes (held / free) | flexible modes, bus held |");
    let _ = writeln!(s, "|---|---|---|");
    for (h, f) in held.iter().zip(free) {
        let list: Vec<String> = h.modes.iter().map(|m| format!("{:.2} ({:.3})", m.frequency_hz, m.damping_ratio)).collect();
        let _ = writeln!(s, "| {} | {} / {} | {} |", failure_label(&h.failures), h.zero_modes, f.zero_modes, list.join(", "));
    }
}

fn transmissibility_section(s: &mut String, cfg: &VipConfig, paths: &[PathFigure]) {
    let _ = writeln!(s, "\n## Transmissibility\n");
    let _ = writeln!(s, "| figure | case | 0.01 Hz [dB] | 1 Hz [dB] | 10 Hz [dB] | 100 Hz [dB] |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for f in paths {
        let title = path_title(cfg, f);
        for c in &f.curves {
            let _ = writeln!(
                s,
                "| {title} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
                failure_label(&c.failures),
                db_at(&c.points, 0.01),
                db_at(&c.points, 1.0),
                db_at(&c.points, 10.0),
                db_at(&c.points, 100.0)
            );
        }
    }
    for f in paths {
        let (stem, title) = (f.stem, path_title(cfg, f));
        let _ = writeln!(s, "\n### {title}\n\n![{stem} magnitude]({stem}-mag.png)\n![{stem} phase]({stem}-phase.png)");
    }
}

fn margins_section(s: &mut String, margin_results: &[MarginResult]) {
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
        let join = |f: &dyn Fn(&AxisMargins) -> String| r.axes.iter().map(f).collect::<Vec<_>>().join(" / ");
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
    let _ = writeln!(s, "\nNotes:\n");
    for r in margin_results {
        for n in &r.notes {
            let _ = writeln!(s, "- {}: {n}", failure_label(&r.failures));
        }
    }
}
