//! A run directory: a scenario run into it (`timeseries.csv` through the
//! [`TimeseriesWriter`], then `events.csv` and `summary.json`), and the check that one holds both files
//! before a report or a comparison reads them.

use std::path::Path;

use anyhow::{Result, bail};

use crate::link::{FswLink, InProcess};
use crate::output::events;
use crate::output::timeseries::{TIMESERIES_FILE, TimeseriesWriter};
use crate::run::summary::SUMMARY_FILE;
use crate::run::{self, Prepared, RunResult};

/// Runs the scenario of `prepared` in one process into `dir` (created if needed):
/// [`run_with`] with the in-process flight software.
pub fn run(prepared: &Prepared, dir: &Path, progress: impl FnMut(f64)) -> Result<RunResult> {
    run_with(prepared, dir, &mut InProcess::new(prepared.scenario())?, progress)
}

/// Runs the scenario of `prepared` with the flight software behind `fsw`, writing `dir/timeseries.csv` as it
/// goes, and `dir/events.csv` and `dir/summary.json` at the end. A run that stopped early still writes both,
/// the summary marked `"complete": false`; the caller adds plots and the report.
pub fn run_with(prepared: &Prepared, dir: &Path, fsw: &mut dyn FswLink, progress: impl FnMut(f64)) -> Result<RunResult> {
    let mut rows = TimeseriesWriter::new(dir);
    let result = run::run_with(prepared, Some(&mut rows), fsw, progress)?;
    events::write(dir, &result.events, prepared.scenario().config.controller.fdi_rate_hz)?;
    result.summary.write(dir)?;
    Ok(result)
}

/// Checks that `dir` is a directory holding `timeseries.csv` and `summary.json`.
pub fn check(dir: &Path) -> Result<()> {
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
