//! Run reports and run comparisons, written as Markdown with PNG/SVG figures.
//!
//! ```text
//!   run dir:  timeseries.csv + summary.json   (written by `fsw-sim run`)
//!   write_report(dir)      -> dir/report.md, dir/{attitude,rate,disturbance,struts}.{png,svg}
//!   compare(dirs, out)     -> out/compare.md, out/compare_{error_norm,rate_norm,rate_jitter,rotor_band}.{png,svg}
//!   compare_table(dirs)    -> the side-by-side Markdown table alone (for printing)
//! ```
//!
//! `summary.json` is read loosely: the known keys are shown with their units, unknown scalar
//! keys are listed as they are, and missing keys show as `n/a`.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use serde_json::{Map, Value};

use crate::output::plots::{self, LinePlot, Overlay, Timeseries};

/// Name of the time-series file in a run directory.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// Name of the summary file in a run directory.
pub const SUMMARY_FILE: &str = "summary.json";
/// Name of the report [`write_report`] writes into the run directory.
pub const REPORT_FILE: &str = "report.md";
/// Name of the Markdown file [`compare`] writes into its output directory.
pub const COMPARE_FILE: &str = "compare.md";
/// File stems of the figures of one run; each is written as `.png` and `.svg`.
pub const REPORT_FIGURES: [&str; 4] = ["attitude", "rate", "disturbance", "struts"];
/// File stems of the comparison figures; each is written as `.png` and `.svg`.
pub const COMPARE_FIGURES: [&str; 4] = [Overlay::ALL[0].stem(), Overlay::ALL[1].stem(), Overlay::ALL[2].stem(), Overlay::ALL[3].stem()];

/// The summary numbers shown in the tables: (key, label, unit).
const NUMBER_ROWS: [(&str, &str, &str); 9] = [
    ("stable", "stable", ""),
    ("settling_time_s", "settling time", "s"),
    ("pointing_error_rms_deg", "pointing error RMS", "deg"),
    ("pointing_error_max_deg", "pointing error max", "deg"),
    ("rate_jitter_rms_rad_s", "rate jitter RMS (> 1 Hz)", "rad/s"),
    ("rotor_band_torque_rms_nm", "rotor-band torque RMS (80-120 Hz)", "N·m"),
    ("max_bus_disturbance_torque_nm", "max bus disturbance torque", "N·m"),
    ("sim_time_s", "simulated time", "s"),
    ("wall_time_s", "wall-clock time", "s"),
];

/// Descriptive keys shown before the numbers: (key, label).
const SETUP_ROWS: [(&str, &str); 3] = [("strut_model", "strut model"), ("controller", "controller"), ("seed", "seed")];

/// Keys with their own place in the report (everything else is "other").
const KNOWN_KEYS: [&str; 3] = ["scenario", "failures", "verdict"];

/// One injected failure of a run, as text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FailureEntry {
    /// The strut (usually its 1-based number).
    pub strut: String,
    /// The failure kind (`fractured`, `stuck`, ...).
    pub kind: String,
    /// When it happens (a time in seconds is shown with its unit).
    pub at: String,
}

impl std::fmt::Display for FailureEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "strut {} {} at {}", self.strut, self.kind, self.at)
    }
}

/// A run's `summary.json`, read loosely.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The scenario name (the directory name if the file has none).
    pub scenario: String,
    /// The failures, in file order.
    pub failures: Vec<FailureEntry>,
    /// The one-sentence verdict (empty if the file has none).
    pub verdict: String,
    /// Every key of the file, including the ones above.
    pub fields: Map<String, Value>,
}

