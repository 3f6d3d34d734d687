//! What a run leaves behind for people, above `run` (which never calls in here: the
//! loop hands its rows to a [`crate::run::RowSink`] that this folder provides).
//!
//! ```text
//!   timeseries  timeseries.csv: the columns (defined once), the writer (a RowSink), the reader
//!   run_dir     a scenario run into a directory: timeseries.csv, events.csv, summary.json; the check
//!   events      events.csv: every event of the flight software, its numbers and its text
//!   plot        LinePlot and Series: axes, ticks, legend, the embedded font; .png + .svg
//!   figures     the figures of one run and the overlays of a comparison, by column
//!   rows        the summary quantities the tables show: label, unit, text
//!   report      report.md of one run, from the typed Summary and the time series
//!   compare     compare.md and the overlays of several runs
//!   study       the frequency-domain study rendered: Bode plots, margins text, report.md
//! ```

pub mod allan;
pub mod compare;
pub mod events;
pub mod figures;
pub mod plot;
pub mod report;
pub mod rows;
pub mod run_dir;
pub mod study;
pub mod timeseries;
