//! Comparison of runs, written as Markdown with PNG/SVG overlays:
//!
//! ```text
//!   compare(dirs, out)   -> out/compare.md, out/compare_{error_norm,rate_norm,rate_jitter,rotor_band}.{png,svg}
//!   compare_table(dirs)  -> the side-by-side Markdown table alone (for printing)
//! ```
//!
//! One column per run, one row per quantity of `output::rows`, every run read as the
//! typed [`Summary`].

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::output::figures::Overlay;
use crate::output::rows::{self, FIGURES, SETUP, cell};
use crate::output::run_dir;
use crate::output::timeseries::{TIMESERIES_FILE, Timeseries};
use crate::run::summary::Summary;

/// Name of the Markdown file [`compare`] writes into its output directory.
pub const COMPARE_FILE: &str = "compare.md";
/// File stems of the comparison figures; each is written as `.png` and `.svg`.
pub const COMPARE_FIGURES: [&str; 4] = [Overlay::ALL[0].stem(), Overlay::ALL[1].stem(), Overlay::ALL[2].stem(), Overlay::ALL[3].stem()];

/// Column labels for the runs: the scenario names, made unique with the directory name
/// (and then a number) where two runs share one.
fn run_labels(dirs: &[PathBuf], summaries: &[Summary]) -> Vec<String> {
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

fn read_summaries(dirs: &[PathBuf]) -> Result<Vec<Summary>> {
    if dirs.is_empty() {
        bail!("no run directories to compare");
    }
    dirs.iter().map(|d| run_dir::check(d).and_then(|()| Summary::read(d))).collect()
}

fn table(labels: &[String], summaries: &[Summary]) -> String {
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
    for q in &SETUP {
        row(q.label, summaries.iter().map(|s| q.cell(s)).collect());
    }
    row("failures", summaries.iter().map(rows::failures_text).collect());
    for q in FIGURES.iter().filter(|q| summaries.iter().any(|s| (q.text)(s).is_some())) {
        row(&q.label_with_unit(), summaries.iter().map(|s| q.cell(s)).collect());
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
    let series = dirs.iter().map(|d| Timeseries::read_csv(&d.join(TIMESERIES_FILE))).collect::<Result<Vec<_>>>()?;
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
    let md = markdown(dirs, &labels, &summaries, &not_drawn);
    let path = out.join(COMPARE_FILE);
    fs::write(&path, md).with_context(|| format!("cannot write {}", path.display()))
}

fn markdown(dirs: &[PathBuf], labels: &[String], summaries: &[Summary], not_drawn: &[(Overlay, String)]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Comparison of {} runs\n", dirs.len());
    for ((label, dir), s) in labels.iter().zip(dirs).zip(summaries) {
        let _ = writeln!(md, "- **{label}**: `{}`, failures: {}", dir.display(), rows::failures_text(s));
    }
    let _ = writeln!(md, "\n{}", table(labels, summaries));
    let _ = writeln!(md, "## Verdicts\n");
    for (label, s) in labels.iter().zip(summaries) {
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
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_made_unique() {
        let s = crate::run::summary::sample(0.1);
        let dirs = [PathBuf::from("x/one"), PathBuf::from("x/two"), PathBuf::from("y/one")];
        assert_eq!(run_labels(&dirs, &[s.clone(), s.clone(), s]), ["s (one)", "s (two)", "s (one) #3"]);
    }
}