impl RunSummary {
    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(SUMMARY_FILE);
        let text = fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
        let fallback = dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned());
        Self::from_json(&text, &path.display().to_string(), &fallback)
    }

    /// Parses summary JSON; `origin` starts error messages, `fallback_scenario` names a run
    /// whose file has no `scenario`.
    pub fn from_json(text: &str, origin: &str, fallback_scenario: &str) -> Result<Self> {
        let value: Value = serde_json::from_str(text).with_context(|| format!("{origin}: not valid JSON"))?;
        let Value::Object(fields) = value else {
            bail!("{origin}: expected a JSON object at the top level");
        };
        let scenario = match fields.get("scenario") {
            Some(Value::String(s)) => s.clone(),
            None | Some(Value::Null) => fallback_scenario.to_string(),
            Some(other) => other.to_string(),
        };
        let failures = match fields.get("failures") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    let obj = item.as_object().ok_or_else(|| anyhow!("{origin}: failures[{i}] is not an object"))?;
                    let get = |k: &str| obj.get(k).map_or_else(|| "?".to_string(), plain_text);
                    let at = match obj.get("at") {
                        Some(Value::Number(n)) => n.as_f64().map_or_else(|| n.to_string(), |t| format!("{} s", format_number(t))),
                        _ => get("at"),
                    };
                    Ok(FailureEntry { strut: get("strut"), kind: get("kind"), at })
                })
                .collect::<Result<_>>()?,
            Some(_) => bail!("{origin}: `failures` is not an array"),
        };
        let verdict = fields.get("verdict").map(plain_text).unwrap_or_default();
        Ok(Self { scenario, failures, verdict, fields })
    }

    /// The value of a numeric key, if present and a number.
    pub fn number(&self, key: &str) -> Option<f64> {
        self.fields.get(key).and_then(Value::as_f64)
    }

    /// A key's value as table text: numbers to 4 significant digits, booleans as yes/no,
    /// `null` settling time as "not settled", missing keys as "n/a".
    pub fn display(&self, key: &str) -> String {
        match self.fields.get(key) {
            None => "n/a".to_string(),
            Some(Value::Null) if key == "settling_time_s" => "not settled".to_string(),
            Some(v) => plain_text(v),
        }
    }

    /// The failures in one line ("none" when there are none).
    pub fn failures_text(&self) -> String {
        if self.failures.is_empty() {
            "none".to_string()
        } else {
            self.failures.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
        }
    }

    /// Keys not shown elsewhere in the report, in file (alphabetical) order.
    fn other_keys(&self) -> impl Iterator<Item = &str> {
        self.fields.keys().map(String::as_str).filter(|k| !is_shown_key(k))
    }
}

fn is_shown_key(key: &str) -> bool {
    KNOWN_KEYS.contains(&key) || SETUP_ROWS.iter().any(|r| r.0 == key) || NUMBER_ROWS.iter().any(|r| r.0 == key)
}

/// A JSON value as plain text (strings unquoted, numbers formatted, long structures cut).
fn plain_text(v: &Value) -> String {
    match v {
        Value::Null => "null".to_string(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.to_string(),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), format_number),
        Value::String(s) => s.clone(),
        other => {
            let s = other.to_string();
            if s.chars().count() > 80 { format!("{}…", s.chars().take(79).collect::<String>()) } else { s }
        }
    }
}

/// 4 significant digits, plain for 1e-3 <= |v| < 1e5 (and integers below 1e9), scientific otherwise.
fn format_number(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if !v.is_finite() {
        return v.to_string();
    }
    if v.fract() == 0.0 && v.abs() < 1e9 {
        return format!("{v:.0}");
    }
    let exp = v.abs().log10().floor() as i32;
    if (-3..5).contains(&exp) {
        let decimals = (3 - exp).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        }
    }
}

/// A unit guessed from a key's suffix (for keys the report does not know).
fn unit_from_key(key: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 9] = [
        ("_rad_s", "rad/s"),
        ("_deg_s", "deg/s"),
        ("_nms", "N·m·s"),
        ("_nm", "N·m"),
        ("_deg", "deg"),
        ("_rad", "rad"),
        ("_hz", "Hz"),
        ("_n", "N"),
        ("_m", "m"),
    ];
    if key.ends_with("_s") && !key.ends_with("_rad_s") && !key.ends_with("_deg_s") {
        return "s";
    }
    SUFFIXES.iter().find(|(suffix, _)| key.ends_with(suffix)).map_or("", |(_, unit)| unit)
}

/// Escapes text for a Markdown table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

fn with_unit(label: &str, unit: &str) -> String {
    if unit.is_empty() { label.to_string() } else { format!("{label} [{unit}]") }
}

fn read_timeseries(dir: &Path) -> Result<Timeseries> {
    Timeseries::read_csv(&dir.join(TIMESERIES_FILE))
}

