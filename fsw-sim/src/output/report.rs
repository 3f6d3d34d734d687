//! The report of one run, written as Markdown with PNG/SVG figures:
//!
//! ```text
//!   run dir:  timeseries.csv + events.csv + summary.json   (written by `fsw-sim run`, output::run_dir)
//!   write_report(dir)  -> dir/report.md, dir/{attitude,rate,disturbance,struts}.{png,svg}
//! ```
//!
//! `summary.json` is read as the typed [`Summary`]; its rows are those of `output::rows`.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::output::figures::RunFigure;
use crate::output::rows::{self, FIGURES, SETUP, cell};
use crate::output::run_dir;
use crate::output::timeseries::{TIMESERIES_FILE, Timeseries};
use crate::run::summary::{SUMMARY_FILE, Summary};

/// Name of the report [`write_report`] writes into the run directory.
pub const REPORT_FILE: &str = "report.md";
/// File stems of the figures of one run; each is written as `.png` and `.svg`.
pub const REPORT_FIGURES: [&str; 4] =
    [RunFigure::ALL[0].stem(), RunFigure::ALL[1].stem(), RunFigure::ALL[2].stem(), RunFigure::ALL[3].stem()];

/// Writes the figures and `report.md` of the run in `dir` (which holds `timeseries.csv` and
/// `summary.json`).
///
/// Produces `dir/report.md` and `dir/{attitude,rate,disturbance,struts}.{png,svg}`. Errors name
/// the directory or file at fault (missing file, bad CSV line, missing column, no data rows); a
/// figure with nothing drawable (e.g. all NaN) is left out and `report.md` says why.
pub fn write_report(dir: &Path) -> Result<()> {
    run_dir::check(dir)?;
    let summary = Summary::read(dir)?;
    let csv = dir.join(TIMESERIES_FILE);
    let ts = Timeseries::read_csv(&csv)?;
    if ts.rows() == 0 {
        bail!("{}: no data rows", csv.display());
    }
    // A missing column is an error; a figure with nothing to draw (all NaN, or nothing positive
    // on a log axis) is left out with a note, so that a short or degenerate run still gets a report.
    let mut not_drawn: Vec<(RunFigure, String)> = Vec::new();
    for figure in RunFigure::ALL {
        let plot = figure.plot(&ts, &summary.scenario).with_context(|| format!("{}: {} plot", csv.display(), figure.stem()))?;
        match plot.check_drawable() {
            Ok(()) => {
                plot.write_png_svg(dir, figure.stem())?;
            }
            Err(why) => not_drawn.push((figure, why.to_string())),
        }
    }
    let events = crate::output::events::read_texts(dir)?;
    let mut md = markdown(&summary, &ts, &not_drawn);
    events_section(&mut md, &summary, events.as_deref());
    let path = dir.join(REPORT_FILE);
    fs::write(&path, md).with_context(|| format!("cannot write {}", path.display()))
}

fn markdown(summary: &Summary, ts: &Timeseries, not_drawn: &[(RunFigure, String)]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Run report: {}\n", summary.scenario);
    if !summary.verdict.is_empty() {
        let _ = writeln!(md, "**Verdict:** {}\n", summary.verdict);
    }
    let _ = writeln!(md, "| setup | |\n|---|---|");
    let _ = writeln!(md, "| scenario | {} |", cell(&summary.scenario));
    for q in &SETUP {
        let _ = writeln!(md, "| {} | {} |", q.label, cell(&q.cell(summary)));
    }
    let _ = writeln!(md, "| time series | {} rows, {} struts |", ts.rows(), ts.strut_count());
    let _ = writeln!(md, "\n## Failures\n");
    if summary.failures.is_empty() {
        let _ = writeln!(md, "None (nominal struts).");
    } else {
        for f in &summary.failures {
            let _ = writeln!(md, "- {}", rows::failure_text(f));
        }
    }
    fault_section(&mut md, summary);
    let _ = writeln!(md, "\n## Summary\n\n| quantity | value | unit |\n|---|---:|---|");
    for q in FIGURES.iter().filter(|q| (q.text)(summary).is_some()) {
        let _ = writeln!(md, "| {} | {} | {} |", q.label, cell(&q.cell(summary)), q.unit);
    }
    let _ = writeln!(md, "\n## Figures\n");
    for figure in RunFigure::ALL {
        let (stem, caption) = (figure.stem(), figure.caption());
        match not_drawn.iter().find(|(f, _)| *f == figure) {
            None => {
                let _ = writeln!(md, "![{caption}]({stem}.png)\n\n[{caption} (SVG)]({stem}.svg)\n");
            }
            Some((_, why)) => {
                let _ = writeln!(md, "*{caption}: not drawn ({why}).*\n");
            }
        }
    }
    let _ = writeln!(md, "Source: `{TIMESERIES_FILE}`, `{SUMMARY_FILE}` in this directory.");
    md
}

/// Most warning and critical events the section lists (the rest are in `events.csv`).
const EVENTS_LISTED: usize = 30;

/// The flight software's events: how many, and the warning and critical ones as text.
fn events_section(md: &mut String, s: &Summary, events: Option<&[(String, String)]>) {
    let Some(events) = events else { return };
    let _ = writeln!(md, "\n## Events\n");
    let lost = if s.events_lost > 0 { format!(", {} lost to a full telemetry message", s.events_lost) } else { String::new() };
    let _ = writeln!(md, "{} events reported{lost} (all of them in `events.csv`).", events.len());
    let notable: Vec<&(String, String)> = events.iter().filter(|(sev, _)| sev != "info").collect();
    if notable.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\nWarnings and critical events{}:\n",
        if notable.len() > EVENTS_LISTED { format!(" (the first {EVENTS_LISTED})") } else { String::new() }
    );
    for (_, text) in notable.iter().take(EVENTS_LISTED) {
        let _ = writeln!(md, "- {text}");
    }
}

/// What the flight software saw of the failures: detections, false alarms, end-stop
/// contacts, lost axes.
fn fault_section(md: &mut String, s: &Summary) {
    let f = &s.faults;
    let _ = writeln!(md, "\n## What the flight software saw\n");
    if f.detections.is_empty() {
        let _ = writeln!(md, "Detections: none.");
    }
    for d in &f.detections {
        let _ =
            writeln!(md, "- strut {} {}: onset {} s, isolated at {} s ({:.1} ms)", d.strut, d.kind, d.onset_s, d.detected_s, d.latency_ms);
    }
    let fa = &f.false_alarms;
    let _ = writeln!(md, "\nFalse alarms: {}.", if fa.is_empty() { "none".to_string() } else { fa.len().to_string() });
    let c = &f.end_stop_contacts;
    let _ =
        writeln!(md, "\nEnd-stop contacts: {} ({} s in contact; {} after the last detection).", c.count, c.total_time_s, c.after_detection);
    for l in &f.lost_axes {
        // Each component in its shortest round-trip form, as in summary.json.
        let axis: Vec<String> = l.axis.iter().map(|x| ryu::Buffer::new().format(*x).to_string()).collect();
        let _ = writeln!(md, "\nLost axis (strut {}): [{}] (bus frame).", l.strut, axis.join(","));
    }
}
