//! What a run leaves behind for people: plots, the run report, comparisons of runs.

pub mod plots;
pub mod report;
pub mod study;