fn check_dir(dir: &Path) -> Result<()> {
    if !dir.is_dir() {
        bail!("run directory {} does not exist (or is not a directory)", dir.display());
    }
    for file in [TIMESERIES_FILE, SUMMARY_FILE] {
        let path = dir.join(file);
        if !path.is_file() {
            bail!("run directory {} has no {file} (expected {})", dir.display(), path.display());
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// One run
// ---------------------------------------------------------------------------------------------

/// Writes the figures and `report.md` of the run in `dir` (which holds `timeseries.csv` and
/// `summary.json`).
///
/// Produces `dir/report.md` and `dir/{attitude,rate,disturbance,struts}.{png,svg}`. Errors name
/// the directory or file at fault (missing file, bad CSV line, missing column, no data rows); a
/// figure with nothing drawable (e.g. all NaN) is left out and `report.md` says why.
pub fn write_report(dir: &Path) -> Result<()> {
    check_dir(dir)?;
    let summary = RunSummary::read(dir)?;
    let csv = dir.join(TIMESERIES_FILE);
    let ts = read_timeseries(dir)?;
    if ts.rows() == 0 {
        bail!("{}: no data rows", csv.display());
    }
    let label = summary.scenario.as_str();
    type Builder = fn(&Timeseries, &str) -> Result<LinePlot>;
    let figures: [(&str, &str, Builder); 4] = [
        ("attitude", "Attitude error", plots::attitude_plot),
        ("rate", "Bus body rate", plots::rate_plot),
        ("disturbance", "Disturbance torque on the bus", plots::disturbance_plot),
        ("struts", "Strut forces", plots::struts_plot),
    ];
    debug_assert!(figures.iter().map(|f| f.0).eq(REPORT_FIGURES));
    // A missing column is an error; a figure with nothing to draw (all NaN, or nothing positive
    // on a log axis) is left out with a note, so that a short or degenerate run still gets a report.
    let mut not_drawn: Vec<(&str, String)> = Vec::new();
    for (stem, _, build) in &figures {
        let plot = build(&ts, label).with_context(|| format!("{}: {stem} plot", csv.display()))?;
        match plot.check_drawable() {
            Ok(()) => {
                plot.write_png_svg(dir, stem)?;
            }
            Err(why) => not_drawn.push((stem, why.to_string())),
        }
    }

    let mut md = String::new();
    let _ = writeln!(md, "# Run report: {}\n", summary.scenario);
    if !summary.verdict.is_empty() {
        let _ = writeln!(md, "**Verdict:** {}\n", summary.verdict);
    }
    let _ = writeln!(md, "| setup | |\n|---|---|");
    let _ = writeln!(md, "| scenario | {} |", cell(&summary.scenario));
    for (key, name) in SETUP_ROWS {
        let _ = writeln!(md, "| {name} | {} |", cell(&summary.display(key)));
    }
    let _ = writeln!(md, "| time series | {} rows, {} struts |", ts.rows(), ts.strut_count());
    let _ = writeln!(md, "\n## Failures\n");
    if summary.failures.is_empty() {
        let _ = writeln!(md, "None (nominal struts).");
    } else {
        for f in &summary.failures {
            let _ = writeln!(md, "- {f}");
        }
    }
    fault_section(&mut md, &summary.fields);
    let _ = writeln!(md, "\n## Summary\n\n| quantity | value | unit |\n|---|---:|---|");
    for (key, name, unit) in NUMBER_ROWS {
        let _ = writeln!(md, "| {name} | {} | {unit} |", cell(&summary.display(key)));
    }
    for key in summary.other_keys() {
        let _ = writeln!(md, "| `{key}` | {} | {} |", cell(&summary.display(key)), unit_from_key(key));
    }
    let _ = writeln!(md, "\n## Figures\n");
    for (stem, caption, _) in &figures {
        match not_drawn.iter().find(|(s, _)| s == stem) {
            None => {
                let _ = writeln!(md, "![{caption}]({stem}.png)\n\n[{caption} (SVG)]({stem}.svg)\n");
            }
            Some((_, why)) => {
                let _ = writeln!(md, "*{caption}: not drawn ({why}).*\n");
            }
        }
    }
    let _ = writeln!(md, "Source: `{TIMESERIES_FILE}`, `{SUMMARY_FILE}` in this directory.");
    let path = dir.join(REPORT_FILE);
    fs::write(&path, md).with_context(|| format!("cannot write {}", path.display()))
}

/// What the flight software saw of the failures (`detections`, `false_alarms`,
/// `end_stop_contacts`, `lost_axes` of `summary.json`), if the summary has them.
fn fault_section(md: &mut String, fields: &Map<String, Value>) {
    let (Some(Value::Array(det)), Some(Value::Array(fa))) = (fields.get("detections"), fields.get("false_alarms")) else {
        return;
    };
    let num = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64).map_or("n/a".to_string(), |x| format!("{x}"));
    let _ = writeln!(md, "\n## What the flight software saw\n");
    if det.is_empty() {
        let _ = writeln!(md, "Detections: none.");
    }
    for d in det {
        let _ = writeln!(
            md,
            "- strut {} {}: onset {} s, isolated at {} s ({:.1} ms)",
            num(d, "strut"),
            d.get("kind").and_then(Value::as_str).unwrap_or("?"),
            num(d, "onset_s"),
            num(d, "detected_s"),
            d.get("latency_ms").and_then(Value::as_f64).unwrap_or(f64::NAN)
        );
    }
    let _ = writeln!(md, "\nFalse alarms: {}.", if fa.is_empty() { "none".to_string() } else { fa.len().to_string() });
    if let Some(c) = fields.get("end_stop_contacts") {
        let _ = writeln!(
            md,
            "\nEnd-stop contacts: {} ({} s in contact; {} after the last detection).",
            num(c, "count"),
            num(c, "total_time_s"),
            num(c, "after_detection")
        );
    }
    if let Some(Value::Array(lost)) = fields.get("lost_axes") {
        for l in lost {
            let _ = writeln!(
                md,
                "\nLost axis (strut {}): {} (bus frame).",
                num(l, "strut"),
                l.get("axis").map_or(String::new(), Value::to_string)
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Comparison of runs
// ---------------------------------------------------------------------------------------------

/// Column labels for the runs: the scenario names, made unique with the directory name
/// (and then a number) where two runs share one.
fn run_labels(dirs: &[PathBuf], summaries: &[RunSummary]) -> Vec<String> {
    let mut labels: Vec<String> = summaries
        .iter()
        .zip(dirs)
        .map(|(s, dir)| {
            if summaries.iter().filter(|o| o.scenario == s.scenario).count() > 1 {
                let dir_name = dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned());
                format!("{} ({dir_name})", s.scenario)
            } else {
                s.scenario.clone()
            }
        })
        .collect();
    let mut seen = BTreeSet::new();
    for (i, label) in labels.iter_mut().enumerate() {
        if !seen.insert(label.clone()) {
            *label = format!("{label} #{}", i + 1);
            seen.insert(label.clone());
        }
    }
    labels
}

fn read_summaries(dirs: &[PathBuf]) -> Result<Vec<RunSummary>> {
    if dirs.is_empty() {
        bail!("no run directories to compare");
    }
    dirs.iter().map(|d| check_dir(d).and_then(|()| RunSummary::read(d))).collect()
}

fn table(labels: &[String], summaries: &[RunSummary]) -> String {
    let mut md = String::new();
    let _ = write!(md, "| |");
    for label in labels {
        let _ = write!(md, " {} |", cell(label));
    }
    let _ = write!(md, "\n|---|");
    for _ in labels {
        let _ = write!(md, "---:|");
    }
    md.push('\n');
    let mut row = |name: &str, values: Vec<String>| {
        let _ = write!(md, "| {} |", cell(name));
        for v in values {
            let _ = write!(md, " {} |", cell(&v));
        }
        md.push('\n');
    };
    for (key, name) in SETUP_ROWS {
        row(name, summaries.iter().map(|s| s.display(key)).collect());
    }
    row("failures", summaries.iter().map(RunSummary::failures_text).collect());
    for (key, name, unit) in NUMBER_ROWS {
        row(&with_unit(name, unit), summaries.iter().map(|s| s.display(key)).collect());
    }
    let others: BTreeSet<&str> = summaries.iter().flat_map(RunSummary::other_keys).collect();
    for key in others {
        row(&with_unit(&format!("`{key}`"), unit_from_key(key)), summaries.iter().map(|s| s.display(key)).collect());
    }
    md
}

/// The side-by-side Markdown table of the runs' summaries: one column per run, labelled by
/// its scenario name, one row per quantity (with its unit).
///
/// Reads only `summary.json` of each directory; errors name a directory that lacks its files.
pub fn compare_table(dirs: &[PathBuf]) -> Result<String> {
    let summaries = read_summaries(dirs)?;
    Ok(table(&run_labels(dirs, &summaries), &summaries))
}

/// Compares runs: writes `out/compare.md` (the table of [`compare_table`], the verdicts and
/// the figures) and the overlaid figures `out/compare_{error_norm,rate_norm,rate_jitter,rotor_band}.{png,svg}`.
///
/// `out` is created if needed. A figure with nothing drawable in any run is left out with a note.
pub fn compare(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let summaries = read_summaries(dirs)?;
    let labels = run_labels(dirs, &summaries);
    let series = dirs.iter().map(|d| read_timeseries(d)).collect::<Result<Vec<_>>>()?;
    for (dir, ts) in dirs.iter().zip(&series) {
        if ts.rows() == 0 {
            bail!("{}: no data rows", dir.join(TIMESERIES_FILE).display());
        }
    }
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let runs: Vec<(&str, &Timeseries)> = labels.iter().map(String::as_str).zip(&series).collect();
    let mut not_drawn: Vec<(Overlay, String)> = Vec::new();
    for overlay in Overlay::ALL {
        let plot = overlay.plot(&runs).with_context(|| format!("comparison plot {}", overlay.stem()))?;
        match plot.check_drawable() {
            Ok(()) => {
                plot.write_png_svg(out, overlay.stem())?;
            }
            Err(why) => not_drawn.push((overlay, why.to_string())),
        }
    }

    let mut md = String::new();
    let _ = writeln!(md, "# Comparison of {} runs\n", dirs.len());
    for ((label, dir), s) in labels.iter().zip(dirs).zip(&summaries) {
        let _ = writeln!(md, "- **{label}**: `{}`, failures: {}", dir.display(), s.failures_text());
    }
    let _ = writeln!(md, "\n{}", table(&labels, &summaries));
    let _ = writeln!(md, "## Verdicts\n");
    for (label, s) in labels.iter().zip(&summaries) {
        let verdict = if s.verdict.is_empty() { "(no verdict)" } else { s.verdict.as_str() };
        let _ = writeln!(md, "- **{label}**: {verdict}");
    }
    let _ = writeln!(md, "\n## Figures\n");
    for overlay in Overlay::ALL {
        let (title, stem) = (overlay.title(), overlay.stem());
        match not_drawn.iter().find(|(o, _)| *o == overlay) {
            None => {
                let _ = writeln!(md, "![{title}]({stem}.png)\n\n[{title} (SVG)]({stem}.svg)\n");
            }
            Some((_, why)) => {
                let _ = writeln!(md, "*{title}: not drawn ({why}).*\n");
            }
        }
    }
    let path = out.join(COMPARE_FILE);
    fs::write(&path, md).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_units() {
        assert_eq!(format_number(0.0123), "0.0123");
        assert_eq!(format_number(12.5), "12.5");
        assert_eq!(format_number(3.0), "3");
        assert_eq!(format_number(1.234e-5), "1.234e-5");
        assert_eq!(format_number(2.0e-6), "2e-6");
        assert_eq!(unit_from_key("peak_force_n"), "N");
        assert_eq!(unit_from_key("max_rate_rad_s"), "rad/s");
        assert_eq!(unit_from_key("dt_s"), "s");
    }

    #[test]
    fn loose_summary() {
        let s = RunSummary::from_json(
            r#"{"scenario":"a|b","failures":[{"strut":3,"kind":"fractured","at":10.0}],"settling_time_s":null,"extra_m":2.5}"#,
            "s.json",
            "dir",
        )
        .unwrap();
        assert_eq!(s.failures_text(), "strut 3 fractured at 10 s");
        assert_eq!(s.display("settling_time_s"), "not settled");
        assert_eq!(s.display("stable"), "n/a");
        assert_eq!(s.other_keys().collect::<Vec<_>>(), ["extra_m"]);
        let dirs = [PathBuf::from("x/one"), PathBuf::from("x/two")];
        let labels = run_labels(&dirs, &[s.clone(), s]);
        assert_eq!(labels, ["a|b (one)", "a|b (two)"]);
    }
}
